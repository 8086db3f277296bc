"""Cost per evaluation against the limit: fused runs and ask/tell, at the paper's shapes.

For every algorithm with a compiled iteration (the FOA family and HMFOA) on every problem
of the paper (Table 2's functions at D = 30 and YuMi IK), 50 batched runs of population 60
for ``--iters`` iterations through ``fofly.minimize``, on the fused path and on the ask/tell
path (``fofly.runner.FUSED_MIN_EVALS`` moved for the timing; the results are the same
bits), and **the limit**: the same points (recorded from an untimed run) evaluated by a
fresh problem in batches of 50,000 rows.  The figure is the time per evaluation over the
limit's.  Interleaved rounds (each round times every cell on every path), medians of the
per-round ratios, one thread (BLAS, OpenMP); numba kernels are serial.  A function without a
kernel (Schwefel 2.22, Ackley) has no fused figure.

    python benchmarks/bench_fused.py [--rounds 3] [--iters 100] [--smoke]

``--smoke``: 2 runs, 3 iterations, 1 round, Sphere only, the FOA family only (HMFOA's
kernel would compile), to check that the script runs.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

import fofly
import fofly.runner as runner
from fofly.bench.execute import limited_threads
from fofly.envs.builtin import TABLE2_NAMES

ALGORITHMS = ("foa", "lgms-foa", "ae-lgms-foa", "ifoa", "sfoa", "hmfoa")
FUNCTIONS = TABLE2_NAMES  # the paper's 8 functions
RUNS, POP, DIM, BATCH, SAMPLE_EVERY = 50, 60, 30, 50_000, 5


def _make(name: str):
    return fofly.make(name) if name == "YuMiIK" else fofly.make(name, dim=DIM)


def _run(algo: str, problem: str, fused: bool, iters: int, runs: int) -> tuple[float, int]:
    """(seconds, evaluations) of one minimize call on the chosen path."""
    runner.FUSED_MIN_EVALS = 0 if fused else 10**18
    p = _make(problem)
    t0 = time.perf_counter()
    res = fofly.minimize(p, algo, pop_size=POP, max_iter=iters, seed=0, runs=runs)
    return time.perf_counter() - t0, int(np.sum(res.nfev))


def _points(algo: str, problem: str, iters: int, runs: int) -> np.ndarray:
    """Every SAMPLE_EVERY-th evaluation batch of the run (untimed), as rows."""
    runner.FUSED_MIN_EVALS = 10**18
    p = _make(problem)
    kept: list[np.ndarray] = []
    calls = [0]
    record = p._record

    def keep(X, F):
        if calls[0] % SAMPLE_EVERY == 0:
            kept.append(np.array(X, dtype=np.float64).reshape(-1, p.dim))
        calls[0] += 1
        record(X, F)

    p._record = keep  # type: ignore[method-assign]
    fofly.minimize(p, algo, pop_size=POP, max_iter=iters, seed=0, runs=runs)
    return np.concatenate(kept)


def _limit(problem: str, X: np.ndarray) -> float:
    """Seconds per evaluation of ``X`` by a fresh problem in large batches."""
    p = _make(problem)
    t0 = time.perf_counter()
    for i in range(0, len(X), BATCH):
        p.evaluate(X[i : i + BATCH])
    return (time.perf_counter() - t0) / len(X)


def main() -> None:
    threshold = runner.FUSED_MIN_EVALS
    try:
        with limited_threads(1):  # BLAS / OpenMP / torch, as the bench's workers
            _main()
    finally:
        runner.FUSED_MIN_EVALS = threshold


def _main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--iters", type=int, default=100)
    ap.add_argument("--smoke", action="store_true", help="a tiny run: checks the script runs")
    args = ap.parse_args()
    runs, iters, rounds = RUNS, args.iters, args.rounds
    problems: tuple[str, ...] = (*FUNCTIONS, "YuMiIK")
    algorithms = ALGORITHMS
    if args.smoke:
        runs, iters, rounds, problems = 2, 3, 1, ("Sphere",)
        algorithms = ALGORITHMS[:-1]  # not HMFOA: its kernel compiles in every process
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"{runs} runs x pop {POP} x {iters} iterations, D = {DIM} (IK: 7), {rounds} rounds")
    points = {(a, p): _points(a, p, iters, runs) for a in algorithms for p in problems}
    for a in algorithms:  # compile (or load) every kernel before timing
        for p in problems:
            _run(a, p, True, 2, 2)
    ratio: dict[tuple[str, str, str], list[float]] = {}
    spent: dict[tuple[str, str, str], list[float]] = {}
    paths: set[tuple[str, str]] = set()
    for _ in range(rounds):
        for a in algorithms:
            for p in problems:
                lim = _limit(p, points[a, p])
                offered = _make(p).compiled_fitness() is not None
                if offered:
                    paths.add((p, "fused"))
                for path in ("fused", "ask/tell") if offered else ("ask/tell",):
                    t, n = _run(a, p, path == "fused", iters, runs)
                    ratio.setdefault((a, p, path), []).append(t / n / lim)
                    spent.setdefault((a, p, path), []).append(t)
                spent.setdefault((a, p, "limit"), []).append(lim * n)
    med = {k: statistics.median(v) for k, v in ratio.items()}
    print("\ntime per evaluation / the limit's (median of rounds); fused | ask/tell")
    print(f"{'problem':<12}" + "".join(f"{a:>17}" for a in algorithms))
    for p in problems:
        cells = []
        for a in algorithms:
            f = med.get((a, p, "fused"))
            cells.append(f"{'—' if f is None else f'{f:.2f}':>7} | {med[a, p, 'ask/tell']:6.2f}")
        print(f"{p:<12}" + "".join(f"{c:>17}" for c in cells))
    with_kernel = tuple(p for p in FUNCTIONS if p in problems and (p, "fused") in paths)
    for title, group in (("the 8 functions", FUNCTIONS), ("those with a kernel", with_kernel)):
        group = tuple(p for p in group if p in problems)
        print(f"\n{title} together (sum of median times / sum of the limits'):")
        for a in algorithms:
            lim = sum(statistics.median(spent[a, p, "limit"]) for p in group)
            for path in ("fused", "ask/tell"):
                # a function without a kernel runs ask/tell on the fused path too
                t = sum(
                    statistics.median(spent.get((a, p, path), spent[a, p, "ask/tell"]))
                    for p in group
                )
                print(f"   {a:<12} {path:<9} {t / lim:6.2f}")


if __name__ == "__main__":
    main()
