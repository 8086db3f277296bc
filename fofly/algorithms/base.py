"""The ask/tell contract every fofly optimiser follows (built-in or plugin).

A user drives an optimiser with :meth:`Algorithm.ask` / :meth:`Algorithm.tell` (or
:func:`fofly.minimize`); an author writes a subclass that implements a few public hooks.
The docs page "Extending" (docs/extending.md, "Writing an optimiser") walks through one.

**The user's face.**

* Construction from a problem (a fofly :class:`~fofly.envs.Problem`, a Gymnasium env wrapping
  one, or ``bounds=``: one ``(min, max)`` pair per dimension or a
  :class:`scipy.optimize.Bounds`, as scipy reads them) with ``pop_size``, ``max_iter``,
  ``seed``, ``runs``, ``x0`` and the algorithm's own hyper-parameters (the paper's values
  as defaults; unknown names are a ``TypeError`` listing the accepted ones).
* ``runs=R`` holds R independent runs as one batched state: ``ask()`` returns candidates of
  shape ``(R, n, dim)`` and ``tell`` takes fitness ``(R, n)``; with ``runs=None`` the run
  axis is dropped from what the user sees (``(n, dim)``, ``(n,)``, a float ``best_f``):
  ``runs`` is then 1 and ``batched`` false.
  ``n`` may change between asks (an initialisation step, HMFOA's one fly at a time).
* Seeds follow :func:`fofly._seeding.run_generators`: one ``Generator`` per run, so batched
  runs equal the same seeds run one at a time.
* ``nit`` counts completed iterations (the initialisation is iteration 0 and is not
  counted); ``stop`` is true once ``nit == max_iter``, or, with ``max_evals=``, once the
  next ask would take a run past that many evaluations (``max_iter`` then defaults to
  :meth:`Algorithm.iterations_for`, and the last iteration may be cut short).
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
  ``pop_size``, ``max_iter``, ``max_evals``, ``params``, ``nit``, ``initialized``;
* :meth:`iterations_for`: the ``max_iter`` an evaluation budget gives (override it when an
  iteration does not cost ``pop_size`` evaluations).

* padding: a proposal whose runs ask different numbers of candidates is stacked with
  :meth:`pad_asks` (or declared with :meth:`mark_padding`); the padding rows are evaluated
  but not counted in ``nfev``.

An algorithm is a context manager: ``with fofly.algorithms.make(...) as algo:`` calls
:meth:`close` at the end of the block.  The state schema lives in
:mod:`fofly.algorithms.state`, checkpoint files in :mod:`fofly.algorithms.checkpoint`.

Plugins written against 0.1 (``_init_state``, ``_ask``, ``_tell`` bumping ``nit``,
``_state_keys``, ``_check_params``, ``self._R``, ``self._random``, ``self._draw``) keep
working until 0.3, with a ``DeprecationWarning`` when the class is defined: the mapping is
in :mod:`fofly._compat` (docs/compat.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .. import _compat
from .._box import check_box, read_bounds
from .._seeding import Seed, run_generators
from ..errors import ArgumentTypeError, ArgumentValueError, MissingDependencyError, check_int
from . import checkpoint
from .state import CheckpointError as CheckpointError  # importable here as in 0.2
from .state import StateField, _copy, validate_state

__all__ = ["CHECKPOINT_FORMAT", "Algorithm", "incumbents", "resolve_bounds"]

CHECKPOINT_FORMAT = checkpoint.CHECKPOINT_FORMAT


def resolve_bounds(problem: Any = None, bounds: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) float64 arrays from a problem, a wrapped Gymnasium env or ``bounds``.

    ``bounds`` is read as scipy reads it (:func:`fofly._box.read_bounds`): a
    :class:`scipy.optimize.Bounds` or one ``(min, max)`` pair per dimension.  Refuses
    (``ValueError``) non-finite bounds, ``lower >= upper`` and boxes whose width
    ``upper - lower`` overflows float64 (e.g. ``±1e308``): no algorithm could ask finite
    points in them.
    """
    if (problem is None) == (bounds is None):
        raise ArgumentTypeError(
            "give exactly one of a problem (env) or bounds=[(min, max), ...] (one pair per "
            "dimension)"
        )
    if bounds is not None:
        return read_bounds(bounds, stacklevel=3)
    p = getattr(problem, "unwrapped", problem)
    if not (hasattr(p, "lower") and hasattr(p, "upper")):
        raise ArgumentTypeError(
            f"problem must be a fofly Problem (with lower/upper), got {type(problem).__name__}"
        )
    try:
        lower = np.array(p.lower, dtype=np.float64)
        upper = np.array(p.upper, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentTypeError("the problem's bounds must be arrays of real numbers") from None
    return check_box(lower, upper, name="bounds")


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
    #: a hint for the bench's scheduler, which starts the costliest cells first: the
    #: algorithm's own work per evaluation relative to the FOA family's (measured: HMFOA 4,
    #: scipy-DE 13, the library adapters ~85); the budget and the runs do the rest
    relative_cost: ClassVar[float] = 1.0

    # set by fofly._compat for a 0.1 class whose _tell counts nit itself
    _nit_by_tell: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _compat.adapt_algorithm(cls, lambda k: StateField.scalar(k, "plain", optional=True))
        if "name" in cls.__dict__ and not cls.__dict__.get("display_name"):
            cls.display_name = cls.name  # a class that names itself is shown by that name

    def __init__(
        self,
        problem: Any = None,
        *,
        bounds: Any = None,
        pop_size: int | None = None,
        max_iter: int | None = None,
        max_evals: int | None = None,
        seed: Seed = None,
        runs: int | None = None,
        x0: Any = None,
        **hyper: Any,
    ) -> None:
        self.lower, self.upper = resolve_bounds(problem, bounds)
        self.dim = self.lower.shape[0]
        self.pop_size = check_int(
            "pop_size",
            self.default_pop_size if pop_size is None else pop_size,
            minimum=self.min_pop_size,
        )
        #: the evaluation budget of each run (``None``: only ``max_iter`` bounds the run)
        self.max_evals: int | None = (
            None if max_evals is None else check_int("max_evals", max_evals, minimum=1)
        )
        derived = max_iter is None and self.max_evals is not None
        if max_iter is None:  # with a budget: provisional until the parameters are checked
            max_iter = 1000 if self.max_evals is None else self._coco_iterations(self.max_evals)
        self.max_iter = check_int("max_iter", max_iter, minimum=1)
        #: number of runs held (always an int; 1 when built with ``runs=None``)
        self.runs: int = 1 if runs is None else check_int("runs", runs, minimum=1)
        #: whether the user's face keeps the run axis (built with ``runs=R``)
        self.batched: bool = runs is not None
        unknown = sorted(set(hyper) - set(self.defaults))
        if unknown:
            accepted = ", ".join(sorted(self.defaults)) or "none"
            raise ArgumentTypeError(
                f"{type(self).__name__} got unknown hyper-parameter(s) {unknown}; "
                f"accepted: {accepted} (plus pop_size, max_iter, max_evals, seed, runs, x0)"
            )
        self.params: dict[str, Any] = {**self.defaults, **hyper}
        self.check_params(self.params)
        if derived and self.max_evals is not None:
            self.max_iter = check_int(
                "max_iter", self.iterations_for(self.max_evals), minimum=1, expected=">= 1"
            )
        self.x0 = self._resolve_x0(x0)
        self._rngs = run_generators(seed, runs)
        self._nit = 0
        self._ntold = 0
        self._nfev = np.zeros(self.runs, dtype=np.int64)
        self._best_x = np.full((self.runs, self.dim), np.nan)
        self._best_f = np.full(self.runs, np.inf)
        self._arange = np.arange(self.runs)
        self._pending: np.ndarray | None = None
        self._rows: np.ndarray | None = None  # real rows per run of the latest proposal
        self._handed = True  # whether the pending ask was returned by ask() (see stop)
        self._spent = False  # whether the budget (max_evals) is spent (see stop)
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

    def setup(self) -> None:
        """Set up the declared state (before the first ask); the generators are ready."""

    def derive(self) -> None:
        """Rebuild caches derived from the state: called after :meth:`setup` and every load."""

    def propose(self) -> np.ndarray:
        """The next candidates, shape ``(runs, n, dim)``, finite and inside the box.

        Rows that are padding (a run that asks fewer than ``n``) are declared with
        :meth:`pad_asks` or :meth:`mark_padding`.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement propose()")

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool | None:
        """Update the state with fitness ``F`` ``(runs, n)`` of the asked ``X`` ``(runs, n, dim)``.

        Return ``False`` when this tell did not complete an iteration (one fly of several,
        the first part of a generation); anything else counts one iteration.  The tells of
        the initialisation (the first ``init_tells``) never count.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement observe()")

    def fused_iteration(self, fitness: Any) -> Any:
        """Run one whole iteration in compiled code, evaluating through ``fitness``; or ``None``.

        The optional hook of a *fused* run: ``fitness`` is a problem's
        :class:`~fofly.envs.CompiledFitness` (``fitness.kernel(X, out, fitness.args)``, which
        numba-compiled code can call).  Do exactly what the iteration's asks and tells would
        do -- the same draws from the same generators, the same candidates, the same update
        order, the same state afterwards -- and return every evaluation of the iteration in
        the order the asks would have made them, in one of two forms:

        * ``(X, F)``, arrays ``(k, runs, dim)`` and ``(k, runs)``: k asks of one candidate
          per run, laid out fly-major (HMFOA's real-time flies);
        * a ``list`` of ``(X, F)`` pairs, one per ask, each as that ask and its tell would
          hold it: ``(runs, n, dim)`` and ``(runs, n)`` (a generation of n flies is one
          pair; AE-LGMS-FOA's flies and then its averaged point are two).

        The base then counts them and keeps the bests as the tells would
        (:meth:`step_fused`).  Return ``None`` (the default) where no compiled iteration
        applies (this state, these settings, no numba): the caller goes on with ask/tell.
        Called only between iterations (after the initialisation, with no ask pending).
        """
        return None

    def step_fused(self, fitness: Any) -> Any:
        """One iteration through :meth:`fused_iteration`, for a loop that owns the problem.

        Returns what :meth:`fused_iteration` returned (``(X, F)`` or a list of them, in
        evaluation order) after counting them (``nfev``, the bests, ``ntold``, ``nit``) as
        the tells would, so the caller can record them on the problem; ``None`` when the
        algorithm offers no compiled iteration here (nothing changed: ask and tell
        instead).  Not offered while an ask is pending, before the initialisation is told,
        once the run is complete, or with a budget in evaluations (an iteration may not fit
        it).
        """
        if (
            self._pending is not None
            or not self.initialized
            or self.stop
            or getattr(self, "max_evals", None) is not None
        ):
            return None
        out = self.fused_iteration(fitness)
        if out is None:
            return None
        if isinstance(out, list):
            self._count_asks(out)
            return out
        X, F = out
        k = F.shape[0]
        if F.shape != (k, self.runs) or X.shape != (k, self.runs, self.dim):
            raise ValueError(
                f"fused_iteration must return X (k, runs, dim) and F (k, runs), got "
                f"{X.shape} and {F.shape}"
            )
        first = F.argmin(axis=0)  # the first evaluation reaching the run's minimum
        fk = F[first, self._arange]
        if np.isnan(fk).any():
            raise ValueError("the compiled fitness gave NaN; every fitness must be a number")
        self._nfev += k
        better = fk < self._best_f
        if better.any():
            np.copyto(self._best_f, fk, where=better)
            np.copyto(self._best_x, X[first, self._arange], where=better[:, None])
        self._ntold += k
        self._nit += 1
        return X, F

    def _count_asks(self, asks: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """The book-keeping of one tell per ``(X, F)`` of ``asks`` (``(runs, n, dim)``,
        ``(runs, n)``), then one iteration: what :meth:`tell` does, less ``observe``."""
        best = []
        for X, F in asks:
            n = F.shape[1] if F.ndim == 2 else -1
            if F.shape != (self.runs, n) or X.shape != (self.runs, n, self.dim):
                raise ValueError(
                    f"fused_iteration's asks must be X (runs, n, dim) and F (runs, n), got "
                    f"{X.shape} and {F.shape}"
                )
            fk, xk = incumbents(X, F, self._arange)
            if np.isnan(fk).any():
                raise ValueError("the compiled fitness gave NaN; every fitness must be a number")
            best.append((n, fk, xk))
        for n, fk, xk in best:
            self._nfev += n
            better = fk < self._best_f
            if better.any():
                np.copyto(self._best_f, fk, where=better)
                np.copyto(self._best_x, xk, where=better[:, None])
            self._ntold += 1
        self._nit += 1

    # -- padding (runs that ask fewer candidates than the others) ----------------------------
    def pad_asks(
        self, asks: Sequence[np.ndarray | None], fill: np.ndarray | None = None
    ) -> np.ndarray:
        """Stack the runs' asks of different lengths into one ``(runs, n, dim)`` proposal.

        ``asks[r]`` is run r's candidates ``(k_r, dim)``, or ``None`` for a run with nothing
        to ask (finished).  ``n = max(k_r)``; a shorter ask is padded by repeating its last
        candidate, and a ``None`` run asks ``fill[r]`` (default: its best point,
        :attr:`run_best_x`) ``n`` times.  The padding is declared (:meth:`mark_padding`): it
        is evaluated like any row, but not counted in ``nfev``.
        """
        if len(asks) != self.runs:
            raise ValueError(f"pad_asks needs one ask per run ({self.runs}), got {len(asks)}")
        rows = np.array([0 if a is None else a.shape[0] for a in asks], dtype=np.int64)
        n = int(rows.max()) if rows.size else 0
        X = np.empty((self.runs, n, self.dim))
        if fill is None:
            fill = self._best_x
        for r, Xr in enumerate(asks):
            if Xr is None:  # nothing to ask: its fill point (padding)
                X[r] = fill[r]
            else:
                X[r, : Xr.shape[0]] = Xr
                X[r, Xr.shape[0] :] = Xr[-1]
        if (rows < n).any():
            self.mark_padding(rows)
        else:  # no padding: every row counts
            self._rows = None
        return X

    def mark_padding(self, rows: Any) -> None:
        """Declare that only the first ``rows[r]`` asked rows of run r are real candidates.

        Call it from :meth:`propose` (or from :meth:`derive` when re-building a pending ask):
        the rows after ``rows[r]`` are padding, evaluated but not counted in ``nfev``.  It
        applies to the proposal awaiting its tell; a proposal without it counts every row.
        """
        r = np.array(rows, dtype=np.int64)
        if r.shape != (self.runs,) or (r < 0).any():
            raise ValueError(f"mark_padding needs one row count >= 0 per run, got {rows!r}")
        self._rows = r

    @property
    def run_pending(self) -> np.ndarray | None:
        """The ask awaiting its tell, ``(runs, n, dim)`` (read-only), or ``None``."""
        return None if self._pending is None else _readonly(self._pending)

    @property
    def ntold(self) -> int:
        """Tells received so far (the initialisation's included)."""
        return self._ntold

    # -- the contract --------------------------------------------------------------------
    @property
    def nit(self) -> int:
        """Completed iterations (the initialisation, iteration 0, is not counted)."""
        return self._nit

    @nit.setter
    def nit(self, value: int) -> None:
        if not self._nit_by_tell:  # only a 0.1 class counts its own (fofly._compat)
            raise AttributeError(
                "nit is counted by the base class: return False from observe() for a tell "
                "that did not complete an iteration"
            )
        self._nit = int(value)

    def iterations_for(self, max_evals: int) -> int:
        """The ``max_iter`` a run gets from an evaluation budget alone (``max_evals=`` without
        ``max_iter=``): by default ``ceil(max_evals / pop_size) - 1``, the iterations whose
        ``pop_size (max_iter + 1)`` evaluations fill the budget (the FOA family's count,
        COCO's convention).  An algorithm whose iterations cost otherwise overrides it (it
        may read ``pop_size`` and ``params``); the budget itself is enforced by :attr:`stop`
        whatever this returns."""
        return self._coco_iterations(max_evals)

    def _coco_iterations(self, max_evals: int) -> int:
        return max(1, math.ceil(max_evals / self.pop_size) - 1)

    @property
    def stop(self) -> bool:
        """True once ``max_iter`` iterations are complete, or when the next ask would take a
        run past ``max_evals`` evaluations (the last iteration may then be cut short).

        With ``max_evals``, answering needs the next proposal: it is made here, kept, and
        returned by the next :meth:`ask`; a proposal that would pass the budget is dropped.
        """
        if self._nit >= self.max_iter:
            return True
        if self.max_evals is None or self._pending is not None:
            return False
        if self._spent:
            return True
        X, rows = self._proposal()
        n = X.shape[1] if rows is None else rows
        if bool(np.any(self._nfev + n > self.max_evals)):
            self._spent = True  # final: nothing is told any more
            return True
        self._pending, self._rows, self._handed = X, rows, False
        return False

    @property
    def budget_spent(self) -> bool:
        """True once :attr:`stop` found that the next ask would pass ``max_evals``."""
        return self._spent

    @property
    def initialized(self) -> bool:
        """True once the initialisation (iteration 0) has been told."""
        return self._nit > 0 or self._ntold >= self.init_tells

    def ask(self) -> np.ndarray:
        """Candidates to evaluate: ``(runs, n, dim)``, or ``(n, dim)`` when ``runs`` is None."""
        if self._pending is not None and self._handed:
            raise RuntimeError("ask() called twice without tell(): tell the fitness first")
        if self.stop:
            if self._nit >= self.max_iter:
                raise RuntimeError(
                    f"the run is complete (nit = max_iter = {self.max_iter}); nothing to ask"
                )
            raise RuntimeError(
                f"the run is complete: the next ask would pass max_evals = {self.max_evals} "
                "evaluations; nothing to ask"
            )
        if self._pending is None:  # no budget: propose now (else stop made the proposal)
            self._pending, self._rows = self._proposal()
        self._handed = True
        out = self._pending.copy()
        return out if self.batched else out[0]

    def _proposal(self) -> tuple[np.ndarray, np.ndarray | None]:
        """The next candidates from :meth:`propose` and their real rows per run (padding)."""
        self._rows = None
        X = np.ascontiguousarray(self.propose(), dtype=np.float64)
        rows, self._rows = self._rows, None
        if rows is not None and (rows > X.shape[1]).any():
            raise ValueError(
                f"mark_padding declared {rows.tolist()} real rows, but propose() asked "
                f"{X.shape[1]} per run"
            )
        return X, rows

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
        self.__accept(P, F)

    def _tell_trusted(self, F: Any) -> None:
        """``tell(pending, F)`` for a loop that evaluated exactly what the last ``ask()``
        returned (:func:`fofly.minimize`, the bench): the candidates are the pending ones by
        construction, so they are neither converted nor compared; ``F`` is checked as in
        :meth:`tell` (real numbers, the asked shape, no NaN).  Only for a class that keeps
        the base's ``ask`` and ``tell`` (the loop checks)."""
        P = self._pending
        if P is None:
            raise RuntimeError("tell() without a pending ask(): call ask() first")
        self.__accept(P, self._checked_fitness(F, P))

    def _checked_fitness(self, F: Any, P: np.ndarray) -> np.ndarray:
        """``F`` as float64 ``(runs, n)`` for the pending ``P``; ``ValueError`` unless it holds
        real numbers of the asked shape."""
        F = _real(F, "F")
        if not self.batched:
            F = F[None]
        if F.shape != P.shape[:2]:
            raise ValueError(
                f"F must have shape {self._shape(P.shape[:2])}, got {self._shape(F.shape)}"
            )
        return F

    def __accept(self, P: np.ndarray, F: np.ndarray) -> None:
        """The tell once ``F`` ``(runs, n)`` is known to be real and of the asked shape:
        refuse NaN, then count, keep the bests and call :meth:`observe`."""
        fk, xk = incumbents(P, F, self._arange)
        _check_no_nan(fk)
        self._pending = None
        rows, self._rows = self._rows, None
        self._nfev += F.shape[1] if rows is None else rows
        better = fk < self._best_f
        if better.any():
            np.copyto(self._best_f, fk, where=better)
            np.copyto(self._best_x, xk, where=better[:, None])
        was_init = self.initialized
        done = self.observe(P, F)
        self._ntold += 1
        if was_init and done is not False:
            self._nit += 1

    def close(self) -> None:
        """Release resources (worker threads, ...); a no-op unless a subclass holds some."""

    def __enter__(self) -> Algorithm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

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

        A state restored between an ask and its tell has one: tell its fitness next.  (A
        proposal that :attr:`stop` made for a budget check is not an ask: it is ``None``
        here until :meth:`ask` returns it.)
        """
        if self._pending is None or not self._handed:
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

    # -- checkpointing ---------------------------------------------------------------------
    def _settings(self) -> dict[str, Any]:
        budget = {} if self.max_evals is None else {"max_evals": self.max_evals}
        return {
            "dim": self.dim,
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            **budget,
            "params": _copy(self.params),
        }

    def state_dict(self) -> dict[str, Any]:
        """The full state as plain arrays, numbers, strings and generator-state dicts."""
        head = {"algorithm": self.name or type(self).__name__, "settings": self._settings()}
        return head | self._snapshot()

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`state_dict` (of the same algorithm and settings).

        Everything is checked before anything changes (types, shapes, generator states):
        a refused load raises :class:`CheckpointError` (a ``ValueError``) and leaves the
        instance as it was; so does any error of :meth:`derive` on the new state (it is
        raised as a :class:`CheckpointError` naming it).  Lists in place of arrays (a JSON
        round trip) are accepted.
        """
        try:
            new = validate_state(self, sd)
        except (CheckpointError, MissingDependencyError):
            raise
        except Exception as exc:  # a state no check foresaw: still a refusal
            raise CheckpointError(f"state_dict is not valid: {type(exc).__name__}: {exc}") from exc
        old = self._snapshot()
        try:
            self._assign(new)
            self.derive()
        except BaseException as exc:
            self._assign(old)
            self.derive()
            if isinstance(exc, (CheckpointError, MissingDependencyError)) or not isinstance(
                exc, Exception
            ):
                raise
            raise CheckpointError(
                f"state_dict could not be restored: {type(exc).__name__}: {exc}"
            ) from exc

    def _snapshot(self) -> dict[str, Any]:
        padded = self._pending is not None and self._rows is not None
        rows = {"pending_rows": self._rows.copy()} if padded else {}  # type: ignore[union-attr]
        if self._pending is not None and not self._handed:  # made by stop (max_evals)
            rows["pending_proposed"] = True
        return {
            "nit": self._nit,
            "ntold": self._ntold,
            "nfev": self._nfev.copy(),
            "best_x": self._best_x.copy(),
            "best_f": self._best_f.copy(),
            "pending": None if self._pending is None else self._pending.copy(),
            "rng": [g.bit_generator.state for g in self._rngs],
            "state": {f.name: _copy(getattr(self, f.name, None)) for f in self.state_fields},
        } | rows

    def _assign(self, new: dict[str, Any]) -> None:
        self._nit = new["nit"]
        self._ntold = new["ntold"]
        self._nfev = new["nfev"]
        self._best_x = new["best_x"]
        self._best_f = new["best_f"]
        self._pending = new["pending"]
        self._rows = new.get("pending_rows")
        # a restored pending ask counts as asked (tell it next), unless stop had made it
        self._handed = not new.get("pending_proposed", False)
        self._spent = False
        for g, s in zip(self._rngs, new["rng"], strict=True):
            g.bit_generator.state = s
        for k, v in new["state"].items():
            setattr(self, k, v)

    # -- checkpoint files ------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the run's full state to ``path`` (a ``.npz`` file, no pickle); returns it.

        The file holds the settings, the bounds and :meth:`state_dict`: arrays as ``.npz``
        members, everything else as one JSON document (:mod:`fofly.algorithms.checkpoint`).
        :meth:`load` rebuilds the instance.
        """
        return checkpoint.save(self, path)

    @classmethod
    def load(cls, path: str | Path, *, max_bytes: int = checkpoint.MAX_BYTES) -> Algorithm:
        """Rebuild an algorithm saved by :meth:`save` and restore its state.

        Called on :class:`Algorithm`, the class is found in the registry by the saved name;
        called on a subclass, that class is used.  No pickle is involved.  The file is
        checked before anything is built (:mod:`fofly.algorithms.checkpoint`): it must be a
        regular file of at most ``max_bytes`` bytes (256 MiB) whose members inflate to at
        most as much, and the settings it declares must need at most ``max_bytes``
        (:meth:`state_nbytes`).  Every refusal is one :class:`CheckpointError`.
        """
        max_bytes = check_int("max_bytes", max_bytes, minimum=1)
        return checkpoint.load(cls, path, registry=cls is Algorithm, max_bytes=max_bytes)

    @classmethod
    def state_nbytes(cls, runs: int, pop_size: int, dim: int) -> int:
        """About how many bytes an instance of these sizes holds (a checkpoint load refuses
        settings that need more than its ``max_bytes`` before building anything).

        The default counts one float64 population per run, ``8 runs pop_size dim``; an
        algorithm that holds more (a covariance matrix per run) says so here.
        """
        return 8 * runs * pop_size * dim


def incumbents(P: np.ndarray, F: np.ndarray, arange: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The best fitness and candidate of each run in one tell, ``(runs,)`` and
    ``(runs, dim)``: the rule :meth:`Algorithm.tell` tracks ``best_x`` / ``best_f`` by
    (``arange`` is ``np.arange(runs)``; a NaN, if any, is the argmin)."""
    if P.shape[1] == 1:
        return F[:, 0], P[:, 0]
    k = F.argmin(axis=1)
    return F[arange, k], P[arange, k]


def _check_no_nan(fk: np.ndarray) -> None:
    """``ValueError`` if the runs' best values ``fk`` hold a NaN (the argmin of a row with
    one is NaN)."""
    if math.isnan(fk.sum()) and np.isnan(fk).any():  # (the sum is NaN for inf - inf too)
        raise ValueError("F contains NaN; every fitness must be a number")


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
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
