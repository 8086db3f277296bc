"""scipy's ``differential_evolution`` as an ask/tell baseline (``scipy-de``).

The solver is scipy's own (:class:`scipy.optimize` ``DifferentialEvolutionSolver``, the
engine of :func:`scipy.optimize.differential_evolution`, not a re-implementation), run with
the settings of a fair baseline:

* ``vectorized=True, updating="deferred"``: each generation's trial population is one
  objective call, which this class hands out as one ``ask()``;
* the population is exactly ``pop_size`` (an ``init`` array: scipy's own Latin hypercube
  :class:`scipy.stats.qmc.LatinHypercube`, seeded from the run's generator, or uniform
  points drawn from it) and ``maxiter = max_iter``, so a run costs ``pop_size (max_iter + 1)``
  evaluations, the FOA budget (docs/spec.md §9);
* ``tol = atol = 0`` (no early convergence stop; scipy still stops if every energy of the
  population is identical), ``polish=False`` unless asked, scipy's defaults for
  ``strategy``, ``mutation`` and ``recombination``;
* scipy is seeded with the run's generator (``rng=``), so batched runs equal the same
  seeds run one at a time; ``x0`` is scipy's (it replaces the first population member).

**Inversion of control.**  scipy calls its objective; fofly's algorithms are called.
Without polishing (the default) each run's solver is stepped in the calling thread
(:class:`_Stepper`): a generator runs scipy's ``solve()`` loop and its deferred
``__next__`` with scipy's own methods, in scipy's order, and yields each population to
evaluate, so no thread and no hand-off is involved (the numbers are scipy's, tested bit for
bit against :func:`scipy.optimize.differential_evolution` and against the threaded path).
With ``polish=True`` L-BFGS-B calls the objective itself, so each run's solver lives in a
daemon worker thread whose objective posts its population and blocks until ``tell()``
delivers the fitness (:class:`_Channel`); only one thread runs at a time (hand-offs are
sequential), so nothing depends on thread timing.  Either way the runs' populations are
stacked into one ask of shape ``(runs, n, dim)``, so the env evaluates them in one batched
call.  Errors in a solver surface in ``ask()``/``tell()``; ``close()`` (also called when
the object is garbage-collected) stops the workers.

* [INTERP] scipy's scaling ``0.5 (L + U) + (t - 0.5) |U - L|`` can step outside the box by
  one rounding error; asked candidates are clipped to the box (scipy is told the value of
  the clipped point).
* [INTERP] A fitness of ``+inf`` is told to scipy as the largest float64: scipy re-evaluates
  a population whose energies are *all* inf at every generation, which would double the
  evaluations and the generation count.  The order of the values is unchanged; fofly's own
  ``best_f`` stays inf.
* With ``polish=True`` the L-BFGS-B calls (one point each) are asked as ``n = 1``.  When
  runs need different ``n`` (a run polishing, a run finished), shorter requests are padded
  by repeating their last point (a finished run: its best point); the padding is evaluated
  by the env but not counted in ``nfev``.  ``nit`` counts DE generations; ``stop`` turns
  true when every run's solver has returned; ``results`` holds scipy's
  ``OptimizeResult`` of each run (``None`` for a run that had finished before a load).

**Checkpoints** hold a restart point per run, recorded at the start of every generation:
the solver's population (in scipy's unit cube) and energies, its sample-index permutation,
its evaluation counter and the generator state, plus the fitness told since (at most one
generation, or the polish calls).  A load starts fresh solvers at those points, so the
state does not grow with the run and nothing is replayed beyond the current generation.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any, ClassVar

import numpy as np

from .._seeding import drawn_generator
from ..errors import ArgumentValueError, check_bool, check_choice, check_real
from .base import Algorithm, CheckpointError, StateField

__all__ = ["ScipyDE"]

#: scipy's named strategies (``differential_evolution(strategy=...)``)
STRATEGIES = (
    "best1bin",
    "best1exp",
    "rand1bin",
    "rand1exp",
    "rand2bin",
    "rand2exp",
    "randtobest1bin",
    "randtobest1exp",
    "currenttobest1bin",
    "currenttobest1exp",
    "best2exp",
    "best2bin",
)
INITS = ("latinhypercube", "random")
_JOIN_TIMEOUT = 5.0


_FMAX = np.finfo(np.float64).max


class _Abort(BaseException):
    """Raised inside a worker's objective to unwind scipy when the run is closed."""


def _solver_class() -> type:
    """scipy's solver, recording a restart point at the start of every generation."""
    from scipy.optimize._differentialevolution import DifferentialEvolutionSolver

    class _Solver(DifferentialEvolutionSolver):
        channel: _Channel
        generation = 0  # generations started

        def __next__(self) -> Any:
            self.channel.snapshot = _snapshot(self)
            self.generation += 1
            return super().__next__()

    return _Solver


class _Channel:
    """The hand-off between one worker thread (scipy) and the main thread (ask/tell).

    Two locks used as binary semaphores (cheaper than ``threading.Event``): the worker
    releases ``req`` when a request (or the end) is ready, the main thread releases
    ``resp`` when the response is ready.  ``replay`` holds responses the worker answers
    itself (those told since the restart point of a loaded state).
    """

    def __init__(self, replay: list[np.ndarray]) -> None:
        self.req = threading.Lock()
        self.resp = threading.Lock()
        self.req.acquire()
        self.resp.acquire()
        self.request: np.ndarray | None = None  # (S, dim)
        self.response: np.ndarray | None = None  # (S,)
        self.replay = [np.asarray(r, dtype=np.float64) for r in replay]
        self.snapshot: tuple | None = None  # the latest restart point
        self.abort = False
        self.done = False
        self.error: BaseException | None = None
        self.result: Any = None
        self.thread: threading.Thread | None = None

    def objective(self, x: np.ndarray) -> np.ndarray:
        """scipy's vectorised objective: ``x`` of shape (dim, S) -> (S,)."""
        if self.replay:
            return self.replay.pop(0)
        self.request = np.array(x.T, dtype=np.float64)
        self.req.release()
        self.resp.acquire()
        if self.abort:
            raise _Abort
        assert self.response is not None  # set by the tell that released this thread
        return self.response

    def run(self, kwargs: dict[str, Any], restart: tuple | None) -> None:
        try:
            with _solver_class()(self.objective, **kwargs) as solver:
                solver.channel = self
                _restore(solver, restart)
                self.result = solver.solve()
                if restart is not None:
                    self.result.nit += restart[0]
        except _Abort:
            pass
        except BaseException as exc:  # surfaced by the main thread
            self.error = exc
        finally:
            self.done = True
            self.req.release()

    def wait(self) -> None:
        """Block until the worker has posted its next request or returned."""
        self.req.acquire()

    def reply(self, response: np.ndarray | None) -> None:
        """Hand the worker its response (``None``: abort)."""
        self.response = response
        self.resp.release()


def _restore(solver: Any, restart: tuple | None) -> None:
    """Put a restart point ``(generation, population, energies, sample index, nfev)`` into a
    fresh scipy solver (nothing for a run from scratch)."""
    if restart is None:
        return
    gen, pop, energies, index, nfev = restart
    solver.generation = gen
    solver.population = pop
    solver.population_energies = energies
    solver._random_population_index = index
    solver._nfev = nfev


class _Stepper:
    """A run's solver driven in the calling thread (``polish=False``): no worker, no hand-off.

    :func:`_drive` runs scipy's own solver objects a generation at a time the way
    ``DifferentialEvolutionSolver.solve`` and ``__next__`` do with ``updating="deferred"``,
    ``vectorized=True`` and no constraints (scipy's own ``_mutate_many``,
    ``_ensure_constraint``, ``_accept_trial``, ``_promote_lowest_energy``, ``converged``
    and ``_result``, called in scipy's order), as a Python generator that yields each
    population to evaluate: the numbers are scipy's bit for bit (tested against
    :func:`scipy.optimize.differential_evolution`).  It has :class:`_Channel`'s interface.
    """

    thread = None

    def __init__(self, replay: list[np.ndarray]) -> None:
        self.request: np.ndarray | None = None
        self.replay = [np.asarray(r, dtype=np.float64) for r in replay]
        self.snapshot: tuple | None = None
        self.abort = False
        self.done = False
        self.error: BaseException | None = None
        self.result: Any = None
        self._gen: Any = None

    def start(self, kwargs: dict[str, Any], restart: tuple | None) -> None:
        try:
            solver = _solver_class()(_no_objective, **kwargs)
            solver.channel = self
            _restore(solver, restart)
            self._gen = _drive(solver, 0 if restart is None else restart[0])
        except BaseException as exc:
            self._finish(error=exc)
            return
        self._advance(None)

    def _advance(self, response: np.ndarray | None) -> None:
        try:
            self.request = self._gen.send(response)
        except StopIteration as stop:
            self._finish(result=stop.value)
        except BaseException as exc:  # surfaced by ScipyDE
            self._finish(error=exc)

    def _finish(self, result: Any = None, error: BaseException | None = None) -> None:
        self.done, self.result, self.error, self.request, self._gen = (
            True,
            result,
            error,
            None,
            None,
        )

    def wait(self) -> None:
        """Nothing to wait for: the next request (or the end) is ready."""

    def reply(self, response: np.ndarray | None) -> None:
        if response is None:  # close
            self._finish()
            return
        self._advance(response)


def _snapshot(solver: Any) -> tuple[Any, ...]:
    """The restart point of a generation about to start: (generation, generator state,
    population, energies, random population index, evaluations), copied."""
    return (
        solver.generation,
        solver.random_number_generator.bit_generator.state,
        solver.population.copy(),
        solver.population_energies.copy(),
        solver._random_population_index.copy(),
        int(solver._nfev),
    )


def _no_objective(x: np.ndarray) -> np.ndarray:  # pragma: no cover - never called
    raise RuntimeError("scipy-de: the stepped solver's objective is answered by _drive")


def _drive(solver: Any, nit0: int) -> Any:
    """Generator: scipy's ``solve()`` (deferred, vectorised, unconstrained, no polish, no
    callback), yielding each population to evaluate ``(S, dim)`` and receiving its
    energies ``(S,)``; returns scipy's ``OptimizeResult`` (``nit`` counted from the start
    of the run)."""
    from scipy.optimize._optimize import _status_message

    ch = solver.channel
    warning_flag = False
    status_message = _status_message["success"]
    if np.all(np.isinf(solver.population_energies)):
        solver.feasible, solver.constraint_violation = solver._calculate_population_feasibilities(
            solver.population
        )
        solver.population_energies[solver.feasible] = yield from _energies(
            solver, solver.population[solver.feasible]
        )
        solver._promote_lowest_energy()
    nit = 0
    for nit in range(1, solver.maxiter + 1):  # noqa: B007 - nit is read after the loop
        ch.snapshot = _snapshot(solver)  # as _Solver.__next__ records it
        solver.generation += 1
        # -- DifferentialEvolutionSolver.__next__, updating="deferred" --
        if solver.dither is not None:
            solver.scale = solver.random_number_generator.uniform(
                solver.dither[0], solver.dither[1]
            )
        if solver._nfev >= solver.maxfun:  # next(self) raised StopIteration
            warning_flag = True
            if solver._nfev > solver.maxfun:
                status_message = _status_message["maxfev"]
            elif solver._nfev == solver.maxfun:
                status_message = "Maximum number of function evaluations has been reached."
            break
        trial_pop = solver._mutate_many(np.arange(solver.num_population_members))
        solver._ensure_constraint(trial_pop)
        feasible, cv = solver._calculate_population_feasibilities(trial_pop)
        trial_energies = np.full(solver.num_population_members, np.inf)
        trial_energies[feasible] = yield from _energies(solver, trial_pop[feasible])
        accepted = [
            solver._accept_trial(*val)
            for val in zip(
                trial_energies,
                feasible,
                cv,
                solver.population_energies,
                solver.feasible,
                solver.constraint_violation,
                strict=False,
            )
        ]
        loc = np.array(accepted)
        solver.population = np.where(loc[:, np.newaxis], trial_pop, solver.population)
        solver.population_energies = np.where(loc, trial_energies, solver.population_energies)
        solver.feasible = np.where(loc, feasible, solver.feasible)
        solver.constraint_violation = np.where(loc[:, np.newaxis], cv, solver.constraint_violation)
        solver._promote_lowest_energy()
        # -- back in solve() --
        if solver.converged():
            break
    else:
        status_message = _status_message["maxiter"]
        warning_flag = True
    result = solver._result(nit=nit, message=status_message, warning_flag=warning_flag)
    result.nit += nit0
    return result


def _energies(solver: Any, population: np.ndarray) -> Any:
    """``DifferentialEvolutionSolver._calculate_population_energies`` with the objective's
    call turned into a ``yield`` (or answered from the replay of a restored state)."""
    num_members = np.size(population, 0)
    S = min(num_members, solver.maxfun - solver._nfev)
    energies = np.full(num_members, np.inf)
    parameters_pop = solver._scale_parameters(population)
    ch = solver.channel
    if ch.replay:
        response = ch.replay.pop(0)
    else:
        response = yield np.array(parameters_pop[0:S], dtype=np.float64)
    calc_energies = np.squeeze(np.atleast_1d(response))  # scipy's values, without a list
    if calc_energies.size != S:
        raise RuntimeError(
            "The vectorized function must return an array of shape (S,) when given an "
            "array of shape (len(x), S)"
        )
    energies[0:S] = calc_energies
    solver._nfev += 1
    return energies


def _shutdown(channels: list[_Channel]) -> None:
    for ch in channels:
        if not ch.done and ch.thread is not None:
            ch.abort = True
            ch.reply(None)
    for ch in channels:
        if ch.thread is not None and ch.thread is not threading.current_thread():
            ch.thread.join(_JOIN_TIMEOUT)


class ScipyDE(Algorithm):
    """scipy's ``differential_evolution`` behind ask/tell (see the module docstring).

    Hyper-parameters: ``strategy``, ``mutation``, ``recombination``, ``init``
    (``"latinhypercube"`` | ``"random"``), ``polish``, ``tol``, ``atol``.
    """

    name: ClassVar[str] = "scipy-de"
    relative_cost: ClassVar[float] = 13.0
    display_name: ClassVar[str] = "scipy-DE"
    description: ClassVar[str] = "scipy's differential_evolution (the real solver) as the baseline"
    paper: ClassVar[str | None] = (
        "R. Storn, K. Price, Differential evolution - a simple and efficient heuristic for "
        "global optimization over continuous spaces, J. Global Optim. 11 (1997) 341-359"
    )
    defaults: ClassVar[dict[str, Any]] = {
        "strategy": "best1bin",
        "mutation": (0.5, 1.0),
        "recombination": 0.7,
        "init": "latinhypercube",
        "polish": False,
        "tol": 0.0,
        "atol": 0.0,
    }
    min_pop_size: ClassVar[int] = 5  # scipy needs more than 4 members
    supports_x0: ClassVar[bool] = True
    state_fields = (
        StateField.scalar("_rng0", "plain"),  # the generators' initial states
        StateField.array("_gens", "runs", dtype="int64"),  # DE generations told per run
        StateField.array("_calls", "runs", dtype="int64"),  # objective calls answered
        StateField.array("_done", "runs", dtype="bool"),  # the run's solver has returned
        # the restart point of each run (the start of its current generation)
        StateField.array("_snap_gen", "runs", dtype="int64"),  # -1: restart from scratch
        StateField.scalar("_snap_rng", "plain"),
        StateField.array("_snap_pop", "runs", "pop_size", "dim"),
        StateField.array("_snap_energy", "runs", "pop_size"),
        StateField.array("_snap_index", "runs", "pop_size", dtype="int64"),
        StateField.array("_snap_nfev", "runs", dtype="int64"),
        StateField.scalar("_since", "plain"),  # per run: the fitness told since
    )

    def check_params(self, params: dict[str, Any]) -> None:
        check_choice("strategy", params["strategy"], STRATEGIES)
        check_choice("init", params["init"], INITS)
        mut = params["mutation"]
        if isinstance(mut, (int, float)) and not isinstance(mut, bool):
            if not 0 <= mut < 2:
                raise ArgumentValueError(f"mutation must be in [0, 2), got {mut!r}")
            params["mutation"] = float(mut)
        else:
            try:
                lo, hi = (float(v) for v in mut)
            except (TypeError, ValueError):
                raise ArgumentValueError(
                    f"mutation must be a number or a pair (min, max), got {mut!r}"
                ) from None
            if not 0 <= lo <= hi < 2:
                raise ArgumentValueError(f"mutation must satisfy 0 <= min <= max < 2, got {mut!r}")
            params["mutation"] = (lo, hi)
        params["recombination"] = check_real(
            "recombination", params["recombination"], minimum=0.0, maximum=1.0,
            expected="in [0, 1]",
        )  # fmt: skip
        params["polish"] = check_bool("polish", params["polish"])
        for key in ("tol", "atol"):
            params[key] = check_real(
                key, params[key], minimum=0.0, finite=False, expected="a number >= 0"
            )

    # -- workers -----------------------------------------------------------------------
    def setup(self) -> None:
        R, m, D = self.runs, self.pop_size, self.dim
        self._rng0 = [g.bit_generator.state for g in self.rngs]
        self._gens = np.zeros(R, dtype=np.int64)
        self._calls = np.zeros(R, dtype=np.int64)
        self._done = np.zeros(R, dtype=bool)
        self._snap_gen = np.full(R, -1, dtype=np.int64)
        self._snap_rng: list[Any] = [None] * R
        self._snap_pop = np.zeros((R, m, D))
        self._snap_energy = np.zeros((R, m))
        self._snap_index = np.zeros((R, m), dtype=np.int64)
        self._snap_nfev = np.zeros(R, dtype=np.int64)
        self._since: list[list[np.ndarray]] = [[] for _ in range(R)]
        self._channels: list[Any] = []  # _Stepper or _Channel
        self._finalizer: Any = None
        self.results: list[Any] = [None] * R

    def derive(self) -> None:
        """After a load: stop any running workers and start fresh ones at the restart points.

        The restarted solvers must reach the saved generator states (and the pending ask,
        if any), else the load is refused.  A fresh instance starts its workers lazily.
        """
        if getattr(self, "_finalizer", None) is not None:
            self._finalizer()
        self._channels, self._finalizer = [], None
        self._closed = False
        self._sizes = np.zeros(self.runs, dtype=np.int64)  # n requested per run (0: done)
        if len(self._rng0) != self.runs or len(self._snap_rng) != self.runs:
            raise CheckpointError("state['_rng0'] and state['_snap_rng'] need one entry per run")
        if len(self._since) != self.runs:
            raise CheckpointError("state['_since'] needs one list per run")
        for r, s in enumerate([*self._rng0, *self._snap_rng]):
            if s is None and r >= self.runs:
                continue
            try:
                type(self.rngs[0].bit_generator)().state = s
            except (TypeError, ValueError, KeyError) as exc:
                raise CheckpointError(
                    f"scipy-de: a saved generator state is not valid: {exc}"
                ) from None
        if getattr(self, "results", None) is None or len(self.results) != self.runs:
            self.results = [None] * self.runs
        pending = self.run_pending
        if self.ntold > 0 or pending is not None:  # a loaded state: restart now
            self._check_counts()
            self._ensure_started(check=True)
            if pending is not None and not np.array_equal(self.propose(), pending):
                self.close()
                raise CheckpointError("the restored solvers did not reproduce the pending ask")

    def _check_counts(self) -> None:
        """A loaded state's counters agree with each other, its restart points are scipy's
        (a permutation of the population as the sample index), and the fitness told since
        are one call's values each (before any solver starts)."""
        gens, calls, snap = self._gens, self._calls, self._snap_gen
        if not ((gens >= 0) & (gens <= calls) & (calls <= self.ntold)).all():
            raise CheckpointError(
                f"state['_gens'] = {gens.tolist()} and state['_calls'] = {calls.tolist()} must "
                f"satisfy 0 <= gens <= calls <= ntold = {self.ntold}"
            )
        if int(gens.max()) != self.nit or self.nit > self.max_iter:
            raise CheckpointError(
                f"state_dict['nit'] = {self.nit} must be the most generations told "
                f"({int(gens.max())}), at most max_iter"
            )
        if not ((snap >= -1) & (snap <= gens)).all() or (self._snap_nfev < 0).any():
            raise CheckpointError("state['_snap_gen'] / ['_snap_nfev'] are not restart points")
        order = np.arange(self.pop_size)
        for run in np.flatnonzero(snap >= 0).tolist():
            if not np.array_equal(np.sort(self._snap_index[run]), order):
                raise CheckpointError(
                    f"state['_snap_index'][{run}] must be a permutation of the population"
                )
        for r, since in enumerate(self._since):
            if not isinstance(since, (list, tuple)):
                raise CheckpointError(f"state['_since'][{r}] must be a list of fitness arrays")
            for k, v in enumerate(since):
                try:
                    a = np.asarray(v, dtype=np.float64)
                except (TypeError, ValueError):
                    a = np.empty((0, 0))
                if a.ndim != 1 or not 1 <= a.size <= self.pop_size or np.isnan(a).any():
                    raise CheckpointError(
                        f"state['_since'][{r}][{k}] must be 1 to pop_size fitness values"
                    )

    def _initial_population(self, g: np.random.Generator) -> np.ndarray:
        n, D = self.pop_size, self.dim
        if self.params["init"] == "latinhypercube":
            from scipy.stats.qmc import LatinHypercube

            # scipy's QMC engines spawn a child of the Generator they are given, which
            # depends on its SeedSequence rather than its state; seed a fresh one from g
            child = drawn_generator(g)
            u = LatinHypercube(d=D, rng=child).random(n)
        else:
            u = g.random((n, D))
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def _ensure_started(self, check: bool) -> None:
        """Start the workers of the unfinished runs (from scratch or their restart points).

        ``check``: the run had advanced (a loaded state); the restarted solvers must reach
        the saved generator states.
        """
        if self._channels:
            return
        bounds = list(zip(self.lower.tolist(), self.upper.tolist(), strict=True))
        p = self.params
        target = [g.bit_generator.state for g in self.rngs]
        stepped = not p["polish"]  # L-BFGS-B calls its objective itself: a thread per run
        self._channels = [
            (_Stepper if stepped else _Channel)(self._since[r]) for r in range(self.runs)
        ]
        self._finalizer = weakref.finalize(self, _shutdown, self._channels)
        for r, (ch, g) in enumerate(zip(self._channels, self.rngs, strict=True)):
            if self._done[r]:
                ch.done = True
                continue
            scratch = self._snap_gen[r] < 0
            g.bit_generator.state = self._rng0[r] if scratch else self._snap_rng[r]
            init = (
                self._initial_population(g) if scratch else np.tile(self.lower, (self.pop_size, 1))
            )
            restart = None
            if not scratch:
                restart = (
                    int(self._snap_gen[r]),
                    self._snap_pop[r].copy(),
                    self._snap_energy[r].copy(),
                    self._snap_index[r].astype(np.intp),
                    int(self._snap_nfev[r]),
                )
            kwargs = {
                "bounds": bounds,
                "strategy": p["strategy"],
                "maxiter": self.max_iter - (0 if scratch else int(self._snap_gen[r])),
                "tol": p["tol"],
                "atol": p["atol"],
                "mutation": p["mutation"],
                "recombination": p["recombination"],
                "rng": g,
                "polish": p["polish"],
                "init": init,
                "updating": "deferred",
                "vectorized": True,
                "disp": False,
                "x0": None if (self.x0 is None or not scratch) else self.x0[r],
            }
            if not isinstance(ch, _Channel):  # a _Stepper
                ch.start(kwargs, restart)
            else:
                ch.thread = threading.Thread(
                    target=ch.run, args=(kwargs, restart), name=f"fofly-scipy-de-{r}", daemon=True
                )
                ch.thread.start()
            self._collect(r)
            if check and g.bit_generator.state != target[r]:
                self.close()
                raise CheckpointError(
                    f"run {r}: the restored solver did not reach the saved generator state"
                )

    def _collect(self, r: int) -> None:
        """Wait for run r's next request; record its size (0 once the solver returned)."""
        ch = self._channels[r]
        ch.wait()
        if ch.error is not None:
            err, ch.error = ch.error, None
            self.close()
            raise RuntimeError(
                f"scipy's differential_evolution failed in run {r}: {type(err).__name__}: {err}"
            ) from err
        if ch.snapshot is not None:  # a new generation started: its start is the restart point
            gen, rng, pop, energy, index, nfev = ch.snapshot
            ch.snapshot = None
            self._snap_gen[r] = gen
            self._snap_rng[r] = rng
            self._snap_pop[r] = pop
            self._snap_energy[r] = energy
            self._snap_index[r] = index
            self._snap_nfev[r] = nfev
            self._since[r] = []
        if ch.done:
            self._sizes[r] = 0
            self._done[r] = True
            self.results[r] = ch.result
        else:
            self._sizes[r] = ch.request.shape[0]

    def close(self) -> None:
        """Stop the worker threads (a run with a saved state can be loaded and continued)."""
        if self._finalizer is not None:
            self._finalizer()
        self._closed = True
        self._sizes[:] = 0

    @property
    def stop(self) -> bool:
        """True once every run's solver has returned (after ``max_iter`` generations), or,
        with ``max_evals``, when the next ask would pass the budget (the base's rule)."""
        if self._closed or bool(self._done.all()):
            return True
        return self.max_evals is not None and super().stop

    # -- ask / tell --------------------------------------------------------------------
    def propose(self) -> np.ndarray:
        self._ensure_started(check=self.ntold > 0)
        # a finished run re-asks its best point (padding, not counted)
        asks = [ch.request if self._sizes[r] else None for r, ch in enumerate(self._channels)]
        X = self.pad_asks(asks)
        return np.clip(X, self.lower, self.upper, out=X)

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool:
        before = int(self._gens.max())
        self._deliver(F)
        return int(self._gens.max()) > before

    def _deliver(self, F: np.ndarray) -> None:
        """Hand each running solver its fitness, then wait for its next request."""
        for r, ch in enumerate(self._channels):
            k = int(self._sizes[r])
            if not k:
                continue
            if k == self.pop_size and self._calls[r] > 0:  # a generation, not the initial one
                self._gens[r] += 1
            self._calls[r] += 1
            response = np.minimum(F[r, :k], _FMAX)  # +inf -> the largest float (docstring)
            self._since[r].append(response)
            ch.reply(response)
            self._collect(r)
