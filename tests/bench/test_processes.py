"""Reliability of bench processes: a killed or terminated bench leaves no worker behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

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


@pytest.mark.slow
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


@pytest.mark.slow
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


_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import fofly
from fofly import bench
from helpers.probe import ThreadProbe  # refuses a cell with more than one BLAS thread

fofly.algorithms.register("threadprobe", ThreadProbe)
grid = bench.build_grid(["threadprobe"], ["Sphere:dim=2"], runs=2, max_iter=2, batch=1)
{guard}
    bench.run_grid(grid, {path!r}, workers=2, quiet=True)
"""


def _script(tmp_path: Path, guard: str) -> subprocess.CompletedProcess:
    script = tmp_path / "mine.py"
    path = tmp_path / "r.jsonl"
    script.write_text(_SCRIPT.format(tests=str(TESTS), guard=guard, path=str(path)))
    return subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=60, check=False
    )


def test_an_unguarded_script_is_refused_before_any_worker_starts(tmp_path):
    done = _script(tmp_path, "if True:  # no __name__ guard")
    assert done.returncode == 1
    assert "GridError: run_grid is called by the top-level code of" in done.stderr
    assert 'if __name__ == "__main__":' in done.stderr
    assert "BrokenProcessPool" not in done.stderr and "in use" not in done.stderr
    assert not (tmp_path / "r.jsonl").exists()


def test_a_worker_importing_the_script_gets_one_clear_error(tmp_path):
    # a guard that lets the workers' import through: caught in the worker, reported once
    done = _script(tmp_path, 'if __name__ in ("__main__", "__mp_main__"):')
    assert done.returncode == 1
    assert "while a worker process imported the main script" in done.stderr
    assert "GridError: a worker process died before finishing its cells" in done.stderr
    assert "BrokenProcessPool" not in done.stderr


@pytest.mark.slow
def test_a_guarded_script_runs_its_pool(tmp_path):
    done = _script(tmp_path, 'if __name__ == "__main__":  # as in the README')
    assert done.returncode == 0, done.stderr
    assert sorted(r.seed for r in bench.read_results(tmp_path / "r.jsonl")) == [0, 1]


def test_thread_limits_hold_inside_a_cell_only():
    import scipy.linalg  # noqa: F401  (its BLAS too, which the limit loads first)
    import torch
    from threadpoolctl import threadpool_info

    from fofly.bench.execute import limited_threads

    def pools():
        return [p["num_threads"] for p in threadpool_info()], torch.get_num_threads()

    before = pools()
    with limited_threads(1):
        blas, intra = pools()
        assert set(blas) == {1} and intra == 1
    assert pools() == before  # the calling process keeps its settings
    with limited_threads(None):
        assert pools() == before


def test_cells_running_at_once_keep_the_limit_until_the_last_ends():
    """Two cells in the threads of one process (a Dask worker with 2 threads): the first to
    end does not lift the limit under the other (it did: a probe saw 2 BLAS threads).  (The
    last to end restores the settings from its thread; OpenMP keeps some per thread.)"""
    import threading

    import scipy.linalg  # noqa: F401
    import torch
    from threadpoolctl import threadpool_info

    from fofly.bench.execute import limited_threads

    def pools():
        return [p["num_threads"] for p in threadpool_info()], torch.get_num_threads()

    before = pools()
    if max(before[0]) == 1 and before[1] == 1:
        pytest.skip("this machine runs one thread anyway: nothing to lift")
    entered, first_ended, seen = threading.Event(), threading.Event(), []

    def second():
        with limited_threads(1):
            entered.set()
            first_ended.wait(30)
            seen.append(pools())

    with limited_threads(1):
        t = threading.Thread(target=second)
        t.start()
        assert entered.wait(30)
    first_ended.set()  # the first cell has ended; the second still runs
    t.join(30)
    ((blas, intra),) = seen
    assert set(blas) == {1} and intra == 1
