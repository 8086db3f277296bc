"""What fofly's checks cost in HMFOA's one-fly asks on the IK problem.

HMFOA asks one fly per run per ask, so at the paper's shape (YuMiIK, 50 batched runs, pop 60)
an iteration is 60 asks of 50 rows and what the base adds around the hooks is paid 60 times.
Measured side by side in one process, interleaved rounds, median per ask:

* ``step``      one ask + ``problem.evaluate`` + tell, as :func:`fofly.minimize` drives it
  (the lean tell: ``Algorithm._tell_trusted``);
* ``public``    the same step through the public ``tell(X, F)`` (``X`` converted and compared);
* ``checks``    ``Problem._validate`` + ``Problem._record`` + the lean tell's checks of ``F``
  (``Algorithm._checked_fitness`` and the NaN test), each timed on its own on the arrays of
  a real ask; the figure to keep <= 5 % of ``step``;
* ``fused``     the fused path (HMFOA's compiled iteration calling the problem's
  compiled fitness), per fly-step;
* ``limit``     the same number of points evaluated by the problem in batches of 3,000 rows:
  the cost per evaluation an optimiser cannot go below; ``step`` is quoted against it.

Run with ``env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE`` on a quiet machine:

    python benchmarks/bench_lean_asks.py [--rounds 9] [--iters 20] [--smoke]

``--smoke``: 2 runs, 2 iterations, 1 round, to check that the script runs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import fofly
from fofly.runner import _teller

RUNS, POP = 50, 60


def _algo(problem, runs: int, iters: int):
    return fofly.algorithms.make("hmfoa", problem, pop_size=POP, max_iter=iters, seed=0, runs=runs)


def loop_step(problem, runs: int, iters: int, lean: bool) -> float:
    """Seconds per ask of a whole HMFOA run driven like ``minimize`` (lean or public tell)."""
    algo = _algo(problem, runs, iters)
    tell = _teller(algo) if lean else algo.tell
    asks = 0
    t0 = time.perf_counter()
    while not algo.stop:
        X = algo.ask()
        tell(X, problem.evaluate(X))
        asks += 1
    return (time.perf_counter() - t0) / asks


def fused_step(problem, runs: int, iters: int) -> float:
    """Seconds per fly-step (one evaluation per run) of the fused path (HMFOA's compiled
    iteration on the problem's compiled fitness), as minimize runs it for a long run."""
    algo = _algo(problem, runs, iters)
    fit = problem.compiled_fitness()
    X = algo.ask()
    algo.tell(X, problem.evaluate(X))
    t0 = time.perf_counter()
    while not algo.stop:
        X, F = algo.step_fused(fit)
        problem._record(X, F)
    return (time.perf_counter() - t0) / (iters * POP)


def checks(problem, runs: int, calls: int) -> tuple[float, float]:
    """(seconds per ask of ``_validate`` + ``_record``, of the lean tell's checks of ``F``:
    ``_checked_fitness`` and the NaN test), each called on the arrays of a real ask."""
    from fofly.algorithms.base import _check_no_nan

    algo = _algo(problem, runs, 10)
    X = algo.ask()
    algo.tell(X, problem.evaluate(X))  # Step 1
    X = algo.ask()
    F = problem.evaluate(X)
    P = algo.run_pending
    fk = F[:, 0]

    def per_call(fn) -> float:
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        return (time.perf_counter() - t0) / calls

    ev = per_call(lambda: problem._validate(X)) + per_call(lambda: problem._record(X, F))
    tl = per_call(lambda: algo._checked_fitness(F, P)) + per_call(lambda: _check_no_nan(fk))
    return ev, tl


def limit(problem, evals: int, batch: int = 3000) -> float:
    """Seconds per evaluation of ``evals`` points evaluated in batches of ``batch`` rows."""
    rng = np.random.default_rng(1)
    lo, up = problem.lower, problem.upper
    X = lo + rng.random((batch, problem.dim)) * (up - lo)
    n = max(1, evals // batch)
    t0 = time.perf_counter()
    for _ in range(n):
        problem.evaluate(X)
    return (time.perf_counter() - t0) / (n * batch)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--smoke", action="store_true", help="a tiny run: checks the script runs")
    args = ap.parse_args()
    runs, iters, rounds, calls = (
        (2, 2, 1, 50) if args.smoke else (RUNS, args.iters, args.rounds, 20000)
    )
    problem = fofly.make("YuMiIK")
    loop_step(problem, runs, 2, True)  # warm-up: the compiled kernels
    fused = problem.compiled_fitness() is not None  # numba installed
    if fused:
        fused_step(problem, runs, 2)  # warm-up: compiles the iteration (seconds)
    keys = ("step", "public", "fused", "evalx", "tellx", "lim")
    rows: dict[str, list[float]] = {k: [] for k in keys}
    variants = [
        ("step", lambda: loop_step(problem, runs, iters, True)),
        ("public", lambda: loop_step(problem, runs, iters, False)),
        ("fused", lambda: fused_step(problem, runs, iters) if fused else float("nan")),
    ]
    for k in range(rounds):  # the order turns round by round (a loaded machine drifts)
        for key, fn in variants[k % 3 :] + variants[: k % 3]:
            rows[key].append(fn())
        e, t = checks(problem, runs, calls)
        rows["evalx"].append(e)
        rows["tellx"].append(t)
        rows["lim"].append(limit(problem, runs * POP * iters))
    med = {k: statistics.median(v) for k, v in rows.items()}
    us = {k: v * 1e6 for k, v in med.items()}
    share = (us["evalx"] + us["tellx"]) / us["step"] * 100
    print(f"HMFOA on YuMiIK, {runs} runs, pop {POP}, {iters} iterations, {rounds} rounds")
    print(f"step (minimize's lean tell): {us['step']:.1f} us per ask")
    print(f"step (public tell):          {us['public']:.1f} us per ask")
    print(f"_validate + _record: {us['evalx']:.2f} us per ask")
    print(f"the tell's checks:   {us['tellx']:.2f} us per ask (F: real, shape, NaN)")
    print(f"checks share of a step: {share:.1f} % (limit 5 %)")
    per_eval = med["step"] / runs
    print(
        f"cost per evaluation: {per_eval * 1e6:.3f} us; the limit (batches of 3,000): "
        f"{med['lim'] * 1e6:.3f} us; ratio {per_eval / med['lim']:.2f}x"
    )
    if fused:
        per_fused = med["fused"] / runs
        print(
            f"fused: {per_fused * 1e6:.3f} us per evaluation; ratio to the limit "
            f"{per_fused / med['lim']:.2f}x; {per_eval / per_fused:.1f}x faster than ask/tell"
        )
    else:
        print("fused path skipped: numba is not installed")


if __name__ == "__main__":
    main()
