"""The ask/tell contract every fofly optimiser follows (built-in or plugin).

Modelled on evosax's strategy base: public :meth:`Algorithm.ask` / :meth:`Algorithm.tell`
check the contract and delegate to a subclass's private ``_ask`` / ``_tell``; state and
parameters are plain data.

* Construction from a problem (a fofly :class:`~fofly.envs.Problem`, a Gymnasium env wrapping
  one, or ``bounds=(lower, upper)``) with ``pop_size``, ``max_iter``, ``seed``, ``runs`` and
  the algorithm's own hyper-parameters (paper values as defaults; unknown names are a
  ``TypeError`` listing the accepted ones).
* ``runs=R`` holds R independent runs as one batched state: ``ask()`` returns candidates of
  shape ``(R, n, dim)`` and ``tell`` takes fitness ``(R, n)``; with ``runs=None`` the run
  axis is dropped (``(n, dim)`` and ``(n,)``).  ``n`` may change between asks (an
  initialisation step, HMFOA's one fly at a time).
* Seeds follow :func:`fofly._seeding.run_generators`: one ``Generator`` per run, so batched
  runs equal the same seeds run one at a time.
* ``nit`` counts completed iterations (the initialisation is iteration 0 and is not counted);
  ``stop`` is true once ``nit == max_iter``.  ``initialized`` turns true once the
  initialisation is told: by default after the first ``tell``; a subclass whose
  initialisation takes several asks sets ``_init_tells`` (e.g. LGMS-FOA: incumbent, then
  generation 0).
* ``state_dict()`` / ``load_state_dict()`` hold plain arrays, numbers and the generators'
  ``bit_generator.state`` dicts (no pickle): a restored run continues identically.

Subclasses set ``name``, ``defaults`` (hyper-parameter defaults) and ``_state_keys`` (the
attribute names of their state arrays), and implement ``_init_state``, ``_ask`` and
``_tell``.  Generation-synchronous algorithms draw each run's random numbers from that run's
generator with one call per run (see :meth:`Algorithm._draw`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from .._seeding import Seed, run_generators

__all__ = ["Algorithm", "resolve_bounds"]


def resolve_bounds(problem: Any = None, bounds: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) float64 arrays from a problem, a wrapped Gymnasium env or ``bounds``."""
    if (problem is None) == (bounds is None):
        raise TypeError("give exactly one of a problem (env) or bounds=(lower, upper)")
    if problem is not None:
        p = getattr(problem, "unwrapped", problem)
        if not (hasattr(p, "lower") and hasattr(p, "upper")):
            raise TypeError(
                f"problem must be a fofly Problem (with lower/upper), got {type(problem).__name__}"
            )
        lower, upper = p.lower, p.upper
    else:
        try:
            lower, upper = bounds
        except (TypeError, ValueError):
            raise TypeError("bounds must be a pair (lower, upper)") from None
    lower = np.array(lower, dtype=np.float64)
    upper = np.array(upper, dtype=np.float64)
    if lower.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
        raise ValueError(
            f"bounds must be two 1-D arrays of equal length, got shapes "
            f"{lower.shape} and {upper.shape}"
        )
    if not (np.isfinite(lower).all() and np.isfinite(upper).all()) or np.any(lower >= upper):
        raise ValueError("bounds must be finite with lower < upper in every dimension")
    return lower, upper


def _positive_int(name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


class Algorithm:
    """Base class of ask/tell optimisers over a box (see the module docstring)."""

    #: registry name, e.g. ``"hmfoa"``
    name: ClassVar[str] = ""
    #: hyper-parameters and their defaults (the paper's values)
    defaults: ClassVar[dict[str, Any]] = {}
    #: attribute names of the per-algorithm state saved by ``state_dict``
    _state_keys: ClassVar[tuple[str, ...]] = ()
    #: smallest population the algorithm can work with
    min_pop_size: ClassVar[int] = 1
    #: default population (the paper's benchmark setting)
    default_pop_size: ClassVar[int] = 60
    #: number of tells that make up the initialisation (iteration 0); may be set per instance
    _init_tells: int = 1

    def __init__(
        self,
        problem: Any = None,
        *,
        bounds: Any = None,
        pop_size: int | None = None,
        max_iter: int = 1000,
        seed: Seed = None,
        runs: int | None = None,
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
        self.runs = None if runs is None else _positive_int("runs", runs)
        self._R = 1 if runs is None else self.runs
        unknown = sorted(set(hyper) - set(self.defaults))
        if unknown:
            accepted = ", ".join(sorted(self.defaults)) or "none"
            raise TypeError(
                f"{type(self).__name__} got unknown hyper-parameter(s) {unknown}; "
                f"accepted: {accepted} (plus pop_size, max_iter, seed, runs)"
            )
        self.params: dict[str, Any] = {**self.defaults, **hyper}
        self._check_params(self.params)
        self._rngs = run_generators(seed, runs)
        self.nit = 0
        self._ntold = 0
        self._nfev = np.zeros(self._R, dtype=np.int64)
        self._best_x = np.full((self._R, self.dim), np.nan)
        self._best_f = np.full(self._R, np.inf)
        self._arange = np.arange(self._R)
        self._pending: np.ndarray | None = None
        self._init_state()

    # -- to implement ------------------------------------------------------------------
    def _check_params(self, params: dict[str, Any]) -> None:
        """Raise ``ValueError`` for a bad hyper-parameter value."""

    def _init_state(self) -> None:
        """Set up the state arrays (before the first ask)."""

    def _ask(self) -> np.ndarray:
        """Candidates of shape ``(R, n, dim)``, finite and inside the box."""
        raise NotImplementedError

    def _tell(self, X: np.ndarray, F: np.ndarray) -> None:
        """Update the state with fitness ``F`` (R, n) of the asked ``X``; bump ``nit``."""
        raise NotImplementedError

    # -- the contract --------------------------------------------------------------------
    @property
    def stop(self) -> bool:
        """True once ``max_iter`` iterations are complete."""
        return self.nit >= self.max_iter

    def ask(self) -> np.ndarray:
        """Candidates to evaluate: ``(runs, n, dim)``, or ``(n, dim)`` when ``runs`` is None."""
        if self._pending is not None:
            raise RuntimeError("ask() called twice without tell(): tell the fitness first")
        if self.stop:
            raise RuntimeError(
                f"the run is complete (nit = max_iter = {self.max_iter}); nothing to ask"
            )
        X = np.ascontiguousarray(self._ask(), dtype=np.float64)
        self._pending = X
        out = X.copy()
        return out if self.runs is not None else out[0]

    def tell(self, X: Any, F: Any) -> None:
        """Report fitness ``F`` of the candidates ``X`` returned by the last ``ask()``."""
        if self._pending is None:
            raise RuntimeError("tell() without a pending ask(): call ask() first")
        P = self._pending
        X = np.asarray(X, dtype=np.float64)
        F = np.asarray(_to_numpy(F), dtype=np.float64)
        if self.runs is None:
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
        self._tell(P, F)
        self._ntold += 1

    @property
    def initialized(self) -> bool:
        """True once the initialisation (iteration 0) has been told."""
        return self.nit > 0 or self._ntold >= self._init_tells

    def close(self) -> None:
        """Release resources (worker threads, ...); a no-op unless a subclass holds some."""

    def _shape(self, shape: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(shape) if self.runs is not None else tuple(shape[1:])

    # -- results -----------------------------------------------------------------------------
    def _squeeze(self, a: np.ndarray) -> Any:
        return a.copy() if self.runs is not None else (float(a[0]) if a.ndim == 1 else a[0].copy())

    @property
    def best_x(self) -> np.ndarray:
        """Best candidate told so far: ``(runs, dim)`` or ``(dim,)``."""
        return self._squeeze(self._best_x)

    @property
    def best_f(self) -> Any:
        """Best fitness told so far: ``(runs,)`` array or a float."""
        return self._squeeze(self._best_f)

    @property
    def nfev(self) -> Any:
        """Evaluations told so far: ``(runs,)`` array or an int."""
        return self._nfev.copy() if self.runs is not None else int(self._nfev[0])

    # -- randomness --------------------------------------------------------------------------
    def _draw(self, fn: Callable[[np.random.Generator], np.ndarray]) -> np.ndarray:
        """Stack ``fn(rng)`` over the runs' generators: one call per run, shape (R, ...)."""
        return np.stack([fn(g) for g in self._rngs])

    def _random(self, *shape: int) -> np.ndarray:
        """``U(0, 1)`` numbers of shape ``(R, *shape)``: one ``random(out=...)`` call per run.

        Equals ``self._draw(lambda g: g.random(shape))`` without the extra copy.
        """
        out = np.empty((self._R, *shape))
        for g, o in zip(self._rngs, out, strict=True):
            g.random(out=o)
        return out

    # -- checkpointing ---------------------------------------------------------------------
    def _settings(self) -> dict[str, Any]:
        return {
            "dim": self.dim,
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            "params": _copy(self.params),
        }

    def state_dict(self) -> dict[str, Any]:
        """The full state as plain arrays, numbers and generator-state dicts (no pickle)."""
        state = {k: _copy(getattr(self, k)) for k in self._state_keys}
        return {
            "algorithm": self.name or type(self).__name__,
            "settings": self._settings(),
            "nit": self.nit,
            "ntold": self._ntold,
            "nfev": self._nfev.copy(),
            "best_x": self._best_x.copy(),
            "best_f": self._best_f.copy(),
            "pending": None if self._pending is None else self._pending.copy(),
            "rng": [g.bit_generator.state for g in self._rngs],
            "state": state,
        }

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`state_dict` of the same algorithm and settings."""
        name = self.name or type(self).__name__
        if sd.get("algorithm") != name:
            raise ValueError(f"state_dict is of {sd.get('algorithm')!r}, not {name!r}")
        if np.shape(sd["best_x"]) != self._best_x.shape:
            raise ValueError(
                f"state_dict holds {np.shape(sd['best_x'])} best_x, this instance "
                f"expects {self._best_x.shape} (runs x dim must match)"
            )
        saved = sd.get("settings")
        if saved is not None and _copy(saved) != self._settings():
            raise ValueError(
                f"state_dict was saved with settings {saved}, this instance has "
                f"{self._settings()}; build the algorithm with the same settings"
            )
        missing = set(self._state_keys) - set(sd["state"])
        if missing:
            raise ValueError(f"state_dict lacks state entries {sorted(missing)}")
        self.nit = int(sd["nit"])
        self._ntold = int(sd.get("ntold", 0))
        self._nfev = np.array(sd["nfev"], dtype=np.int64)
        self._best_x = np.array(sd["best_x"], dtype=np.float64)
        self._best_f = np.array(sd["best_f"], dtype=np.float64)
        self._pending = None if sd["pending"] is None else np.array(sd["pending"])
        for g, s in zip(self._rngs, sd["rng"], strict=True):
            g.bit_generator.state = s
        for k in self._state_keys:
            setattr(self, k, _copy(sd["state"][k]))


def _choice(name: str, value: Any, allowed: tuple[Any, ...]) -> Any:
    """Check a categorical hyper-parameter: ``ValueError`` naming the value and the options."""
    if isinstance(value, str) and value in allowed:
        return value
    raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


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


def _to_numpy(F: Any) -> Any:
    if type(F).__module__.startswith("torch"):
        return F.detach().cpu().numpy()
    return F
