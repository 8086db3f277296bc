"""``fofly report``: tables and convergence figures from results files."""

from __future__ import annotations

import argparse
import sys

from .args import positive_real, threshold

REFERENCES = ("paper", "none")


def _reference(name: str):
    if name == "none":
        return None
    from fofly.paper.reference import PaperReference

    return PaperReference()


def report(
    paths,
    out_dir,
    threshold,
    *,
    figures,
    floor,
    reproduction=None,
    fig_dir=None,
    bands=False,
    order=None,
    reference="paper",
) -> int:
    from fofly import bench
    from fofly.bench.presets import default_order
    from fofly.bench.report import write_report
    from fofly.bench.results import merge_records

    records = []
    for p in paths:
        records += bench.read_results(p)
    records = merge_records(records)  # one record per run; a conflict is warned about
    kw = {} if floor is None else {"floor": floor}
    order = list(dict.fromkeys([*(order or []), *default_order()]))
    if out_dir is not None:
        written = write_report(
            records,
            out_dir,
            threshold=threshold,
            figures=figures,
            bands=bands,
            reference=_reference(reference),
            order=order,
            **kw,
        )
        print(f"wrote {written[0]} and {len(written) - 1} more file(s)", file=sys.stderr)
    if reproduction is not None:
        from fofly.paper.reproduction import write_reproduction

        written = write_reproduction(
            records, reproduction, fig_dir, threshold=threshold, bands=bands, **kw
        )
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
        bands=args.bands,
        reference=args.reference,
    )


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report",
        help="tables and convergence figures from results files",
        description=(
            "Tables (Markdown + CSV, a reference's published value beside each measured one) "
            "and convergence figures (PNG) from results files. Columns come in the order the "
            "registered presets list the algorithms, then by display name."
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
        "--bands",
        action="store_true",
        help="figures: the median and the interquartile band instead of the mean",
    )
    p.add_argument(
        "--reference",
        choices=REFERENCES,
        default="paper",
        help="published values shown beside (paper: Shi et al. 2020, Tables 3-6; none)",
    )
    p.add_argument(
        "--plot-floor",
        type=positive_real,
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
