"""fofly.bench: grids, the results file, executors, resuming after a kill."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.probe import ThreadProbe

import fofly
from fofly import bench
from fofly.bench.execute import pending_cells
from fofly.bench.grid import parse_spec
from fofly.bench.results import FORMAT, decode_curve, encode_curve
from fofly.cli import main

SMALL = ["Sphere:dim=4", "Ackley:dim=3"]


def _numbers(records):
    """Everything a run computed (not its wall time), keyed by run."""
    return {
        r.key: (r.best_f, tuple(r.best_x), r.nfev, r.nit, r.curve.tobytes(), r.optimum)
        for r in records
    }


# -- grids ---------------------------------------------------------------------------------
def test_grid_seeds_batches_and_keys(toy):
    g = bench.build_grid([toy, "toy:shrink=0.5"], SMALL, runs=5, seed=10, batch=2, max_iter=3)
    assert [c.seeds for c in g.cells[:3]] == [(10, 11), (12, 13), (14,)]
    assert g.runs == 2 * 2 * 5
    keys = [c.key(s) for c in g.cells for s in c.seeds]
    assert len(set(keys)) == len(keys) == 20
    assert g.cells[0].problem.kwargs == {"dim": 4}
    assert g.cells[3].algorithm.hyper == {"shrink": 0.5}
    # a function takes --dim unless it names its own; IK takes no dim
    g2 = bench.build_grid([toy], ["Sphere", "Rastrigin:dim=7"], runs=1, dim=12)
    assert [c.problem.kwargs for c in g2.cells] == [{"dim": 12}, {"dim": 7}]
    assert [c.pop_size for c in g2.cells] == [60, 60]


def test_parse_spec():
    assert parse_spec("ShiftedSphere:dim=10,shift_seed=3,rotate=true") == (
        "ShiftedSphere",
        {"dim": 10, "shift_seed": 3, "rotate": True},
    )
    assert parse_spec("hmfoa:bound=clip,w=0.5") == ("hmfoa", {"bound": "clip", "w": 0.5})
    with pytest.raises(bench.GridError, match="expected key=value"):
        parse_spec("Sphere:dim")


def test_unknown_names_list_the_known_ones(toy):
    with pytest.raises(bench.GridError, match=r"unknown algorithm 'nope'; known: .*hmfoa.*toy"):
        bench.build_grid(["nope"], SMALL)
    with pytest.raises(
        bench.GridError,
        match=r"unknown problem 'Spher'; known: Ackley, .*, Sphere, .*; did you mean 'Sphere'\?",
    ):
        bench.build_grid([toy], ["Spher"])
    with pytest.raises(
        bench.GridError, match=r"unknown preset 'table9'; known: paper, shifted, table3, table4"
    ):
        bench.preset_grid("table9")
    with pytest.raises(bench.GridError, match="runs must be an integer >= 1, got 0"):
        bench.build_grid([toy], SMALL, runs=0)


def test_bad_settings_fail_before_the_results_file_is_made(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    g = bench.build_grid(["toy:shrink=3"], SMALL, runs=1, max_iter=2)
    with pytest.raises(bench.GridError, match=r"toy\[shrink=3\] on Sphere\[dim=4\]: shrink"):
        bench.run_grid(g, path, executor="inline", quiet=True)
    g = bench.build_grid(["toy:speed=3"], SMALL, runs=1, max_iter=2)
    with pytest.raises(bench.GridError, match=r"unknown hyper-parameter\(s\) \['speed'\]"):
        bench.run_grid(g, path, executor="inline", quiet=True)
    g = bench.build_grid([toy], ["Sphere:dim=4,colour=3"], runs=1, max_iter=2)
    with pytest.raises(bench.GridError, match=r"Sphere\[colour=3,dim=4\].*colour"):
        bench.run_grid(g, path, executor="inline", quiet=True)
    assert not path.exists()


# -- the results file ----------------------------------------------------------------------
def _grid(toy, runs=3, **kw):
    return bench.build_grid([toy, "toy:shrink=0.7"], SMALL, runs=runs, max_iter=15, **kw)


def test_curves_and_records_round_trip_losslessly(toy, tmp_path):
    c = np.array([1e300, 0.1 + 0.2, 5e-324, 0.0, np.pi])
    assert np.array_equal(decode_curve(encode_curve(c)), c)
    path = tmp_path / "r.jsonl"
    bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    first = path.read_text().splitlines()[0]
    assert json.loads(first)["format"] == FORMAT
    recs = bench.read_results(path)
    assert len(recs) == 12
    r = recs[0]
    assert r.algorithm == "toy" and r.nit == 15 and len(r.curve) == 16
    assert r.nfev == 60 * 16 and r.batch == 3
    assert np.all(np.diff(r.curve) <= 0) and r.curve[-1] == r.best_f
    assert fofly.make("Sphere", dim=4).evaluate(np.array(r.best_x)) == r.best_f
    again = bench.RunRecord.from_json(json.loads(json.dumps(r.to_json())))
    assert _numbers([again]) == _numbers([r])


def test_rerun_skips_finished_runs_and_completes_the_rest(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    s = bench.run_grid(_grid(toy, runs=2), path, executor="inline", quiet=True)
    assert (s.ran, s.skipped) == (8, 0)
    s = bench.run_grid(_grid(toy, runs=3), path, executor="inline", quiet=True)
    assert (s.ran, s.skipped, s.total) == (4, 8, 12)
    s = bench.run_grid(_grid(toy, runs=3), path, executor="inline", quiet=True)
    assert (s.ran, s.skipped) == (0, 12)
    assert len(path.read_text().splitlines()) == 1 + 12
    fresh = tmp_path / "fresh.jsonl"
    bench.run_grid(_grid(toy, runs=3), fresh, executor="inline", quiet=True)
    assert _numbers(bench.read_results(path)) == _numbers(bench.read_results(fresh))


def test_truncated_last_line_is_ignored_then_repaired(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    whole = path.read_bytes()
    lines = whole.splitlines(keepends=True)
    cut = b"".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2]  # a kill mid-write
    path.write_bytes(cut)
    assert len(bench.read_results(path)) == 11
    assert path.read_bytes() == cut  # reading changes nothing
    s = bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    assert s.ran == 1 and s.repaired_bytes == len(lines[-1]) // 2
    assert _numbers(bench.read_results(path)) == _numbers(
        bench.RunRecord.from_json(json.loads(x)) for x in lines[1:]
    )


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"name,score\nfoo,1\n", "not a fofly results file"),
        (b'{"format": "something-else"}\n', "not a fofly results file"),
        (b'{"format": "fofly-bench-results", "version": 99}\n', "version 99"),
        (b'{"format": "fofly-bench-results", "version": 1}\n{"algorithm": \n{}\n', "line 2"),
        (b'{"format": "fofly-bench-results", "version": 1}\n{"algorithm": "x"}\n', "lacks"),
        (b"no newline at all", "no complete header line"),
    ],
)
def test_foreign_or_corrupt_files_are_refused_untouched(toy, tmp_path, content, match):
    path = tmp_path / "r.jsonl"
    path.write_bytes(content)
    with pytest.raises(bench.ResultsError, match=match):
        bench.read_results(path)
    with pytest.raises(bench.ResultsError, match=match):
        bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    assert path.read_bytes() == content


def test_a_corrupt_record_in_the_middle_is_an_error(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    lines = path.read_bytes().splitlines(keepends=True)
    lines[3] = lines[3].replace(b'"nfev":', b'"nfev":"many",')
    path.write_bytes(b"".join(lines))
    with pytest.raises(bench.ResultsError, match="line 4 is corrupt"):
        bench.read_results(path)


def test_one_bench_per_results_file(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    with bench.ResultsFile(path):
        with pytest.raises(bench.ResultsError, match="in use by another fofly bench"):
            bench.run_grid(_grid(toy), path, executor="inline", quiet=True)
    assert bench.run_grid(_grid(toy), path, executor="inline", quiet=True).ran == 12


# -- executors -----------------------------------------------------------------------------
def test_batching_does_not_change_the_numbers(toy, tmp_path):
    whole, single = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    bench.run_grid(_grid(toy), whole, executor="inline", quiet=True)
    bench.run_grid(_grid(toy, batch=1), single, executor="inline", quiet=True)
    a, b = bench.read_results(whole), bench.read_results(single)
    assert {r.batch for r in a} == {3} and {r.batch for r in b} == {1}
    assert _numbers(a) == _numbers(b)
    # each seed starts elsewhere; both toy settings start from the same seed-k sample
    assert len({r.curve[0] for r in a}) == 2 * 3


def test_pending_cells_keeps_only_missing_seeds(toy):
    g = _grid(toy)
    done = {g.cells[0].key(1), g.cells[1].key(0), g.cells[1].key(1), g.cells[1].key(2)}
    todo = pending_cells(g, done)
    assert [c.seeds for c in todo] == [(0, 2), (0, 1, 2), (0, 1, 2)]


@pytest.mark.slow
def test_cli_in_process_local_processes_and_dask_agree(toy, tmp_path):
    import dask
    from distributed import LocalCluster

    args = ["bench", "-a", "toy", "toy:shrink=0.7", "-p", *SMALL, "--runs", "3"]
    args += ["--max-iter", "15", "-q"]
    # in the workers' grids, the probe refuses to run a cell with more than one
    # BLAS/OpenMP/torch thread (a cell run in this process keeps the process's threads)
    probed = [*args[:4], "threadprobe", *args[4:]]
    paths = {k: tmp_path / f"{k}.jsonl" for k in ("inline", "process", "dask")}
    fofly.algorithms.register("threadprobe", ThreadProbe, replace=True)
    try:
        assert main([*args, "-o", str(paths["inline"]), "--in-process"]) == 0
        assert main([*probed, "-o", str(paths["process"]), "--workers", "2"]) == 0
        # workers as a `dask worker` started by hand: no one-thread environment from the nanny
        no_env = {"distributed.nanny.pre-spawn-environ": {}}
        with (
            dask.config.set(no_env),
            LocalCluster(
                n_workers=2, processes=True, threads_per_worker=2, dashboard_address=None
            ) as cluster,
        ):
            address = cluster.scheduler_address
            assert main([*probed, "-o", str(paths["dask"]), "--scheduler", address]) == 0
    finally:
        fofly.algorithms.unregister("threadprobe")
    results = {k: bench.read_results(p) for k, p in paths.items()}
    assert len(results["inline"]) == 12
    for where in ("process", "dask"):
        assert len(results[where]) == 18, where
        probes = [r for r in results[where] if r.algorithm == "threadprobe"]
        assert len(probes) == 6, where
        results[where] = [r for r in results[where] if r.algorithm != "threadprobe"]
    assert _numbers(results["inline"]) == _numbers(results["process"]) == _numbers(results["dask"])


def test_a_failing_cell_keeps_the_finished_runs(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    g = _grid(toy)
    calls = []

    def boom(records):
        calls.append(len(records))
        if len(calls) == 2:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        bench.run_grid(g, path, executor="inline", quiet=True, on_records=boom)
    assert len(bench.read_results(path)) == 6
    assert bench.run_grid(g, path, executor="inline", quiet=True).ran == 6


# -- kill and rerun ------------------------------------------------------------------------
def _cli(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "fofly.cli", *args]


def _records_in(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_killed_bench_rerun_gives_the_uninterrupted_report(tmp_path):
    args = ["bench", "-a", "foa", "lgms-foa", "-p", *SMALL, "--runs", "3", "--batch", "1"]
    args += ["--max-iter", "800", "--in-process", "-q"]
    killed, whole = tmp_path / "killed.jsonl", tmp_path / "whole.jsonl"
    proc = subprocess.Popen(_cli([*args, "-o", str(killed)]))
    try:
        deadline = time.monotonic() + 60
        while _records_in(killed) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None, "the bench ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    n = _records_in(killed)
    assert 3 <= n < 12
    assert main([*args, "-o", str(killed)]) == 0  # the same command, rerun (in this process)
    assert main([*args, "-o", str(whole)]) == 0  # the uninterrupted run
    assert _records_in(killed) == _records_in(whole) == 12
    reports = {}
    for name, path in (("killed", killed), ("whole", whole)):
        out = tmp_path / f"report_{name}"
        assert main(["report", str(path), "-o", str(out)]) == 0
        reports[name] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert reports["killed"] == reports["whole"]
    per_section = (".csv", ".png", "_tests.csv", "_ranks.csv", "_ert.csv", "_ecdf.png")
    assert set(reports["whole"]) == {
        "report.md",
        *(f"functions_d{d}_m60_t800{ext}" for d in (3, 4) for ext in per_section),
    }


# -- progress ------------------------------------------------------------------------------
def test_format_seconds():
    from fofly.bench.progress import format_seconds

    assert [format_seconds(s) for s in (0.4, 75.2, 3725)] == ["0s", "1m15s", "1h02m05s"]


@pytest.mark.parametrize("algorithm", ["hmfoa", "scipy-de", "ae-lgms-foa"])
def test_a_record_is_what_its_seed_gives_alone(algorithm, tmp_path):
    path = tmp_path / "r.jsonl"
    g = bench.build_grid([algorithm], ["Rastrigin:dim=5"], runs=3, seed=7, max_iter=12)
    bench.run_grid(g, path, executor="inline", quiet=True)
    for r in bench.read_results(path):
        alone = fofly.minimize(
            fofly.make("Rastrigin", dim=5),
            algorithm,
            pop_size=60,
            max_iter=12,
            seed=[r.seed],
            runs=1,
        )
        assert r.best_f == alone.fun[0] and r.best_x == alone.x[0].tolist()
        assert r.nfev == alone.nfev[0] and r.nit == 12
        assert np.array_equal(r.curve, alone.history[0])
