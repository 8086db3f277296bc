"""``minimize()``: the ask/evaluate/tell loop, stopping rules, callbacks and the result object.

>>> import fofly
>>> res = fofly.minimize("Sphere", "hmfoa", max_iter=50, seed=0)
>>> res.fun, res.nit, res.nfev, res.history.shape
(..., 50, 3060, (51,))
>>> res = fofly.minimize(lambda X: (X**2).sum(-1), "hmfoa", bounds=[(-1, 1)] * 3)

The result is a :class:`MinimizeResult` (scipy's :class:`~scipy.optimize.OptimizeResult`
with a :meth:`~MinimizeResult.plot` method).  With ``runs=R`` every per-run entry gets a
leading run axis.  The loop uses the public :class:`~fofly.algorithms.Algorithm` API, but
for one lean form of ``tell`` (see :func:`_teller`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from ._seeding import Seed
from .algorithms.base import Algorithm
from .envs.base import Problem
from .errors import ArgumentTypeError, check_int, check_real

__all__ = ["MinimizeResult", "minimize"]


class MinimizeResult(OptimizeResult):
    """scipy's ``OptimizeResult`` with the run's curves and a :meth:`plot` method.

    Keys: ``x``, ``fun``, ``nfev``, ``nit``, ``success``, ``message``, ``history`` (the
    best-so-far after each iteration, index 0 = after the initialisation: ``(nit + 1,)`` or
    ``(runs, nit + 1)``), ``history_nfev`` (the evaluations told at the same points, same
    shape: the x axis of a best-so-far-vs-evaluations plot), ``optimum`` (the problem's known
    optimal value, or ``None``), ``algorithm`` (the instance) and ``problem``.
    """

    def plot(self, **kw: Any) -> Any:
        """A matplotlib ``Figure`` of this result: ``fofly.plotting.plot_result(self, **kw)``."""
        from .plotting import plot_result  # the plotting layer sits above the runner

        return plot_result(self, **kw)


def _problem(env_or_id: Any, bounds: Any, vectorize: bool, options: dict[str, Any]) -> Any:
    """The problem, and the ``options`` it did not take (left for the algorithm)."""
    if isinstance(env_or_id, str):
        if bounds is not None:
            raise ArgumentTypeError("bounds= is for a plain function; a problem id has its box")
        from .envs import make

        return make(env_or_id, **options)
    p = getattr(env_or_id, "unwrapped", env_or_id)
    if isinstance(p, Problem) or (callable(getattr(p, "evaluate", None)) and hasattr(p, "lower")):
        if bounds is not None:
            raise ArgumentTypeError("bounds= is for a plain function; a problem has its box")
        return p
    if callable(env_or_id):
        if bounds is None:
            raise ArgumentTypeError(
                "a plain function needs bounds=, one (min, max) pair per dimension as in "
                "scipy, e.g. bounds=[(-5, 5)] * 3"
            )
        return Problem.from_function(env_or_id, bounds, vectorize=vectorize)
    raise ArgumentTypeError(
        "env_or_id must be a fofly problem, a Gymnasium env wrapping one, a problem id "
        f"such as 'Sphere', or a function with bounds=; got {type(env_or_id).__name__}"
    )


def _algorithm_class(algorithm: Any) -> type | None:
    if isinstance(algorithm, Algorithm):
        return None
    if isinstance(algorithm, str):
        from . import algorithms

        return algorithms.get(algorithm)
    if isinstance(algorithm, type) and issubclass(algorithm, Algorithm):
        return algorithm
    raise ArgumentTypeError(
        "algorithm must be a registry name (see fofly.algorithms.available()), an "
        f"Algorithm subclass or an instance; got {algorithm!r}"
    )


def _algorithm(
    algorithm: Any, cls: type | None, problem: Any, settings: dict[str, Any], hyper: dict
) -> tuple[Algorithm, bool]:
    """The algorithm instance and whether ``minimize`` built it (and so may close it)."""
    given = {k: v for k, v in settings.items() if v is not None}
    if cls is None:
        if given or hyper:
            raise ArgumentTypeError(
                "algorithm is already an instance; pass pop_size, max_iter, max_evals, seed, runs, "
                "x0 and "
                f"hyper-parameters to its constructor, not to minimize (got {sorted(given)}"
                f"{' + ' + str(sorted(hyper)) if hyper else ''})"
            )
        return algorithm, False
    return cls(problem, **given, **hyper), True


def minimize(
    env_or_id: Any,
    algorithm: Any,
    *,
    bounds: Any = None,
    vectorize: bool = True,
    x0: Any = None,
    pop_size: int | None = None,
    max_iter: int | None = None,
    max_evals: int | None = None,
    seed: Seed = None,
    runs: int | None = None,
    target: float | None = None,
    ftol: float | None = None,
    ftol_iter: int = 10,
    callback: Callable[[OptimizeResult], Any] | None = None,
    progress: bool = False,
    **kwargs: Any,
) -> MinimizeResult:
    """Minimise a problem or a plain function with an optimiser; scipy-style result.

    Parameters
    ----------
    env_or_id:
        A fofly problem, a Gymnasium env wrapping one (``.unwrapped`` is used), a problem id
        for :func:`fofly.make` (``"Sphere"``, ``"fofly/Rastrigin-v0"``), or a plain function
        ``f`` with ``bounds=`` (see :meth:`fofly.envs.Problem.from_function`).
    algorithm:
        A registry name (``"hmfoa"``), an :class:`~fofly.algorithms.Algorithm` subclass, or an
        instance (then the settings below belong to its constructor, not here).
    bounds, vectorize:
        For a plain function: the box ``(lower, upper)``, and whether ``f`` takes a batch
        ``(..., dim) -> (...)`` (``True``, the default) or one point ``(dim,) -> float``.
    x0:
        A starting point ``(dim,)`` or one per run ``(runs, dim)``, for the algorithms that
        use one (``supports_x0``: lgms-foa, ae-lgms-foa, hmfoa, scipy-de); others refuse it.
    pop_size, max_iter, max_evals, seed, runs:
        Passed to the algorithm (``max_iter`` defaults to the algorithm's 1000).
        ``max_evals`` is a budget of evaluations per run: the run stops when its next ask
        would pass it (the last iteration may be cut short), and ``max_iter``, if not
        given, follows from it (:meth:`~fofly.algorithms.Algorithm.iterations_for`), so
        algorithms with different populations get the same budget.
    target:
        Stop once every run's best-so-far is ``<= target`` (``success`` true).
    ftol, ftol_iter:
        Stop once, in every run, the best-so-far improved by no more than
        ``ftol * max(1, |f|)`` over the last ``ftol_iter`` iterations (``success`` true).
    callback:
        ``callback(intermediate_result)`` after every completed iteration, with an
        ``OptimizeResult`` holding ``x``, ``fun``, ``nit`` and ``nfev`` (per-run arrays
        with ``runs``).  Returning ``True`` or raising ``StopIteration`` stops the run.
    progress:
        Show a ``tqdm`` progress bar on stderr (iterations, evaluations, best so far).
    **kwargs:
        The algorithm's hyper-parameters (its ``defaults``); with a problem id, the other
        names are the problem's settings (``dim=``, ``shift_seed=``, ...) for
        :func:`fofly.make`.

    Returns
    -------
    MinimizeResult
        ``x``, ``fun``, ``nfev``, ``nit``, ``success``, ``message``, ``history``,
        ``history_nfev``, ``optimum``, ``algorithm`` and ``problem`` (see
        :class:`MinimizeResult`).  ``success`` is false when the callback stopped the run
        (as in scipy).
    """
    cls = _algorithm_class(algorithm)
    accepted = set(getattr(cls, "defaults", {})) if cls is not None else set()
    hyper = {k: v for k, v in kwargs.items() if k in accepted}
    options = {k: v for k, v in kwargs.items() if k not in accepted}
    if options and not isinstance(env_or_id, str):
        hyper.update(options)  # the algorithm names them as unknown
        options = {}
    try:
        problem = _problem(env_or_id, bounds, vectorize, options)
    except TypeError as exc:
        if not options or "keyword argument" not in str(exc):
            raise
        known = ", ".join(sorted(accepted)) or "none"
        raise ArgumentTypeError(
            f"unknown hyper-parameter(s) or problem setting(s) among {sorted(options)}: "
            f"{getattr(cls, '__name__', 'the algorithm')} accepts {known}; the problem said: {exc}"
        ) from None
    if callback is not None and not callable(callback):
        raise ArgumentTypeError(f"callback must be callable, got {callback!r}")
    if target is not None:
        target = check_real("target", target, finite=False)
    if ftol is not None:
        ftol = check_real("ftol", ftol, minimum=0.0)
        ftol_iter = check_int("ftol_iter", ftol_iter, minimum=1)
    settings = {
        "pop_size": pop_size,
        "max_iter": max_iter,
        "max_evals": max_evals,
        "seed": seed,
        "runs": runs,
        "x0": x0,
    }
    algo, owned = _algorithm(algorithm, cls, problem, settings, hyper)
    loop = _Loop(algo, problem, callback, target, ftol, ftol_iter, progress)
    try:
        loop.run()
    finally:
        loop.close()
        if owned:
            algo.close()
    return loop.result()


class _Loop:
    """One ``minimize`` run: the ask/evaluate/tell loop and its book-keeping."""

    def __init__(self, algo, problem, callback, target, ftol, ftol_iter, progress) -> None:
        self.algo, self.problem, self.callback = algo, problem, callback
        self.target, self.ftol, self.ftol_iter = target, ftol, ftol_iter
        self.history: list[np.ndarray] = []
        self.history_nfev: list[np.ndarray] = []
        self.reason: str | None = None  # why the loop stopped early
        self.nit0 = algo.nit  # a resumed instance: its history starts where it stands
        self.bar = _progress_bar(algo) if progress else None
        if algo.initialized:
            self._record(1)

    def _record(self, n: int) -> None:
        self.history.extend([np.array(self.algo.run_best_f)] * n)
        self.history_nfev.extend([np.array(self.algo.run_nfev)] * n)

    def run(self) -> None:
        algo, problem = self.algo, self.problem
        pending = algo.pending  # a state restored between ask and tell
        tell = _teller(algo)
        fused = _fused_fitness(algo, problem)
        while not algo.stop or pending is not None:
            out = None
            if fused is not None and pending is None and algo.initialized:
                out = algo.step_fused(fused)  # a whole iteration in compiled code
                if out is not None:
                    for X, F in out if isinstance(out, list) else [out]:
                        problem._record(X, F)
            if out is None:
                if pending is not None:
                    X, pending = pending, None
                else:
                    X = algo.ask()
                tell(X, problem.evaluate(X))
            if not algo.initialized:
                continue
            new = algo.nit - self.nit0 + 1 - len(self.history)
            if new <= 0:
                continue
            self._record(new)
            if self.bar is not None:
                self.bar.update(algo.nit - self.bar.n)
                best = float(np.min(algo.run_best_f))
                self.bar.set_postfix(nfev=int(algo.run_nfev.max()), best=f"{best:.6g}")
            if algo.nit > self.nit0 and self._should_stop():
                return

    def _should_stop(self) -> bool:
        algo = self.algo
        if self.callback is not None and _call(self.callback, algo):
            self.reason = "callback"
            return True
        f = algo.run_best_f
        if self.target is not None and (f <= self.target).all():
            self.reason = "target"
            return True
        k = self.ftol_iter
        if self.ftol is not None and len(self.history) > k:
            old = self.history[-1 - k]
            with np.errstate(invalid="ignore"):
                gain = old - f  # >= 0; inf - inf is NaN: no finite value yet
                scale = np.maximum(1.0, np.abs(f))
            if (np.isfinite(gain) & (gain <= self.ftol * scale)).all():
                self.reason = "ftol"
                return True
        return False

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def result(self) -> MinimizeResult:
        algo = self.algo
        if not self.history:
            self._record(1)
        H = np.stack(self.history, axis=1)  # (R, nit + 1)
        N = np.stack(self.history_nfev, axis=1)
        messages = {
            "callback": f"stopped by the callback after {algo.nit} iteration(s)",
            "target": f"every run reached target = {self.target!r} after {algo.nit} iteration(s)",
            "ftol": (
                f"converged: best-so-far improved by <= ftol = {self.ftol!r} (relative) over "
                f"{self.ftol_iter} iteration(s), after {algo.nit}"
            ),
        }
        if self.reason is not None:
            message = messages[self.reason]
        elif algo.budget_spent:
            message = (
                f"max_evals = {algo.max_evals} evaluations: the next ask would pass it "
                f"(after {algo.nit} iteration(s))"
            )
        elif algo.nit >= algo.max_iter:
            message = f"max_iter = {algo.max_iter} iterations completed"
        else:
            message = f"the algorithm stopped after {algo.nit} of {algo.max_iter} iterations"
        squeeze = (lambda a: a) if algo.batched else (lambda a: a[0])
        return MinimizeResult(
            x=algo.best_x,
            fun=algo.best_f,
            nfev=algo.nfev,
            nit=algo.nit if not algo.batched else np.full(algo.runs, algo.nit),
            success=self.reason != "callback",
            message=message,
            history=squeeze(H),
            history_nfev=squeeze(N),
            optimum=getattr(self.problem, "optimum", None),
            algorithm=algo,
            problem=self.problem,
        )


def _teller(algo: Algorithm) -> Callable[[Any, Any], None]:
    """``algo.tell``, or its lean form where the loop guarantees what ``tell`` re-checks.

    The loop tells exactly the candidates it asked (``ask()`` returns a copy of them, which
    only the problem sees), so a class that keeps the base's ``ask`` and ``tell`` is told
    through :meth:`Algorithm._tell_trusted`: ``X`` is neither converted nor compared with
    the pending ask; ``F`` is checked as in ``tell``.  The problem still checks that every
    candidate is finite and inside its box (one compiled pass), which catches an algorithm
    that asks outside it.
    """
    cls = type(algo)
    if cls.tell is Algorithm.tell and cls.ask is Algorithm.ask:
        trusted = algo._tell_trusted
        return lambda X, F: trusted(F)
    return algo.tell


#: the least evaluations left in a run for ``minimize`` to take the fused path: an
#: iteration that calls the problem's kernel from compiled code (HMFOA's) is compiled for
#: each problem kernel once per process (about 3 s for the first, a few tenths for each
#: further kernel), which a run of this size repays (HMFOA on Rosenbrock, D = 30, one
#: run of 1000 iterations: 60,000 evaluations, about 3 s of asks and tells; 3 runs: 3.6 s
#: against 0.24 s fused once compiled); the numbers are the same either way
FUSED_MIN_EVALS = 50_000


def _fused_fitness(algo: Algorithm, problem: Any) -> Any:
    """The problem's :class:`~fofly.envs.CompiledFitness` when both sides offer a fused run
    (the algorithm a :meth:`~Algorithm.fused_iteration`, the problem a kernel through
    :meth:`~fofly.envs.Problem.compiled_fitness`, with the base's ``evaluate``) and the run
    has at least :data:`FUSED_MIN_EVALS` evaluations left, else None."""
    if type(algo).fused_iteration is Algorithm.fused_iteration:
        return None
    left = (algo.max_iter - algo.nit) * algo.pop_size * algo.runs
    if left < FUSED_MIN_EVALS:
        return None
    if not isinstance(problem, Problem) or type(problem).evaluate is not Problem.evaluate:
        return None
    return problem.compiled_fitness()


def _progress_bar(algo: Algorithm) -> Any:
    from tqdm.auto import tqdm

    name = type(algo).display_name or type(algo).name or type(algo).__name__
    return tqdm(total=algo.max_iter, initial=algo.nit, desc=name, unit="it", leave=False)


def _call(callback: Any, algo: Algorithm) -> bool:
    res = OptimizeResult(x=algo.best_x, fun=algo.best_f, nit=algo.nit, nfev=algo.nfev)
    try:
        return bool(callback(res))
    except StopIteration:
        return True
