"""Inverse kinematics of the YuMi left arm with HMFOA: the paper's target, then many targets.

1. The paper's problem (Section 4.3): the eq. 25 target, fitness eq. 24, R independent runs
   held as one batched state (``runs=R``); HMFOA asks one fly per run at a time.
2. Many targets at once: K random reachable poses (``num_targets=K``) and one run per target
   (``runs=K``): ``evaluate`` scores row k of the batch against target k.

    python examples/ik.py [--runs 10] [--targets 20] [--max-iter 1000] [--seed 0]

``fofly.minimize`` runs the ask/evaluate/tell loop (HMFOA asks one fly per run at a time, so
``evaluate`` sees batches of shape ``(runs, 1, 7)``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fofly
from fofly.paper import IK_SUCCESS_THRESHOLD


def solve(problem, runs: int, max_iter: int, seed: int, pop_size: int = 100):
    """Best joint vector and fitness of each run: arrays (runs, dim) and (runs,)."""
    res = fofly.minimize(
        problem, "hmfoa", pop_size=pop_size, max_iter=max_iter, seed=seed, runs=runs
    )
    return res.x, res.fun


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--targets", type=int, default=20)
    ap.add_argument("--max-iter", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    # 1. the paper's target, several independent runs
    problem = fofly.make("YuMiIK")
    t0 = time.perf_counter()
    q, f = solve(problem, args.runs, args.max_iter, args.seed)
    dt = time.perf_counter() - t0
    pos, ang = problem.pose_errors(q)
    k = int(np.argmin(f))
    ok = int(np.sum(f < IK_SUCCESS_THRESHOLD))
    print(f"eq. 25 target, {args.runs} runs of HMFOA x {args.max_iter} iterations ({dt:.1f} s)")
    print(f"  best fitness {f[k]:.3e}  median {np.median(f):.3e}  success (< 1e-9) {ok}/{len(f)}")
    print(f"  best run: position error {pos[k]:.3e} mm, orientation error {ang[k]:.3e} rad")
    print(f"  joints (rad): {np.array2string(q[k], precision=10)}")
    print("  T* - T (Table 6 order nx..az, px..pz):")
    print("  " + np.array2string(problem.pose_error_entries(q[k]), precision=3))

    # 2. many targets in one batched run: run k solves target k
    many = fofly.make("IK", robot="yumi-left", num_targets=args.targets, seed=args.seed)
    t0 = time.perf_counter()
    q, f = solve(many, args.targets, args.max_iter, args.seed + 1)
    dt = time.perf_counter() - t0
    Xk = q[:, None, :]  # (K, 1, dim): row k against target k
    pos, ang = (e[:, 0] for e in many.pose_errors(Xk))
    ok = int(np.sum(f < IK_SUCCESS_THRESHOLD))
    print(f"\n{args.targets} random reachable targets, one HMFOA run each ({dt:.1f} s)")
    print(f"  success (< 1e-9) {ok}/{args.targets}; median fitness {np.median(f):.3e}")
    print(f"  median position error {np.median(pos):.3e} mm, orientation {np.median(ang):.3e} rad")


if __name__ == "__main__":
    main()
