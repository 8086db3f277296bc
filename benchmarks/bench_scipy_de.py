"""scipy-de against scipy's own solver run directly, one process.

Side by side, interleaved rounds (the order turning each round), medians, cost per
evaluation:

* ``fofly``   ``fofly.minimize(problem, "scipy-de", runs=R)``: R solvers stepped in this
  thread (no worker thread per run), their populations evaluated in one batched call;
* ``scipy``   R calls of :func:`scipy.optimize.differential_evolution` with the same settings
  (``vectorized=True, updating="deferred"``, the same init and generator), the problem's
  ``evaluate`` as the objective;
* ``limit``   the same number of points evaluated by the problem in batches of 3,000 rows.

The run's numbers are checked equal (scipy's bits).  Run with
``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE``:

    python benchmarks/bench_scipy_de.py [--rounds 5] [--runs 50] [--iters 100] [--cpu] [--smoke]

``--cpu`` times this process's CPU time (all its threads) instead of the wall clock: on a
loaded machine the wall clock favours the thread-per-run variant, whose many briefly
running threads the scheduler wakes first.

``--smoke``: 2 runs, 3 generations, 1 round, to check that the script runs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import differential_evolution
from scipy.stats.qmc import LatinHypercube

import fofly

DIM, POP = 30, 60
_clock = time.perf_counter  # --cpu: time.process_time (this process's CPU time, all threads)


def run_fofly(problem, seeds: list[int], iters: int, threaded: bool = False):
    """(seconds, best values); ``threaded``: a worker thread per run (fofly <= 0.2's way)."""
    import fofly.algorithms.scipy_de as sd

    stepper = sd._Stepper
    if threaded:
        sd._Stepper = sd._Channel  # type: ignore[misc]
    try:
        return _fofly(problem, seeds, iters)
    finally:
        sd._Stepper = stepper  # type: ignore[misc]


def _fofly(problem, seeds: list[int], iters: int) -> tuple[float, np.ndarray]:
    t0 = _clock()
    res = fofly.minimize(
        problem, "scipy-de", pop_size=POP, max_iter=iters, seed=seeds, runs=len(seeds)
    )
    return _clock() - t0, res.fun


def run_scipy(problem, seeds: list[int], iters: int) -> tuple[float, np.ndarray]:
    L, U = problem.lower, problem.upper
    bounds = list(zip(L, U, strict=True))
    funs = []
    t0 = _clock()
    for seed in seeds:
        g = np.random.default_rng(seed)
        child = np.random.default_rng(int(g.integers(2**63)))  # as fofly seeds the LHS
        init = np.clip(L + LatinHypercube(d=DIM, rng=child).random(POP) * (U - L), L, U)
        res = differential_evolution(
            lambda x: problem.evaluate(np.clip(x.T, L, U)),
            bounds, maxiter=iters, init=init, rng=g, tol=0, atol=0, polish=False,
            vectorized=True, updating="deferred",
        )  # fmt: skip
        funs.append(res.fun)
    return _clock() - t0, np.array(funs)


def limit(problem, evals: int, batch: int = 3000) -> float:
    rng = np.random.default_rng(1)
    X = problem.lower + rng.random((batch, DIM)) * (problem.upper - problem.lower)
    n = max(1, evals // batch)
    t0 = _clock()
    for _ in range(n):
        problem.evaluate(X)
    return (_clock() - t0) / (n * batch)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--iters", type=int, default=100)
    ap.add_argument("--smoke", action="store_true", help="a tiny run: checks the script runs")
    ap.add_argument(
        "--cpu", action="store_true", help="CPU time (all threads) instead of wall time"
    )
    args = ap.parse_args()
    global _clock
    if args.cpu:
        _clock = time.process_time
    runs, iters, rounds = (2, 3, 1) if args.smoke else (args.runs, args.iters, args.rounds)
    problem = fofly.make("Rastrigin", dim=DIM)
    seeds = list(range(runs))
    evals = runs * POP * (iters + 1)
    run_fofly(problem, seeds[:1], 1)  # warm-up
    ta, tt, tb, tl = [], [], [], []
    variants = [
        (ta, lambda: run_fofly(problem, seeds, iters)),
        (tt, lambda: run_fofly(problem, seeds, iters, threaded=True)),
        (tb, lambda: run_scipy(problem, seeds, iters)),
        (tl, lambda: (limit(problem, evals) * evals, None)),
    ]
    for k in range(rounds):  # the order turns round by round (a loaded machine drifts)
        funs = []
        for times, fn in variants[k % 4 :] + variants[: k % 4]:
            seconds, fun = fn()
            times.append(seconds / evals)
            if fun is not None:
                funs.append(fun)
        assert all(np.array_equal(f, funs[0]) for f in funs), "scipy-de gives scipy's bits"
    a, t, b, lim = (statistics.median(v) * 1e6 for v in (ta, tt, tb, tl))
    clock = "CPU time" if args.cpu else "wall time"
    print(
        f"scipy-de, Rastrigin D={DIM}, {runs} runs, pop {POP}, {iters} generations, "
        f"{rounds} rounds, {clock}"
    )
    print(f"fofly scipy-de: {a:.3f} us per evaluation")
    print(f"fofly scipy-de, a thread per run (before): {t:.3f} us per evaluation")
    print(f"scipy direct:   {b:.3f} us per evaluation")
    print(f"limit (batches of 3,000): {lim:.3f} us per evaluation")
    print(f"ratio fofly/scipy: {a / b:.2f}x (limit 1.1x); threaded/scipy {t / b:.2f}x")
    print(f"against the limit: fofly {a / lim:.1f}x, scipy {b / lim:.1f}x")


if __name__ == "__main__":
    main()
