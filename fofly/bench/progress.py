"""Progress of a long grid on the terminal through ``tqdm``: runs done / total, elapsed, ETA.

On a TTY tqdm rewrites one line on stderr in place; otherwise (a log file) it writes at
most once every ``interval`` seconds, plus the first and the last state.  ``quiet=True``
writes nothing.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm

__all__ = ["BAR_FORMAT", "Progress", "format_seconds"]

#: The line: ``bench 120/350 runs (34%), 01:02 elapsed, ETA 02:01``.
BAR_FORMAT = (
    "{desc} {n_fmt}/{total_fmt} runs ({percentage:.0f}%), {elapsed} elapsed, ETA {remaining}"
)


class _Lines:
    """A log stream for tqdm: each redraw (carriage return + text) becomes a line of its own."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def write(self, s: str) -> None:
        s = s.replace("\r", "").rstrip()
        if s:
            self.stream.write(s + "\n")

    def flush(self) -> None:
        self.stream.flush()


def format_seconds(s: float) -> str:
    """``75.2`` -> ``"1m15s"``; ``3725`` -> ``"1h02m05s"``."""
    s = max(0, round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    if h:
        return f"{h}h{m:02d}m{sec:02d}s"
    if m:
        return f"{m}m{sec:02d}s"
    return f"{sec}s"


class Progress:
    """Counts finished runs of ``total`` (a thin face over a ``tqdm`` bar)."""

    def __init__(
        self,
        total: int,
        *,
        quiet: bool = False,
        stream: TextIO | None = None,
        interval: float = 10.0,
        label: str = "bench",
    ) -> None:
        self.total = total
        self.quiet = quiet
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.label = label
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar = tqdm(
            total=total,
            desc=label,
            unit="run",
            file=self.stream if tty else _Lines(self.stream),
            disable=quiet,
            bar_format=BAR_FORMAT,
            mininterval=0.1 if tty else interval,
            maxinterval=max(interval, 0.1) if tty else float("inf"),
            dynamic_ncols=tty,
            leave=True,
            delay=0,
        )

    @property
    def done(self) -> int:
        return int(self._bar.n)

    @property
    def elapsed(self) -> float:
        return float(self._bar.format_dict["elapsed"])

    def line(self) -> str:
        """The status text, as tqdm draws it."""
        return tqdm.format_meter(**{**self._bar.format_dict, "bar_format": BAR_FORMAT})

    def start(self) -> None:
        """tqdm draws the first state when the bar is made: nothing to do."""

    def update(self, n: int) -> None:
        """``n`` more runs finished."""
        self._bar.update(n)

    def close(self) -> None:
        """Draw the final state and end the line."""
        self._bar.close()
