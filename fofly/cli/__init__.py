"""The ``fofly`` command.

* ``fofly list``: the registered problems, algorithms and robots;
* ``fofly bench``: run a grid of algorithms x problems x seeds into a results file;
* ``fofly report``: tables (Markdown + CSV) and convergence figures from results files;
* ``fofly demo``: the paper's headline IK experiment, HMFOA vs scipy's DE, in a minute.

``fofly --version`` prints the version; a bare ``fofly`` prints this help (exit 0).

Exit status: 0 on success, 2 for bad input (unknown names, bad numbers, a foreign or
corrupt results file), 1 when a run fails, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import bench, demo, listing, report
from .args import UsageError

__all__ = ["build_parser", "main"]

# One module per subcommand, each with ``add_parser(subparsers)``; listed in help order.
SUBCOMMANDS = (listing, bench, report, demo)


def build_parser() -> argparse.ArgumentParser:
    from fofly import __version__

    parser = argparse.ArgumentParser(
        prog="fofly", description="Fruit-fly optimisation: problems, optimisers, benchmarks."
    )
    parser.add_argument("-V", "--version", action="version", version=f"fofly {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare ``fofly``: the help, as git and pip do
        parser.print_help()
        return 0
    from fofly.bench import GridError, ResultsError
    from fofly.errors import FoflyError

    try:
        return int(args.func(args) or 0)
    except (UsageError, GridError, ResultsError, FoflyError) as exc:
        parser.exit(2, f"{parser.prog} {args.command}: error: {exc}\n")
    except KeyboardInterrupt:
        print(
            f"\n{parser.prog} {args.command}: interrupted; finished runs are saved, "
            "rerun the same command to continue",
            file=sys.stderr,
        )
        return 130
