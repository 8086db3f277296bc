"""The ``fofly`` command.

* ``fofly list``: the registered problems, algorithms and robots;
* ``fofly bench``: run a grid of algorithms x problems x seeds into a results file;
* ``fofly report``: tables (Markdown + CSV) and convergence figures from results files;
* ``fofly demo``: the paper's headline IK experiment, HMFOA vs scipy's DE, in seconds;
* ``fofly ik``: joint vectors for target poses (:func:`fofly.ik.solve`), as a table, a file or
  a drawing of the arm.

``fofly --version`` prints the version; a bare ``fofly`` prints this help (exit 0).

Exit status: 0 on success, 2 for bad input (unknown names, bad numbers, a foreign or
corrupt results file, a missing input file, an output path that cannot be written, a full
disk), 1 when a run fails, 130 when interrupted (Ctrl-C, ``SIGINT``), 143
when terminated (``SIGTERM``).  Interrupted or terminated, a bench keeps every finished run
and stops its workers; rerunning the same command continues it.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Iterator, Sequence

from fofly.errors import FoflyError

from . import bench, demo, ik, listing, report

__all__ = ["build_parser", "exit_status", "main"]

# One module per subcommand, each with ``add_parser(subparsers)``; listed in help order.
SUBCOMMANDS = (listing, bench, report, demo, ik)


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


class Terminated(KeyboardInterrupt):
    """``SIGTERM`` received: unwound like Ctrl-C (finished runs are kept), exit status 143."""


#: The exit status of a command that an error ended, by the error's type (first match):
#: fofly's errors (bad input: unknown names, bad numbers, a foreign results file, the CLI's
#: own ``UsageError``) and an ``OSError`` about a path the user gave are 2; interrupted 130,
#: terminated 143.  Anything else is a failure: its traceback, and exit status 1.
EXIT_STATUS: tuple[tuple[type[BaseException], int], ...] = (
    (Terminated, 143),
    (KeyboardInterrupt, 130),
    (FoflyError, 2),
    (OSError, 2),
)


def exit_status(exc: BaseException) -> int | None:
    """The exit status :data:`EXIT_STATUS` gives ``exc``; ``None`` for a failure (raised on).

    An ``OSError`` counts as bad input only when it names a file (``exc.filename``)."""
    if isinstance(exc, OSError) and not isinstance(exc, FoflyError) and exc.filename is None:
        return None
    return next((status for kind, status in EXIT_STATUS if isinstance(exc, kind)), None)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """While the command runs, ``SIGTERM`` unwinds it like Ctrl-C (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class _Format(logging.Formatter):
    def __init__(self, prefix: str) -> None:
        super().__init__()
        self.prefix = prefix

    def format(self, record: logging.LogRecord) -> str:
        level = "" if record.levelno < logging.WARNING else f"{record.levelname.lower()}: "
        return f"{self.prefix}: {level}{record.getMessage()}"


@contextlib.contextmanager
def _library_messages(prefix: str, quiet: bool) -> Iterator[None]:
    """While the command runs, the library's messages (``fofly`` loggers) go to stderr:
    warnings always, information unless ``-q``."""
    level = logging.WARNING if quiet else logging.INFO
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_Format(prefix))
    handler.setLevel(level)
    logger = logging.getLogger("fofly")
    before = logger.level
    logger.addHandler(handler)
    if logger.getEffectiveLevel() > level:
        logger.setLevel(level)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(before)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare ``fofly``: the help, as git and pip do
        parser.print_help()
        return 0
    prefix = f"{parser.prog} {args.command}"
    try:
        with _sigterm_as_interrupt(), _library_messages(prefix, getattr(args, "quiet", False)):
            return int(args.func(args) or 0)
    except (FoflyError, OSError, KeyboardInterrupt) as exc:
        status = exit_status(exc)
        if status is None:  # an OSError not about a path the user gave: a failure
            raise
        if isinstance(exc, KeyboardInterrupt):
            how = "terminated" if isinstance(exc, Terminated) else "interrupted"
            print(
                f"\n{prefix}: {how}; finished runs are saved, rerun the same command to continue",
                file=sys.stderr,
            )
            return status
        if isinstance(exc, FoflyError):
            parser.exit(status, f"{prefix}: error: {exc}\n")
        parser.exit(status, f"{prefix}: error: cannot use {exc.filename}: {exc}\n")
