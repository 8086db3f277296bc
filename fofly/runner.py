"""``minimize()``: the ask/evaluate/tell loop, stopping, callbacks and the result object.

>>> import fofly
>>> res = fofly.minimize("Sphere", "hmfoa", max_iter=50, seed=0)
>>> res.fun, res.nit, res.nfev, res.history.shape
(..., 50, 3060, (51,))

The result is scipy's :class:`~scipy.optimize.OptimizeResult`.  With ``runs=R`` every
per-run entry gets a leading run axis.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from ._seeding import Seed
from .algorithms.base import Algorithm

__all__ = ["minimize"]


def _problem(env_or_id: Any) -> Any:
    if isinstance(env_or_id, str):
        from . import make

        return make(env_or_id)
    p = getattr(env_or_id, "unwrapped", env_or_id)
    if not callable(getattr(p, "evaluate", None)) or not hasattr(p, "lower"):
        raise TypeError(
            "env_or_id must be a fofly problem, a Gymnasium env wrapping one, or a problem id "
            f"such as 'Sphere'; got {type(env_or_id).__name__}"
        )
    return p


def _algorithm(
    algorithm: Any, problem: Any, settings: dict[str, Any], hyper: dict[str, Any]
) -> tuple[Algorithm, bool]:
    """The algorithm instance and whether ``minimize`` built it (and so may close it)."""
    given = {k: v for k, v in settings.items() if v is not None}
    if isinstance(algorithm, Algorithm):
        if given or hyper:
            raise TypeError(
                "algorithm is already an instance; pass pop_size, max_iter, seed, runs and "
                f"hyper-parameters to its constructor, not to minimize (got {sorted(given)}"
                f"{' + ' + str(sorted(hyper)) if hyper else ''})"
            )
        return algorithm, False
    if isinstance(algorithm, str):
        from . import algorithms

        cls = algorithms.get(algorithm)
    elif isinstance(algorithm, type) and issubclass(algorithm, Algorithm):
        cls = algorithm
    else:
        raise TypeError(
            "algorithm must be a registry name (see fofly.algorithms.available()), an "
            f"Algorithm subclass or an instance; got {algorithm!r}"
        )
    return cls(problem, **given, **hyper), True


def _squeeze(algo: Algorithm, a: np.ndarray) -> Any:
    return a if algo.runs is not None else a[0]


def minimize(
    env_or_id: Any,
    algorithm: Any,
    *,
    pop_size: int | None = None,
    max_iter: int | None = None,
    seed: Seed = None,
    runs: int | None = None,
    callback: Any = None,
    **hyper: Any,
) -> OptimizeResult:
    """Minimise a problem with an optimiser; scipy-style result.

    Parameters
    ----------
    env_or_id:
        A fofly problem, a Gymnasium env wrapping one (``.unwrapped`` is used) or a problem
        id for :func:`fofly.make` (``"Sphere"``, ``"fofly/Rastrigin-v0"``).
    algorithm:
        A registry name (``"hmfoa"``), an :class:`~fofly.algorithms.Algorithm` subclass, or an
        instance (then the settings below belong to its constructor, not here).
    pop_size, max_iter, seed, runs, **hyper:
        Passed to the algorithm (``max_iter`` defaults to the algorithm's 1000).
    callback:
        ``callback(intermediate_result)`` after every completed iteration, with an
        ``OptimizeResult`` holding ``x``, ``fun``, ``nit`` and ``nfev`` (per-run arrays
        with ``runs``).  Returning ``True`` or raising ``StopIteration`` stops the run.

    Returns
    -------
    OptimizeResult
        ``x``, ``fun``, ``nfev``, ``nit``, ``success``, ``message``, ``history`` (the
        best-so-far after each iteration; index 0 = after the initialisation: shape
        ``(nit + 1,)``, or ``(runs, nit + 1)``), ``algorithm`` (the instance) and
        ``problem``.  ``success`` is true when the algorithm finished its iterations,
        false when the callback stopped it (as in scipy).
    """
    problem = _problem(env_or_id)
    settings = {"pop_size": pop_size, "max_iter": max_iter, "seed": seed, "runs": runs}
    algo, owned = _algorithm(algorithm, problem, settings, hyper)
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be callable, got {callback!r}")
    history: list[np.ndarray] = []
    stopped = False
    nit0 = algo.nit  # a resumed instance: its history starts where it stands
    if algo.initialized:
        history.append(np.array(algo._best_f))
    try:
        pending = algo._pending  # a state restored between ask and tell
        while not algo.stop or pending is not None:
            if pending is not None:
                X, pending = (pending if algo.runs is not None else pending[0]).copy(), None
            else:
                X = algo.ask()
            algo.tell(X, problem.evaluate(X))
            if not algo.initialized:
                continue
            new = algo.nit - nit0 + 1 - len(history)
            if new <= 0:
                continue
            history.extend([np.array(algo._best_f)] * new)
            if callback is not None and algo.nit > nit0 and _call(callback, algo):
                stopped = True
                break
    finally:
        if owned:
            algo.close()
    if not history:
        history.append(np.array(algo._best_f))
    H = np.stack(history, axis=1)  # (R, nit + 1)
    if stopped:
        message = f"stopped by the callback after {algo.nit} iteration(s)"
    elif algo.nit >= algo.max_iter:
        message = f"max_iter = {algo.max_iter} iterations completed"
    else:
        message = f"the algorithm stopped after {algo.nit} of {algo.max_iter} iterations"
    R = algo._R
    return OptimizeResult(
        x=algo.best_x,
        fun=algo.best_f,
        nfev=algo.nfev,
        nit=algo.nit if algo.runs is None else np.full(R, algo.nit),
        success=not stopped,
        message=message,
        history=_squeeze(algo, H),
        algorithm=algo,
        problem=problem,
    )


def _call(callback: Any, algo: Algorithm) -> bool:
    res = OptimizeResult(x=algo.best_x, fun=algo.best_f, nit=algo.nit, nfev=algo.nfev)
    try:
        return bool(callback(res))
    except StopIteration:
        return True
