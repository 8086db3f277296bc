"""A problem family installed like any package, or registered in a script, is benched by the
built-in algorithms in this process, in local worker processes and on Dask workers; a cell
that fails in a worker is reported with its cell and the original message."""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from helpers.problems import Bowl, Exploding, NeedsTwo

from fofly import bench
from fofly.bench import CellError
from fofly.cli import main
from fofly.envs import ProblemEntry, register_problem, unregister_problem

GRID = ["-a", "hmfoa", "scipy-de", "-p", "Levy:dim=3", "Zakharov:dim=3", "--runs", "2"]
GRID += ["--max-iter", "4", "--pop-size", "8", "-q"]


def _env(*paths: Path) -> dict[str, str]:
    parts = [*(str(p) for p in paths), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(parts)}


def _wait(what: str, ready, proc: subprocess.Popen, log: Path, timeout: float = 90) -> None:
    deadline = time.monotonic() + timeout
    while not ready():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise AssertionError(f"the {what} did not start:\n{log.read_text()}")
        time.sleep(0.1)


@contextlib.contextmanager
def dask_cluster(tmp_path: Path, env: dict[str, str]) -> Iterator[str]:
    """A Dask scheduler and one worker on 127.0.0.1 (``dask scheduler`` / ``dask worker``
    processes, as a user starts them), stopped after; the scheduler's address."""
    from distributed import Client

    info = tmp_path / "scheduler.json"
    logs = {k: tmp_path / f"dask-{k}.log" for k in ("scheduler", "worker")}
    dask = [sys.executable, "-m", "dask"]
    procs = []
    try:
        with logs["scheduler"].open("wb") as log:
            sched = subprocess.Popen(
                [
                    *dask,
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(info),
                ],
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        procs.append(sched)
        _wait(
            "scheduler", lambda: info.exists() and info.stat().st_size > 0, sched, logs["scheduler"]
        )
        address = json.loads(info.read_text())["address"]
        with logs["worker"].open("wb") as log:
            worker = subprocess.Popen(
                [
                    *dask,
                    "worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--no-nanny",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        procs.append(worker)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=90)
        yield address
    finally:
        # the worker first, and gone before the scheduler is stopped: a worker whose
        # scheduler closes while it handles its own SIGTERM can hang in its close (distributed
        # 2026.11: a CancelledError in removing its plugins) until it is killed
        for proc in reversed(procs):
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def _numbers(records) -> dict:
    return {
        (r.algorithm, r.problem["id"], r.seed): (r.best_f, tuple(r.best_x), r.nfev) for r in records
    }


@pytest.mark.slow
def test_a_plugin_problem_is_benched_in_local_workers_and_on_dask(
    fake_site, example_problems, tmp_path
):
    from conftest import PROBLEM_PLUGIN

    env = _env(fake_site, PROBLEM_PLUGIN / "src")
    cli = [sys.executable, "-m", "fofly.cli", "bench", *GRID]
    local, dask = tmp_path / "local.jsonl", tmp_path / "dask.jsonl"
    done = subprocess.run([*cli, "-o", str(local)], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr  # default local workers: one per CPU
    with dask_cluster(tmp_path, env) as address:
        done = subprocess.run(
            [*cli, "-o", str(dask), "--scheduler", address], env=env, capture_output=True, text=True
        )
    assert done.returncode == 0, done.stderr
    want = {
        (a, p, s)
        for a in ("hmfoa", "scipy-de")
        for p in ("fofly/Levy-v0", "fofly/Zakharov-v0")
        for s in (0, 1)
    }
    results = {k: bench.read_results(p) for k, p in (("local", local), ("dask", dask))}
    for records in results.values():
        assert set(_numbers(records)) == want  # every run present, none skipped
        assert all(0 <= r.best_f < 1e3 and len(r.best_x) == 3 for r in records)
    assert _numbers(results["local"]) == _numbers(results["dask"])


# -- registered in this process ----------------------------------------------------------------
@pytest.fixture
def script_problems():
    """Two problems registered the way a script does, with the class as entry point."""
    ids = [
        register_problem(ProblemEntry("ScriptBowl", Bowl)),
        register_problem(ProblemEntry("ScriptExploding", Exploding)),
    ]
    yield ids
    for i in ids:
        unregister_problem(i)


def _grid(problem: str) -> bench.Grid:
    return bench.build_grid(
        ["hmfoa"], [f"{problem}:dim=2"], runs=2, max_iter=2, pop_size=6, batch=1
    )


def _check_failure(err: CellError, where: str) -> None:
    msg = str(err)
    assert msg.startswith(
        "cell hmfoa on fofly/ScriptExploding-v0[dim=2] (pop_size 6, max_iter 2, seed "
    )
    assert f"failed in {where}" in msg
    assert "NeedsTwo: the objective exploded on purpose (code 7)" in msg
    assert "problems.py" in msg and "in fitness" in msg  # where it was raised
    assert err.error_type.endswith("problems.NeedsTwo")
    assert err.error == "the objective exploded on purpose (code 7)"
    assert "Traceback" in err.worker_traceback
    assert err.cell.problem.id == "fofly/ScriptExploding-v0"


@pytest.mark.slow
def test_a_script_problem_travels_to_local_workers_and_a_failure_keeps_its_message(
    script_problems, tmp_path, capsys
):
    summary = bench.run_grid(_grid("ScriptBowl"), tmp_path / "bowl.jsonl", workers=2, quiet=True)
    assert summary.ran == 2
    assert sorted(r.seed for r in bench.read_results(tmp_path / "bowl.jsonl")) == [0, 1]
    with pytest.raises(CellError) as err:
        bench.run_grid(_grid("ScriptExploding"), tmp_path / "x.jsonl", workers=2, quiet=True)
    _check_failure(err.value, "a worker process")
    back = pickle.loads(pickle.dumps(err.value))  # the error itself pickles, parts and all
    assert type(back) is CellError and str(back) == str(err.value)
    _check_failure(back, "a worker process")
    argv = ["bench", "-a", "hmfoa", "-p", "ScriptExploding:dim=2", "--runs", "2", "--batch", "1"]
    argv += ["--max-iter", "2", "--pop-size", "6", "--workers", "2", "-q"]
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "-o", str(tmp_path / "cli.jsonl")])
    assert exit_.value.code == 2
    shown = capsys.readouterr().err
    assert "error: cell hmfoa on fofly/ScriptExploding-v0[dim=2]" in shown
    assert "NeedsTwo: the objective exploded on purpose (code 7)" in shown
    assert "see its message above" not in shown


def test_in_this_process_the_original_error_propagates_naming_the_cell(script_problems, tmp_path):
    with pytest.raises(NeedsTwo) as err:
        bench.run_grid(
            _grid("ScriptExploding"), tmp_path / "x.jsonl", executor="inline", quiet=True
        )
    assert any(
        n.startswith("in cell hmfoa on fofly/ScriptExploding-v0") for n in err.value.__notes__
    )


@pytest.mark.slow
def test_a_script_problem_travels_to_dask_workers_and_a_failure_keeps_its_message(
    script_problems, tmp_path
):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        path = tmp_path / "bowl.jsonl"
        bench.run_grid(_grid("ScriptBowl"), path, executor="dask", scheduler=address, quiet=True)
        assert sorted(r.seed for r in bench.read_results(path)) == [0, 1]
        with pytest.raises(CellError) as err:
            bench.run_grid(
                _grid("ScriptExploding"),
                tmp_path / "x.jsonl",
                executor="dask",
                scheduler=address,
                quiet=True,
            )
    _check_failure(err.value, f"a Dask worker ({address})")
