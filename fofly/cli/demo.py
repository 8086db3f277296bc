"""``fofly demo``: the paper's headline IK experiment."""

from __future__ import annotations

import argparse

from .args import positive_int


def _cmd_demo(args: argparse.Namespace) -> int:
    from fofly.paper.demo import run_demo

    run_demo(
        seeds=args.seeds,
        max_iter=args.max_iter,
        results=args.results,
        workers=args.workers,
        quiet=args.quiet,
    )
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the paper's headline IK experiment: HMFOA vs scipy-de on YuMi (seconds)",
        description=(
            "HMFOA and scipy's DE on the YuMi left arm's IK at the paper's target (eq. 25), "
            "population 100, 1000 iterations, a few seeds: Tables 4-6 beside the paper's."
        ),
    )
    p.add_argument("--seeds", type=positive_int, default=5, help="runs per algorithm (5)")
    p.add_argument(
        "--max-iter", type=positive_int, default=None, help="iterations (the paper's 1000)"
    )
    p.add_argument("-o", "--results", help="keep the results file here (default: temporary)")
    p.add_argument("--workers", type=positive_int, help="local worker processes")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_demo)
