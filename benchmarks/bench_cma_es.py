"""cma-es against pycma's own ask/tell loop (the aim: cma-es <= 1.1x pycma), one process.

Side by side, interleaved rounds (the order turning each round), medians, one BLAS thread
(as the bench's workers run), cost per evaluation:

* ``fofly``  ``fofly.minimize(problem, "cma-es", runs=R)``: R pycma strategies behind one
  ask/tell, their populations evaluated in one batched call;
* ``pycma``  R plain pycma loops (``es.ask()``, the problem's ``evaluate``, ``es.tell``, until
  ``es.stop()``: pycma's own loop) with the options and the generator the adapter documents
  (``pycma_options``);
* ``limit``  the same number of points evaluated by the problem in batches of 3,000 rows.

The runs' best values are checked equal (the adapter adds no error).  Run with
``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE``:

    python benchmarks/bench_cma_es.py [--rounds 5] [--runs 50] [--iters 100] [--cpu] [--smoke]

``--cpu`` times this process's CPU time instead of the wall clock.  ``--smoke``: 2 runs, 3
generations, 1 round, to check that the script runs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import fofly
from fofly.algorithms.cma_es import pycma_options
from fofly.bench.execute import limited_threads

DIM = 30
_clock = time.perf_counter  # --cpu: time.process_time


def run_fofly(problem, seeds: list[int], iters: int) -> tuple[float, np.ndarray, int]:
    """(seconds, best value per run, evaluations)."""
    t0 = _clock()
    res = fofly.minimize(problem, "cma-es", max_iter=iters, seed=seeds, runs=len(seeds))
    return _clock() - t0, np.asarray(res.fun, dtype=float), int(np.sum(res.nfev))


def run_pycma(problem, seeds: list[int], iters: int) -> tuple[float, np.ndarray, int]:
    """(seconds, best value per run, evaluations) of plain pycma loops, one per seed."""
    import cma

    lower, upper = problem.lower, problem.upper
    pop = 4 + int(3 * np.log(problem.dim))
    t0 = _clock()
    best, evals = [], 0
    for s in seeds:
        rng = np.random.default_rng(s)
        es = cma.CMAEvolutionStrategy(
            rng.uniform(lower, upper), 0.25, pycma_options(lower, upper, pop, rng)
        )
        for _ in range(iters + 1):  # the initial population, then max_iter generations
            solutions = es.ask()
            F = problem.evaluate(np.array(solutions))
            es.tell(solutions, F.tolist())
            evals += len(solutions)
            if es.stop():  # pycma's own loop: `while not es.stop(): ...`
                break
        best.append(es.result.fbest)
    return _clock() - t0, np.array(best), evals


def run_limit(problem, evals: int) -> float:
    rng = np.random.default_rng(0)
    X = rng.uniform(problem.lower, problem.upper, (3000, problem.dim))
    t0 = _clock()
    for _ in range(max(1, evals // 3000)):
        problem.evaluate(X)
    return (_clock() - t0) / (max(1, evals // 3000) * 3000)


def main() -> None:
    global _clock
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--iters", type=int, default=100)
    ap.add_argument("--cpu", action="store_true", help="CPU time instead of wall time")
    ap.add_argument("--smoke", action="store_true", help="2 runs, 3 generations, 1 round")
    args = ap.parse_args()
    if args.smoke:
        args.rounds, args.runs, args.iters = 1, 2, 3
    if args.cpu:
        _clock = time.process_time
    problem = fofly.make("Rastrigin", dim=DIM)
    with limited_threads(1):  # BLAS / OpenMP / torch, as the bench's workers
        _measure(args, problem)


def _measure(args: argparse.Namespace, problem) -> None:
    seeds = list(range(args.runs))
    run_fofly(problem, seeds[:2], 2)  # imports and first calls, not timed
    run_pycma(problem, seeds[:2], 2)
    times: dict[str, list[float]] = {"fofly": [], "pycma": []}
    for k in range(args.rounds):
        order = ("fofly", "pycma") if k % 2 == 0 else ("pycma", "fofly")
        for who in order:
            seconds, best, evals = (run_fofly if who == "fofly" else run_pycma)(
                problem, seeds, args.iters
            )
            times[who].append(seconds / evals)
            if who == "fofly":
                fofly_best = best
            else:
                pycma_best = best
        assert np.array_equal(fofly_best, pycma_best), "cma-es differs from plain pycma"
    limit = run_limit(problem, 100_000 if not args.smoke else 3000)
    f, p = statistics.median(times["fofly"]), statistics.median(times["pycma"])
    clock = "CPU time" if args.cpu else "wall time"
    print(f"cma-es, Rastrigin D={DIM}, {args.runs} runs, {args.iters} generations, ", end="")
    print(f"{args.rounds} rounds, {clock}")
    print(f"fofly cma-es: {f * 1e6:.3f} us per evaluation")
    print(f"pycma direct: {p * 1e6:.3f} us per evaluation")
    print(f"limit (batches of 3,000): {limit * 1e6:.3f} us per evaluation")
    print(f"ratio fofly/pycma: {f / p:.2f}x (limit 1.1x)")
    print(f"against the limit: fofly {f / limit:.1f}x, pycma {p / limit:.1f}x")


if __name__ == "__main__":
    main()
