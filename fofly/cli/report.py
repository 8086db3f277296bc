"""``fofly report``: tables and convergence figures from results files."""

from __future__ import annotations

import argparse
import sys

from .args import floor, threshold


def report(paths, out_dir, threshold, *, figures, floor, reproduction=None, fig_dir=None) -> int:
    from fofly import bench
    from fofly.bench.report import write_report
    from fofly.bench.results import merge_records

    records = []
    for p in paths:
        records += bench.read_results(p)
    records = merge_records(records)  # one record per run; a conflict is warned about
    kw = {} if floor is None else {"floor": floor}
    if out_dir is not None:
        written = write_report(records, out_dir, threshold=threshold, figures=figures, **kw)
        print(f"wrote {written[0]} and {len(written) - 1} more file(s)", file=sys.stderr)
    if reproduction is not None:
        from fofly.paper.reproduction import write_reproduction

        written = write_reproduction(records, reproduction, fig_dir, threshold=threshold, **kw)
        print(f"wrote {written[0]} and {len(written) - 1} figure(s)", file=sys.stderr)
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    out = args.out
    if out is None and args.reproduction is None:
        out = "report"
    return report(
        args.results,
        out,
        args.sr_threshold,
        figures=not args.no_figures,
        floor=args.plot_floor,
        reproduction=args.reproduction,
        fig_dir=args.figures_dir,
    )


def add_parser(sub) -> None:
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
        type=threshold,
        default=1e-9,
        help="a run succeeds when f - f* <= this (1e-9, the paper's, also for the functions)",
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument(
        "--plot-floor",
        type=floor,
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
