"""Progress of a long grid on the terminal: runs done / total, elapsed time, ETA.

On a TTY a single line on stderr is rewritten in place; otherwise a plain line is printed
at most every ``interval`` seconds (and at the end), so logs stay short.  ``quiet=True``
prints nothing.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_seconds"]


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
    """Counts finished runs of ``total`` and shows the rate-based ETA."""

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
        self.done = 0
        self.quiet = quiet
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.label = label
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._t0 = time.perf_counter()
        self._last = -float("inf")

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self._t0

    def line(self) -> str:
        """The status text: ``bench 120/350 runs (34%), 1m02s elapsed, ETA 2m01s``."""
        pct = 100.0 * self.done / self.total if self.total else 100.0
        text = f"{self.label} {self.done}/{self.total} runs ({pct:.0f}%), "
        text += f"{format_seconds(self.elapsed)} elapsed"
        if 0 < self.done < self.total:
            eta = self.elapsed / self.done * (self.total - self.done)
            text += f", ETA {format_seconds(eta)}"
        return text

    def start(self) -> None:
        self._emit(force=True)

    def update(self, n: int) -> None:
        """``n`` more runs finished."""
        self.done += n
        self._emit(force=self.done >= self.total)

    def close(self) -> None:
        if not self.quiet and self._tty:
            self.stream.write("\n")
            self.stream.flush()

    def _emit(self, force: bool = False) -> None:
        if self.quiet:
            return
        now = time.perf_counter()
        if self._tty:
            self.stream.write("\r\x1b[K" + self.line())
        elif force or now - self._last >= self.interval:
            self.stream.write(self.line() + "\n")
        else:
            return
        self._last = now
        self.stream.flush()
