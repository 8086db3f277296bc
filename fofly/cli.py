"""The ``fofly`` command.

* ``fofly list``: the registered problems, algorithms and robots;
* ``fofly bench``: run a grid of algorithms x problems x seeds into a results file;
* ``fofly report``: tables (Markdown + CSV) and convergence figures from results files;
* ``fofly demo``: the paper's headline IK experiment, HMFOA vs scipy's DE, in a minute.

Exit status: 0 on success, 2 for bad input (unknown names, bad numbers, a foreign or
corrupt results file), 1 when a run fails, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence


def _cmd_list(args: argparse.Namespace) -> int:
    import fofly

    print("problems (gymnasium ids):")
    for env_id in fofly.envs.problem_ids():
        print(f"  {env_id}")
    for title, reg in (("algorithms", fofly.algorithms.REGISTRY), ("robots", _robots())):
        if reg is None:
            continue
        print(f"{title} (entry-point group {reg.group}):")
        for name, info in reg.available().items():
            status = "" if info.status in ("available", "loaded") else f"  [{info.status}]"
            print(f"  {name:<14} {info.dist}{status}")
            if info.error and info.status != "available":
                print(f"      {info.error}")
    return 0


def _robots():
    try:
        from fofly.robots import REGISTRY
    except ImportError:
        return None
    return REGISTRY


class _UsageError(Exception):
    """Bad input detected after parsing: reported like an argparse error (exit 2)."""


def _grid(args: argparse.Namespace):
    from fofly import bench

    common = {"runs": args.runs, "seed": args.seed, "max_iter": args.max_iter}
    common |= {"pop_size": args.pop_size, "batch": args.batch}
    if args.preset and args.problems:
        raise _UsageError("give either --preset or --problems, not both")
    if args.preset:
        grid = bench.Grid([])
        for name in args.preset:
            grid = grid + bench.preset_grid(name, algorithms=args.algorithms, **common)
        return grid
    if not args.problems:
        raise _UsageError("give a --preset or a list of --problems")
    if not args.algorithms:
        raise _UsageError("give --algorithms for --problems (e.g. --algorithms hmfoa scipy-de)")
    return bench.build_grid(args.algorithms, args.problems, dim=args.dim, **common)


def _default_results(args: argparse.Namespace) -> str:
    return f"results/{'+'.join(args.preset) if args.preset else 'bench'}.jsonl"


def _cmd_bench(args: argparse.Namespace) -> int:
    from fofly import bench

    grid = _grid(args)
    path = args.results or _default_results(args)
    if args.scheduler is not None:
        executor = "dask"
    elif args.in_process:
        executor = "inline"
    else:
        executor = "process"
    summary = bench.run_grid(
        grid,
        path,
        executor=executor,
        workers=args.workers,
        scheduler=args.scheduler,
        quiet=args.quiet,
    )
    if not args.quiet:
        print(summary, file=sys.stderr)
    if args.report:
        return _report([path], args.report, args.sr_threshold, figures=True, floor=None)
    return 0


def _report(paths, out_dir, threshold, *, figures, floor, reproduction=None, fig_dir=None) -> int:
    from fofly import bench
    from fofly.bench.report import write_report

    records = []
    for p in paths:
        records += bench.read_results(p)
    records = list({r.key: r for r in reversed(records)}.values())[::-1]
    kw = {} if floor is None else {"floor": floor}
    if out_dir is not None:
        written = write_report(records, out_dir, threshold=threshold, figures=figures, **kw)
        print(f"wrote {written[0]} and {len(written) - 1} more file(s)", file=sys.stderr)
    if reproduction is not None:
        from fofly.bench.reproduction import write_reproduction

        written = write_reproduction(records, reproduction, fig_dir, threshold=threshold, **kw)
        print(f"wrote {written[0]} and {len(written) - 1} figure(s)", file=sys.stderr)
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    out = args.out
    if out is None and args.reproduction is None:
        out = "report"
    return _report(
        args.results,
        out,
        args.sr_threshold,
        figures=not args.no_figures,
        floor=args.plot_floor,
        reproduction=args.reproduction,
        fig_dir=args.figures_dir,
    )


def _cmd_demo(args: argparse.Namespace) -> int:
    from fofly.bench.demo import run_demo

    run_demo(
        seeds=args.seeds,
        max_iter=args.max_iter,
        results=args.results,
        workers=args.workers,
        quiet=args.quiet,
    )
    return 0


# -- argument types ---------------------------------------------------------------------------
def _int_at_least(minimum: int, what: str):
    """An argparse type: an integer >= ``minimum``, else an error naming ``what``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v

    return parse


_positive_int = _int_at_least(1, "a positive integer")
_nonneg_int = _int_at_least(0, "an integer >= 0")


def _threshold(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number such as 1e-9, got {text!r}") from None
    if math.isnan(v) or v < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0 such as 1e-9, got {text!r}")
    return v


def _floor(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v


def _add_bench(sub) -> None:
    from fofly.bench.grid import PRESETS, preset_names

    presets = "; ".join(f"{k}: {v[2]}" for k, v in PRESETS.items()) + "; paper: all three"
    p = sub.add_parser(
        "bench",
        help="run algorithms x problems x seeds into a results file",
        description=(
            "Run a grid of algorithms x problems x seeds; every finished run is appended to "
            "the results file, and a rerun skips the runs already there. Run k of a cell "
            f"uses seed SEED + k. Presets: {presets}. scipy-de is in every preset."
        ),
    )
    p.add_argument(
        "--preset", action="append", choices=preset_names(), help="a paper preset (repeatable)"
    )
    p.add_argument(
        "-a",
        "--algorithms",
        nargs="+",
        metavar="NAME[:k=v,...]",
        help="registry names with optional hyper-parameters (default for presets: all seven)",
    )
    p.add_argument(
        "-p",
        "--problems",
        nargs="+",
        metavar="NAME[:k=v,...]",
        help="problem ids with optional make kwargs, e.g. Sphere Rastrigin:dim=10 YuMiIK",
    )
    p.add_argument("--runs", type=_positive_int, default=50, help="runs (seeds) per cell (50)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed of run 0 (0)")
    p.add_argument("--max-iter", type=_positive_int, default=1000, help="iterations (1000)")
    p.add_argument(
        "--pop-size",
        type=_positive_int,
        default=None,
        help="population (the paper's: 60 for functions, 100 for IK)",
    )
    p.add_argument(
        "--dim", type=_positive_int, default=30, help="D of the --problems functions (30)"
    )
    p.add_argument(
        "--batch",
        type=_positive_int,
        default=None,
        help="at most this many runs per batched call (default: all runs of a cell)",
    )
    p.add_argument("-o", "--results", help="results file (default: results/<preset>.jsonl)")
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=_positive_int, help="local worker processes (one per CPU)")
    ex.add_argument("--in-process", action="store_true", help="run every cell in this process")
    ex.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--report", metavar="DIR", help="write the report of the results file to DIR")
    p.add_argument("--sr-threshold", type=_threshold, default=1e-9, help="SR accuracy for --report")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_bench)


def _add_report(sub) -> None:
    p = sub.add_parser(
        "report",
        help="tables and convergence figures from results files",
        description=(
            "Tables in the layout of the paper's Tables 3-6 (Markdown + CSV, the paper's value "
            "beside each measured one) and convergence figures (PNG) from results files."
        ),
    )
    p.add_argument("results", nargs="+", help="results file(s) written by fofly bench")
    p.add_argument("-o", "--out", help="output directory (default: report/)")
    p.add_argument(
        "--sr-threshold",
        type=_threshold,
        default=1e-9,
        help="a run succeeds when f - f* <= this (1e-9, the paper's, also for the functions)",
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument(
        "--plot-floor",
        type=_floor,
        default=None,
        help="draw values below this at it in the log plots (default 2.2e-308)",
    )
    p.add_argument("--reproduction", metavar="FILE", help="also write REPRODUCTION.md to FILE")
    p.add_argument(
        "--figures-dir",
        default=None,
        help="where --reproduction puts its figures (default: docs/figures next to FILE)",
    )
    p.set_defaults(func=_cmd_report)


def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the paper's headline IK experiment: HMFOA vs scipy-de on YuMi (about a minute)",
        description=(
            "HMFOA and scipy's DE on the YuMi left arm's IK at the paper's target (eq. 25), "
            "population 100, 1000 iterations, a few seeds: Tables 4-6 beside the paper's."
        ),
    )
    p.add_argument("--seeds", type=_positive_int, default=5, help="runs per algorithm (5)")
    p.add_argument("--max-iter", type=_positive_int, default=1000, help="iterations (1000)")
    p.add_argument("-o", "--results", help="keep the results file here (default: temporary)")
    p.add_argument("--workers", type=_positive_int, help="local worker processes")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_demo)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fofly", description="Fruit-fly optimisation: problems, optimisers, benchmarks."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="show the registered problems, algorithms and robots")
    p.set_defaults(func=_cmd_list)
    _add_bench(sub)
    _add_report(sub)
    _add_demo(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from fofly.bench import GridError, ResultsError

    try:
        return int(args.func(args) or 0)
    except (_UsageError, GridError, ResultsError) as exc:
        parser.exit(2, f"{parser.prog} {args.command}: error: {exc}\n")
    except KeyboardInterrupt:
        print(
            f"\n{parser.prog} {args.command}: interrupted; finished runs are saved, "
            "rerun the same command to continue",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
