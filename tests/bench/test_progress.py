"""The bench's progress line (through tqdm): in place on a TTY, whole lines in a log."""

from __future__ import annotations

from fofly import bench


class _Stream:
    def __init__(self, tty: bool) -> None:
        self.tty, self.text = tty, ""

    def write(self, s: str) -> None:
        self.text += s

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return self.tty


def test_progress_in_place_on_a_tty_and_plain_lines_otherwise():
    tty, log = _Stream(True), _Stream(False)
    for stream in (tty, log):
        p = bench.Progress(10, stream=stream, interval=3600)
        p.start()
        p.update(4)
        assert p.done == 4 and p.line().startswith("bench 4/10 runs (40%), ")
        assert " elapsed, ETA " in p.line()
        p.update(6)
        p.close()
    assert "\r" in tty.text and "bench 10/10 runs (100%)" in tty.text
    # not a TTY: the first line and the last, nothing in between (interval not reached)
    lines = log.text.splitlines()
    assert "\r" not in log.text and len(lines) == 2
    assert lines[0].startswith("bench 0/10 runs (0%)") and lines[1].startswith("bench 10/10")
    quiet = _Stream(True)
    q = bench.Progress(3, stream=quiet, quiet=True)
    q.start()
    q.update(3)
    q.close()
    assert quiet.text == ""
