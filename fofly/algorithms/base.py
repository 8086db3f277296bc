"""The ask/tell contract every fofly optimiser follows (built-in or plugin).

A user drives an optimiser with :meth:`Algorithm.ask` / :meth:`Algorithm.tell` (or
:func:`fofly.minimize`); an author writes a subclass that implements a few public hooks.
The README section "Writing an optimiser" walks through one.

**The user's face.**

* Construction from a problem (a fofly :class:`~fofly.envs.Problem`, a Gymnasium env wrapping
  one, or ``bounds=(lower, upper)``) with ``pop_size``, ``max_iter``, ``seed``, ``runs``,
  ``x0`` and the algorithm's own hyper-parameters (the paper's values as defaults; unknown
  names are a ``TypeError`` listing the accepted ones).
* ``runs=R`` holds R independent runs as one batched state: ``ask()`` returns candidates of
  shape ``(R, n, dim)`` and ``tell`` takes fitness ``(R, n)``; with ``runs=None`` the run
  axis is dropped from what the user sees (``(n, dim)``, ``(n,)``, a float ``best_f``):
  ``runs`` is then 1 and ``batched`` false.
  ``n`` may change between asks (an initialisation step, HMFOA's one fly at a time).
* Seeds follow :func:`fofly._seeding.run_generators`: one ``Generator`` per run, so batched
  runs equal the same seeds run one at a time.
* ``nit`` counts completed iterations (the initialisation is iteration 0 and is not
  counted); ``stop`` is true once ``nit == max_iter``.
* ``state_dict()`` / ``load_state_dict()`` hold plain arrays, numbers, strings and the
  generators' ``bit_generator.state`` dicts (no pickle; a JSON round trip works), and
  :meth:`Algorithm.save` / :meth:`Algorithm.load` write and read them as one ``.npz`` file
  without pickle.  A restored run continues bit for bit.  A load is validated (types,
  shapes, generator states) and all-or-nothing: a refused load leaves the instance as it was.

**The author's face** (all public; a subclass never touches ``_private`` names):

* class metadata: ``name`` (registry name), ``display_name``, ``description`` (one line),
  ``paper`` (the citation it implements, or ``None``), ``defaults`` (hyper-parameters),
  ``default_pop_size``, ``min_pop_size``, ``supports_x0``, ``init_tells``;
* ``state_fields``: the algorithm's state, declared once (:class:`StateField`); the base
  saves, validates and restores it;
* hooks: :meth:`check_params`, :meth:`setup`, :meth:`derive`, :meth:`propose` and
  :meth:`observe` (return ``False`` when a tell did not complete an iteration: **the base
  counts iterations**, no algorithm sets ``nit``);
* what a hook reads: ``runs`` (R, always an int), ``rngs`` (one generator per run),
  :meth:`draw` / :meth:`random` (per-run draws, one generator call per run), ``run_best_x``
  ``(R, dim)`` / ``run_best_f`` ``(R,)`` / ``run_nfev`` ``(R,)`` (the run axis always kept),
  ``x0`` (``(R, dim)`` or ``None``), ``pending``, ``lower``, ``upper``, ``dim``,
  ``pop_size``, ``max_iter``, ``params``, ``nit``, ``initialized``.

Plugins written against 0.1 (``_init_state``, ``_ask``, ``_tell`` bumping ``nit``,
``_state_keys``, ``_check_params``, ``self._R``, ``self._rngs``, ``self._random``,
``self._draw``, ``self._best_x``) keep working, with a ``DeprecationWarning`` when the class
is defined.
"""

from __future__ import annotations

import json
import math
import numbers
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .._seeding import Seed, run_generators
from ..errors import ArgumentTypeError, ArgumentValueError, FoflyError, UnknownNameError

__all__ = ["Algorithm", "CheckpointError", "StateField", "resolve_bounds"]

#: checkpoint file format version (``Algorithm.save``)
CHECKPOINT_FORMAT = 1


class CheckpointError(FoflyError, ValueError):
    """A state dict or checkpoint file that cannot be loaded (the instance is left as it was)."""


def resolve_bounds(problem: Any = None, bounds: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) float64 arrays from a problem, a wrapped Gymnasium env or ``bounds``.

    Refuses (``ValueError``) non-finite bounds, ``lower >= upper`` and boxes whose width
    ``upper - lower`` overflows float64 (e.g. ``±1e308``): no algorithm could ask finite
    points in them.
    """
    if (problem is None) == (bounds is None):
        raise ArgumentTypeError("give exactly one of a problem (env) or bounds=(lower, upper)")
    if problem is not None:
        p = getattr(problem, "unwrapped", problem)
        if not (hasattr(p, "lower") and hasattr(p, "upper")):
            raise ArgumentTypeError(
                f"problem must be a fofly Problem (with lower/upper), got {type(problem).__name__}"
            )
        lower, upper = p.lower, p.upper
    else:
        try:
            lower, upper = bounds
        except (TypeError, ValueError):
            raise ArgumentTypeError("bounds must be a pair (lower, upper)") from None
    try:
        lower = np.array(lower, dtype=np.float64)
        upper = np.array(upper, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentTypeError("bounds must be two arrays of real numbers") from None
    if lower.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
        raise ArgumentValueError(
            f"bounds must be two 1-D arrays of equal length, got shapes "
            f"{lower.shape} and {upper.shape}"
        )
    if not (np.isfinite(lower).all() and np.isfinite(upper).all()) or np.any(lower >= upper):
        raise ArgumentValueError("bounds must be finite with lower < upper in every dimension")
    with np.errstate(over="ignore"):
        width = upper - lower
    if not np.isfinite(width).all():
        j = int(np.argmin(np.isfinite(width)))
        raise ArgumentValueError(
            f"bounds: the box width upper - lower overflows float64 in dimension {j} "
            f"([{lower[j]!r}, {upper[j]!r}]); rescale the problem"
        )
    return lower, upper


def _positive_int(name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ArgumentValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ArgumentValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# -- the state declaration -----------------------------------------------------------------
_DIMS = ("runs", "pop_size", "dim")
_ARRAY_DTYPES = {"float64": "fiu", "int64": "iu", "intp": "iu", "bool": "b"}
_SCALARS: dict[str, tuple[type, ...]] = {
    "int": (numbers.Integral,),
    "float": (numbers.Real,),
    "str": (str,),
    "bool": (bool, np.bool_),
    "plain": (object,),
}


@dataclass(frozen=True)
class StateField:
    """One entry of an algorithm's state, declared once in ``state_fields``.

    The value lives in the instance attribute ``name``; :meth:`Algorithm.state_dict` saves
    it, :meth:`Algorithm.load_state_dict` validates and restores it.  Build fields with
    :meth:`array` and :meth:`scalar`::

        state_fields = (
            StateField.array("centre", "runs", "dim"),           # float64 (R, dim)
            StateField.array("best", "runs", dtype="int64"),     # int64 (R,)
            StateField.scalar("phase", "str", choices=("a", "b")),
            StateField.array("pending_flies", "runs", None, "dim", optional=True),
        )

    A shape entry is an int, one of ``"runs"``, ``"pop_size"``, ``"dim"`` (the instance's
    values) or ``None`` (any length).  ``optional=True`` also accepts ``None``.  The
    ``"plain"`` scalar kind holds any plain data (numbers, strings, lists/dicts of them).
    """

    name: str
    kind: str  # "array" or a scalar kind: "int", "float", "str", "bool", "plain"
    dtype: str = "float64"
    shape: tuple[int | str | None, ...] = ()
    optional: bool = False
    choices: tuple[Any, ...] = ()

    @classmethod
    def array(
        cls, name: str, *shape: int | str | None, dtype: str = "float64", optional: bool = False
    ) -> StateField:
        """An array field of ``dtype`` (float64, int64, intp or bool) and ``shape``."""
        if dtype not in _ARRAY_DTYPES:
            raise ArgumentValueError(f"dtype must be one of {tuple(_ARRAY_DTYPES)}, got {dtype!r}")
        for s in shape:
            if not (s is None or s in _DIMS or (isinstance(s, int) and s >= 0)):
                raise ArgumentValueError(f"shape entries must be ints, None or {_DIMS}; got {s!r}")
        return cls(name, "array", dtype, tuple(shape), optional)

    @classmethod
    def scalar(
        cls, name: str, kind: str, *, optional: bool = False, choices: Sequence[Any] = ()
    ) -> StateField:
        """A scalar field: ``kind`` is "int", "float", "str", "bool" or "plain"."""
        if kind not in _SCALARS:
            raise ArgumentValueError(f"kind must be one of {tuple(_SCALARS)}, got {kind!r}")
        return cls(name, kind, optional=optional, choices=tuple(choices))

    def coerce(self, value: Any, algo: Algorithm) -> Any:
        """``value`` checked and converted to this field's type (a copy); ``CheckpointError``."""
        where = f"state[{self.name!r}]"
        if value is None:
            if self.optional:
                return None
            raise CheckpointError(f"{where} is None, but the field is not optional")
        if self.kind == "array":
            return _coerce_array(value, self.dtype, self._shape(algo), where)
        if self.kind == "plain":
            _check_plain_data(value, where)
            return _copy(value)
        if not isinstance(value, _SCALARS[self.kind]) or (
            self.kind in ("int", "float") and isinstance(value, (bool, np.bool_))
        ):
            raise CheckpointError(f"{where} must be a {self.kind}, got {type(value).__name__}")
        v = {"int": int, "float": float, "str": str, "bool": bool}[self.kind](value)
        if self.choices and v not in self.choices:
            raise CheckpointError(f"{where} must be one of {self.choices}, got {v!r}")
        return v

    def _shape(self, algo: Algorithm) -> tuple[int | None, ...]:
        return tuple(getattr(algo, s) if isinstance(s, str) else s for s in self.shape)


def _coerce_array(
    value: Any, dtype: str, shape: tuple[int | None, ...] | None, where: str
) -> np.ndarray:
    try:
        a = np.array(value)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{where} is not an array: {exc}") from None
    if a.dtype.kind not in _ARRAY_DTYPES[dtype] and not (a.size == 0 and a.dtype.kind == "f"):
        raise CheckpointError(f"{where} must be a {dtype} array, got dtype {a.dtype}")
    if shape is not None and (
        a.ndim != len(shape)
        or any(s is not None and s != n for s, n in zip(shape, a.shape, strict=True))
    ):
        want = tuple("*" if s is None else s for s in shape)
        raise CheckpointError(f"{where} must have shape {want}, got {a.shape}")
    return a.astype(np.intp if dtype == "intp" else dtype)


def _check_plain_data(value: Any, where: str) -> None:
    if value is None or isinstance(value, (bool, int, float, str, np.number, np.bool_)):
        return
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return
    if isinstance(value, (list, tuple)):
        for k, v in enumerate(value):
            _check_plain_data(v, f"{where}[{k}]")
        return
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        for k, v in value.items():
            _check_plain_data(v, f"{where}[{k!r}]")
        return
    raise CheckpointError(f"{where} holds a {type(value).__name__}, which is not plain data")


# -- 0.1 compatibility ---------------------------------------------------------------------
_LEGACY_HOOKS = {
    "_init_state": "setup",
    "_ask": "propose",
    "_tell": "observe",
    "_check_params": "check_params",
    "_state_keys": "state_fields",
}


class Algorithm:
    """Base class of ask/tell optimisers over a box (see the module docstring)."""

    #: registry name, e.g. ``"hmfoa"``
    name: ClassVar[str] = ""
    #: name shown in tables, plots and ``fofly list`` (a class that sets ``name`` but not
    #: this gets ``display_name = name``)
    display_name: ClassVar[str] = ""
    #: one line saying what the algorithm is
    description: ClassVar[str] = ""
    #: the citation of the paper it implements, or ``None``
    paper: ClassVar[str | None] = None
    #: hyper-parameters and their defaults (the paper's values)
    defaults: ClassVar[dict[str, Any]] = {}
    #: smallest population the algorithm can work with
    min_pop_size: ClassVar[int] = 1
    #: default population (the paper's benchmark setting)
    default_pop_size: ClassVar[int] = 60
    #: whether the algorithm uses ``x0`` (a starting point); others refuse it
    supports_x0: ClassVar[bool] = False
    #: the algorithm's state, declared once (see :class:`StateField`)
    state_fields: ClassVar[tuple[StateField, ...]] = ()
    #: number of tells that make up the initialisation (iteration 0); may be set in setup()
    init_tells: int = 1

    _legacy: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        old = [k for k in _LEGACY_HOOKS if k in cls.__dict__]
        if old:
            names = ", ".join(f"{k} -> {_LEGACY_HOOKS[k]}" for k in old)
            warnings.warn(
                f"{cls.__qualname__} uses fofly 0.1's private hooks ({names}); implement the "
                "public hooks instead (see 'Writing an optimiser' in the README)",
                DeprecationWarning,
                stacklevel=2,
            )
        # a 0.1 class (its _tell bumps nit itself) overrides _tell but not observe
        cls._legacy = cls.observe is Algorithm.observe and cls._tell is not Algorithm._tell
        if "_init_tells" in cls.__dict__ and "init_tells" not in cls.__dict__:
            cls.init_tells = cls.__dict__["_init_tells"]
        if "name" in cls.__dict__ and not cls.__dict__.get("display_name"):
            cls.display_name = cls.name  # a class that names itself is shown by that name

    def __init__(
        self,
        problem: Any = None,
        *,
        bounds: Any = None,
        pop_size: int | None = None,
        max_iter: int = 1000,
        seed: Seed = None,
        runs: int | None = None,
        x0: Any = None,
        **hyper: Any,
    ) -> None:
        self.lower, self.upper = resolve_bounds(problem, bounds)
        self.dim = self.lower.shape[0]
        self.pop_size = _positive_int(
            "pop_size",
            self.default_pop_size if pop_size is None else pop_size,
            self.min_pop_size,
        )
        self.max_iter = _positive_int("max_iter", max_iter)
        #: number of runs held (always an int; 1 when built with ``runs=None``)
        self.runs: int = 1 if runs is None else _positive_int("runs", runs)
        #: whether the user's face keeps the run axis (built with ``runs=R``)
        self.batched: bool = runs is not None
        unknown = sorted(set(hyper) - set(self.defaults))
        if unknown:
            accepted = ", ".join(sorted(self.defaults)) or "none"
            raise ArgumentTypeError(
                f"{type(self).__name__} got unknown hyper-parameter(s) {unknown}; "
                f"accepted: {accepted} (plus pop_size, max_iter, seed, runs, x0)"
            )
        self.params: dict[str, Any] = {**self.defaults, **hyper}
        self.check_params(self.params)
        self.x0 = self._resolve_x0(x0)
        self._rngs = run_generators(seed, runs)
        self._nit = 0
        self._ntold = 0
        self._nfev = np.zeros(self.runs, dtype=np.int64)
        self._best_x = np.full((self.runs, self.dim), np.nan)
        self._best_f = np.full(self.runs, np.inf)
        self._arange = np.arange(self.runs)
        self._pending: np.ndarray | None = None
        self.setup()
        self.derive()

    def _resolve_x0(self, x0: Any) -> np.ndarray | None:
        if x0 is None:
            return None
        if not self.supports_x0:
            raise ArgumentTypeError(
                f"{type(self).__name__} does not use x0 (supports_x0 is False); drop it"
            )
        try:
            x = np.array(x0, dtype=np.float64)
        except (TypeError, ValueError):
            raise ArgumentTypeError("x0 must be an array of real numbers") from None
        if x.shape == (self.dim,):
            x = np.broadcast_to(x, (self.runs, self.dim)).copy()
        if x.shape != (self.runs, self.dim):
            raise ArgumentValueError(
                f"x0 must have shape ({self.dim},) or (runs, dim) = ({self.runs}, {self.dim}), "
                f"got {x.shape}"
            )
        if not (np.isfinite(x).all() and (x >= self.lower).all() and (x <= self.upper).all()):
            raise ArgumentValueError("x0 must be finite and inside the box [lower, upper]")
        return x

    # -- the hooks a subclass implements -------------------------------------------------
    def check_params(self, params: dict[str, Any]) -> None:
        """Check (and normalise in place) the hyper-parameters; ``ValueError`` for a bad one."""
        if type(self)._check_params is not Algorithm._check_params:
            self._check_params(params)

    def setup(self) -> None:
        """Set up the declared state (before the first ask); the generators are ready."""
        if type(self)._init_state is not Algorithm._init_state:
            self._init_state()

    def derive(self) -> None:
        """Rebuild caches derived from the state: called after :meth:`setup` and every load."""

    def propose(self) -> np.ndarray:
        """The next candidates, shape ``(runs, n, dim)``, finite and inside the box."""
        if type(self)._ask is not Algorithm._ask:
            return self._ask()
        raise NotImplementedError(f"{type(self).__name__} must implement propose()")

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool | None:
        """Update the state with fitness ``F`` ``(runs, n)`` of the asked ``X`` ``(runs, n, dim)``.

        Return ``False`` when this tell did not complete an iteration (one fly of several,
        the first part of a generation); anything else counts one iteration.  The tells of
        the initialisation (the first ``init_tells``) never count.
        """
        if type(self)._tell is not Algorithm._tell:
            return self._tell(X, F)
        raise NotImplementedError(f"{type(self).__name__} must implement observe()")

    # 0.1's private hooks (deprecated): the public hooks above call them when overridden
    def _check_params(self, params: dict[str, Any]) -> None:
        pass

    def _init_state(self) -> None:
        pass

    def _ask(self) -> np.ndarray:
        raise NotImplementedError

    def _tell(self, X: np.ndarray, F: np.ndarray) -> None:
        raise NotImplementedError

    # -- the contract --------------------------------------------------------------------
    @property
    def nit(self) -> int:
        """Completed iterations (the initialisation, iteration 0, is not counted)."""
        return self._nit

    @nit.setter
    def nit(self, value: int) -> None:
        if not type(self)._legacy:
            raise AttributeError(
                "nit is counted by the base class: return False from observe() for a tell "
                "that did not complete an iteration"
            )
        self._nit = int(value)

    @property
    def stop(self) -> bool:
        """True once ``max_iter`` iterations are complete."""
        return self._nit >= self.max_iter

    @property
    def initialized(self) -> bool:
        """True once the initialisation (iteration 0) has been told."""
        return self._nit > 0 or self._ntold >= self.init_tells

    def ask(self) -> np.ndarray:
        """Candidates to evaluate: ``(runs, n, dim)``, or ``(n, dim)`` when ``runs`` is None."""
        if self._pending is not None:
            raise RuntimeError("ask() called twice without tell(): tell the fitness first")
        if self.stop:
            raise RuntimeError(
                f"the run is complete (nit = max_iter = {self.max_iter}); nothing to ask"
            )
        X = np.ascontiguousarray(self.propose(), dtype=np.float64)
        self._pending = X
        out = X.copy()
        return out if self.batched else out[0]

    def tell(self, X: Any, F: Any) -> None:
        """Report fitness ``F`` of the candidates ``X`` returned by the last ``ask()``.

        ``F`` must be real numbers (int or float; NaN, complex, strings and bools are a
        ``ValueError``), ``+inf`` allowed; a refused tell leaves the run as it was.
        """
        if self._pending is None:
            raise RuntimeError("tell() without a pending ask(): call ask() first")
        P = self._pending
        X = _real(X, "X")
        F = _real(F, "F")
        if not self.batched:
            X, F = X[None], F[None]
        if X.shape != P.shape:
            raise ValueError(
                f"X must have the asked shape {self._shape(P.shape)}, got {self._shape(X.shape)}"
            )
        if F.shape != P.shape[:2]:
            raise ValueError(
                f"F must have shape {self._shape(P.shape[:2])}, got {self._shape(F.shape)}"
            )
        same = X.tobytes() == P.tobytes() if X.size <= 4096 else False  # small: compare bytes
        if not (same or np.array_equal(X, P)):
            raise ValueError("X differs from the candidates returned by the last ask()")
        if P.shape[1] == 1:
            fk, xk = F[:, 0], P[:, 0]
        else:
            k = F.argmin(axis=1)  # a NaN, if any, is the argmin
            fk = F[self._arange, k]
            xk = P[self._arange, k]
        if math.isnan(fk.sum()) and np.isnan(fk).any():  # (the sum is NaN for inf - inf too)
            raise ValueError("F contains NaN; every fitness must be a number")
        self._pending = None
        self._nfev += F.shape[1]
        better = fk < self._best_f
        if better.any():
            np.copyto(self._best_f, fk, where=better)
            np.copyto(self._best_x, xk, where=better[:, None])
        was_init = self.initialized
        done = self.observe(P, F)
        self._ntold += 1
        if was_init and done is not False and not type(self)._legacy:
            self._nit += 1

    def close(self) -> None:
        """Release resources (worker threads, ...); a no-op unless a subclass holds some."""

    def _shape(self, shape: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(shape) if self.batched else tuple(shape[1:])

    # -- results (the user's face: squeezed when built with runs=None) -------------------
    def _squeeze(self, a: np.ndarray) -> Any:
        return a.copy() if self.batched else (float(a[0]) if a.ndim == 1 else a[0].copy())

    @property
    def best_x(self) -> np.ndarray:
        """Best candidate told so far: ``(runs, dim)``, or ``(dim,)`` when ``runs`` is None."""
        return self._squeeze(self._best_x)

    @property
    def best_f(self) -> Any:
        """Best fitness told so far: ``(runs,)`` array, or a float when ``runs`` is None."""
        return self._squeeze(self._best_f)

    @property
    def nfev(self) -> Any:
        """Evaluations told so far: ``(runs,)`` array, or an int when ``runs`` is None."""
        return self._nfev.copy() if self.batched else int(self._nfev[0])

    @property
    def pending(self) -> np.ndarray | None:
        """The candidates of the ask awaiting its tell, as ``ask()`` returned them, or None.

        A state restored between an ask and its tell has one: tell its fitness next.
        """
        if self._pending is None:
            return None
        return self._pending.copy() if self.batched else self._pending[0].copy()

    # -- what a hook reads (the run axis always kept) ---------------------------------------
    @property
    def rngs(self) -> list[np.random.Generator]:
        """One ``numpy.random.Generator`` per run; draw run r's numbers from ``rngs[r]``."""
        return self._rngs

    @property
    def run_best_x(self) -> np.ndarray:
        """Best candidate of every run, ``(runs, dim)`` (read-only; NaN before any tell)."""
        return _readonly(self._best_x)

    @property
    def run_best_f(self) -> np.ndarray:
        """Best fitness of every run, ``(runs,)`` (read-only; inf before any tell)."""
        return _readonly(self._best_f)

    @property
    def run_nfev(self) -> np.ndarray:
        """Evaluations told to every run, ``(runs,)`` (read-only)."""
        return _readonly(self._nfev)

    def draw(self, fn: Callable[[np.random.Generator], np.ndarray]) -> np.ndarray:
        """Stack ``fn(rng)`` over the runs' generators: one call per run, shape ``(runs, ...)``."""
        return np.stack([fn(g) for g in self._rngs])

    def random(self, *shape: int) -> np.ndarray:
        """``U(0, 1)`` numbers of shape ``(runs, *shape)``: one ``random(out=...)`` call per run.

        Equals ``self.draw(lambda g: g.random(shape))`` without the extra copy.
        """
        out = np.empty((self.runs, *shape))
        for g, o in zip(self._rngs, out, strict=True):
            g.random(out=o)
        return out

    # 0.1's private names (deprecated aliases)
    @property
    def _R(self) -> int:
        return self.runs

    def _draw(self, fn: Callable[[np.random.Generator], np.ndarray]) -> np.ndarray:
        return self.draw(fn)

    def _random(self, *shape: int) -> np.ndarray:
        return self.random(*shape)

    @property
    def _init_tells(self) -> int:
        return self.init_tells

    @_init_tells.setter
    def _init_tells(self, value: int) -> None:
        self.init_tells = value

    # -- checkpointing ---------------------------------------------------------------------
    def _settings(self) -> dict[str, Any]:
        return {
            "dim": self.dim,
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            "params": _copy(self.params),
        }

    def _fields(self) -> tuple[StateField, ...]:
        if self.state_fields:
            return self.state_fields
        keys = getattr(type(self), "_state_keys", ())  # 0.1: untyped attribute names
        return tuple(StateField.scalar(k, "plain", optional=True) for k in keys)

    def state_dict(self) -> dict[str, Any]:
        """The full state as plain arrays, numbers, strings and generator-state dicts."""
        head = {"algorithm": self.name or type(self).__name__, "settings": self._settings()}
        return head | self._snapshot()

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`state_dict` (of the same algorithm and settings).

        Everything is checked before anything changes (types, shapes, generator states):
        a refused load raises :class:`CheckpointError` (a ``ValueError``) and leaves the
        instance as it was.  Lists in place of arrays (a JSON round trip) are accepted.
        """
        new = self._validate_state(sd)
        old = self._snapshot()
        try:
            self._assign(new)
            self.derive()
        except BaseException:
            self._assign(old)
            self.derive()
            raise

    def _snapshot(self) -> dict[str, Any]:
        return {
            "nit": self._nit,
            "ntold": self._ntold,
            "nfev": self._nfev.copy(),
            "best_x": self._best_x.copy(),
            "best_f": self._best_f.copy(),
            "pending": None if self._pending is None else self._pending.copy(),
            "rng": [g.bit_generator.state for g in self._rngs],
            "state": {f.name: _copy(getattr(self, f.name, None)) for f in self._fields()},
        }

    def _assign(self, new: dict[str, Any]) -> None:
        self._nit = new["nit"]
        self._ntold = new["ntold"]
        self._nfev = new["nfev"]
        self._best_x = new["best_x"]
        self._best_f = new["best_f"]
        self._pending = new["pending"]
        for g, s in zip(self._rngs, new["rng"], strict=True):
            g.bit_generator.state = s
        for k, v in new["state"].items():
            setattr(self, k, v)

    def _validate_state(self, sd: Any) -> dict[str, Any]:
        name = self.name or type(self).__name__
        if not isinstance(sd, dict):
            raise CheckpointError(f"a state dict must be a dict, got {type(sd).__name__}")
        missing = {"algorithm", "nit", "nfev", "best_x", "best_f", "rng", "state"} - set(sd)
        if missing:
            raise CheckpointError(f"state_dict lacks entries {sorted(missing)}")
        if sd["algorithm"] != name:
            raise CheckpointError(f"state_dict is of {sd['algorithm']!r}, not {name!r}")
        saved = sd.get("settings")
        if saved is not None and _canonical(saved) != _canonical(self._settings()):
            raise CheckpointError(
                f"state_dict was saved with settings {saved}, this instance has "
                f"{self._settings()}; build the algorithm with the same settings"
            )
        R, D = self.runs, self.dim
        if np.shape(sd["best_x"]) != (R, D):
            raise CheckpointError(
                f"state_dict holds {np.shape(sd['best_x'])} best_x, this instance expects "
                f"{(R, D)} (runs x dim must match)"
            )
        new: dict[str, Any] = {}
        for key in ("nit", "ntold"):
            v = sd.get(key, 0)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
                raise CheckpointError(f"state_dict[{key!r}] must be an integer >= 0, got {v!r}")
            new[key] = int(v)
        if new["nit"] > self.max_iter:
            raise CheckpointError(f"state_dict['nit'] = {new['nit']} > max_iter = {self.max_iter}")
        new["nfev"] = _coerce_array(sd["nfev"], "int64", (R,), "state_dict['nfev']")
        if (new["nfev"] < 0).any():
            raise CheckpointError("state_dict['nfev'] must be >= 0")
        new["best_x"] = _coerce_array(sd["best_x"], "float64", (R, D), "state_dict['best_x']")
        new["best_f"] = _coerce_array(sd["best_f"], "float64", (R,), "state_dict['best_f']")
        p = sd.get("pending")
        if p is not None:
            p = _coerce_array(p, "float64", (R, None, D), "state_dict['pending']")
            if p.shape[1] < 1 or not (np.isfinite(p).all() and (p >= self.lower).all()):
                raise CheckpointError("state_dict['pending'] must be finite candidates in the box")
            if not (p <= self.upper).all():
                raise CheckpointError("state_dict['pending'] must be finite candidates in the box")
        new["pending"] = p
        new["rng"] = self._validate_rng(sd["rng"])
        state = sd["state"]
        if not isinstance(state, dict):
            raise CheckpointError("state_dict['state'] must be a dict")
        fields = self._fields()
        missing = {f.name for f in fields} - set(state)
        if missing:
            raise CheckpointError(f"state_dict lacks state entries {sorted(missing)}")
        new["state"] = {f.name: f.coerce(state[f.name], self) for f in fields}
        return new

    def _validate_rng(self, states: Any) -> list[dict[str, Any]]:
        if not isinstance(states, (list, tuple)) or len(states) != self.runs:
            n = len(states) if isinstance(states, (list, tuple)) else type(states).__name__
            raise CheckpointError(
                f"state_dict['rng'] must hold one generator state per run ({self.runs}), got {n}"
            )
        out = []
        for r, (g, s) in enumerate(zip(self._rngs, states, strict=True)):
            kind = type(g.bit_generator)
            if not isinstance(s, dict) or s.get("bit_generator") != kind.__name__:
                raise CheckpointError(
                    f"state_dict['rng'][{r}] is not a {kind.__name__} state: {str(s)[:80]}"
                )
            probe = kind()
            try:
                probe.state = s
            except (TypeError, ValueError, KeyError, OverflowError) as exc:
                raise CheckpointError(f"state_dict['rng'][{r}] is not valid: {exc}") from None
            out.append(probe.state)
        return out

    # -- checkpoint files ------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the run's full state to ``path`` (a ``.npz`` file, no pickle); returns it.

        The file holds the settings, the bounds and :meth:`state_dict`: arrays as ``.npz``
        members, everything else as one JSON document.  :meth:`load` rebuilds the instance.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        arrays: dict[str, np.ndarray] = {}
        doc = {
            "format": CHECKPOINT_FORMAT,
            "algorithm": self.name or type(self).__name__,
            "class": f"{type(self).__module__}:{type(self).__qualname__}",
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            "runs": self.runs if self.batched else None,
            "params": _to_json(self.params, arrays),
            "x0": None if self.x0 is None else self.x0.tolist(),
            "state": _to_json(self.state_dict(), arrays),
        }
        text = json.dumps(doc, allow_nan=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, __json__=np.array(text), **arrays)
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Algorithm:
        """Rebuild an algorithm saved by :meth:`save` and restore its state.

        Called on :class:`Algorithm`, the class is found in the registry by the saved name;
        called on a subclass, that class is used.  No pickle is involved
        (``allow_pickle=False``); a damaged file is a :class:`CheckpointError`.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as z:
                members = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError) as exc:
            raise CheckpointError(f"cannot read checkpoint {str(path)!r}: {exc}") from None
        try:
            doc = json.loads(str(members.pop("__json__")))
        except (KeyError, ValueError) as exc:
            raise CheckpointError(f"{str(path)!r} is not a fofly checkpoint: {exc}") from None
        if not isinstance(doc, dict) or doc.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{str(path)!r} is not a fofly checkpoint of format 1")
        try:
            target = cls
            if cls is Algorithm:
                from . import get

                try:
                    target = get(doc["algorithm"])
                except UnknownNameError as exc:
                    raise CheckpointError(
                        f"{str(path)!r} holds algorithm {doc['algorithm']!r}, which is not "
                        f"registered ({exc}); load it with its class, TheClass.load(path), or "
                        "give the class the name it is registered under"
                    ) from None
            elif (cls.name or cls.__name__) != doc["algorithm"]:
                raise CheckpointError(f"{str(path)!r} holds {doc['algorithm']!r}, not {cls.name!r}")
            params = _from_json(doc["params"], members)
            state = _from_json(doc["state"], members)
            algo = target(
                bounds=(doc["lower"], doc["upper"]),
                pop_size=doc["pop_size"],
                max_iter=doc["max_iter"],
                runs=doc["runs"],
                seed=_generators_like(state, doc["runs"]),
                x0=doc.get("x0"),
                **params,
            )
        except KeyError as exc:
            raise CheckpointError(f"{str(path)!r} lacks the entry {exc}") from None
        algo.load_state_dict(state)
        return algo


def _generators_like(state: Any, runs: int | None) -> Any:
    """Fresh generators of the saved bit-generator kinds (PCG64, Philox, ...), else None."""
    states = state.get("rng") if isinstance(state, dict) else None
    if not isinstance(states, list) or len(states) != (1 if runs is None else runs):
        return None  # the load refuses it with the reason
    kinds = [
        getattr(np.random, str(s.get("bit_generator")), None) for s in states if isinstance(s, dict)
    ]
    if len(kinds) != len(states) or not all(
        isinstance(k, type) and issubclass(k, np.random.BitGenerator) for k in kinds
    ):
        return None
    return [np.random.Generator(k()) for k in kinds]


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


def _to_json(v: Any, arrays: dict[str, np.ndarray]) -> Any:
    """Plain data with every array moved to ``arrays`` (referenced by key)."""
    if isinstance(v, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = v
        return {"__array__": key}
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_to_json(x, arrays) for x in v]
    if isinstance(v, dict):
        return {str(k): _to_json(x, arrays) for k, x in v.items()}
    return v


def _from_json(v: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(v, dict):
        if set(v) == {"__array__"}:
            try:
                return np.array(arrays[v["__array__"]])
            except (KeyError, TypeError):
                raise CheckpointError(
                    f"the checkpoint lacks the array {v['__array__']!r}"
                ) from None
        return {k: _from_json(x, arrays) for k, x in v.items()}
    if isinstance(v, list):
        return [_from_json(x, arrays) for x in v]
    return v


def _canonical(v: Any) -> Any:
    """Plain data with tuples as lists and numpy scalars as Python numbers (for comparing)."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_canonical(x) for x in v]
    if isinstance(v, dict):
        return {k: _canonical(x) for k, x in v.items()}
    return v


def _choice(name: str, value: Any, allowed: tuple[Any, ...]) -> Any:
    """Check a categorical hyper-parameter: ``ValueError`` naming the value and the options."""
    if isinstance(value, str) and value in allowed:
        return value
    raise ArgumentValueError(f"{name} must be one of {allowed}, got {value!r}")


def _copy(v: Any) -> Any:
    """A deep copy of plain state data (arrays, numbers, and lists/tuples/dicts of them)."""
    if isinstance(v, np.ndarray):
        return v.copy()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return type(v)(_copy(x) for x in v)
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    return v


def _real(a: Any, what: str) -> np.ndarray:
    """``a`` as a float64 array; ``ValueError`` unless it holds real numbers (no complex/str)."""
    if type(a) is np.ndarray and a.dtype == np.float64:  # the common case, no copy
        return a
    a = np.asarray(_to_numpy(a))
    if a.dtype.kind not in "fiu":
        hint = " (complex values: the imaginary part would be lost)" if a.dtype.kind == "c" else ""
        raise ValueError(f"{what} must be real numbers, got dtype {a.dtype}{hint}")
    return a.astype(np.float64, copy=False)


def _to_numpy(F: Any) -> Any:
    if type(F).__module__.startswith("torch"):
        return F.detach().cpu().numpy()
    return F
