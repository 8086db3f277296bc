"""Reliability of bench processes: a killed or terminated bench leaves no worker behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil

from fofly import bench

TESTS = Path(__file__).resolve().parents[1]

# ``fofly`` with the toy test algorithm registered (it travels to the workers by reference).
_FOFLY = (
    "import sys; sys.path.insert(0, sys.argv.pop(1)); from helpers.toy import register; "
    "register(); from fofly.cli import main; sys.exit(main(sys.argv[1:]))"
)


def _bench(path: Path, *extra: str) -> subprocess.Popen:
    args = ["bench", "-a", "toy", "-p", "Sphere:dim=2", "Ackley:dim=2", "--runs", "6"]
    args += ["--batch", "1", "--max-iter", "400", "-q", "-o", str(path), *extra]
    return subprocess.Popen(
        [sys.executable, "-c", _FOFLY, str(TESTS), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def _wait_for_records(proc: subprocess.Popen, path: Path, n: int, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if path.read_bytes().count(b"\n") > n:  # header + n records
                return
        except FileNotFoundError:
            pass
        time.sleep(0.01)
    raise AssertionError(f"the bench ended or stalled before {n} record(s): rc={proc.poll()}")


def _eof_within(stream, timeout: float) -> bool:
    """Whether ``stream`` reaches EOF (every writer closed it) within ``timeout`` seconds."""
    done = threading.Event()

    def drain() -> None:
        stream.read()
        done.set()

    threading.Thread(target=drain, daemon=True).start()
    return done.wait(timeout)


def test_sigkill_of_the_bench_ends_its_workers(tmp_path):
    path = tmp_path / "r.jsonl"
    proc = _bench(path, "--workers", "2")
    workers: list[psutil.Process] = []
    try:
        _wait_for_records(proc, path, 1)  # the workers are up and running cells
        parent = psutil.Process(proc.pid)
        workers = [c for c in parent.children() if "resource_tracker" not in " ".join(c.cmdline())]
        assert len(workers) == 2
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        _, alive = psutil.wait_procs(workers, timeout=10)
        assert alive == [], "pool workers outlived their killed parent"
        assert _eof_within(proc.stdout, 10), "a process still holds the bench's stdout"
        assert len(bench.read_results(path)) >= 1  # what was finished is in the file
    finally:
        for w in workers:
            if w.is_running():
                w.kill()
        if proc.poll() is None:
            proc.kill()


def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    path = tmp_path / "r.jsonl"
    proc = _bench(path, "--in-process")
    try:
        _wait_for_records(proc, path, 1)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err.decode()
    assert b"terminated; finished runs are saved" in err
    assert b"Traceback" not in err
    data = path.read_bytes()
    assert data.endswith(b"\n")
    n = len(bench.read_results(path))
    assert 1 <= n < 12 and data.count(b"\n") == 1 + n  # every finished run, none cut
