"""Reliability of the results file: concurrent benches, trusted inputs, what is skipped."""

from __future__ import annotations

import json
import logging
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fofly import bench
from fofly.bench.results import decode_curve, encode_curve

TESTS = Path(__file__).resolve().parents[1]

# A bench process that, for every path read from stdin, runs a tiny toy grid (seeds
# SEED, SEED + 1) into that path and answers one JSON line: [exit status, stderr text].
_CHILD = textwrap.dedent(
    """
    import contextlib, io, json, sys
    sys.path.insert(0, sys.argv[1])
    from helpers.toy import register
    from fofly.cli import main
    register()
    args = ["bench", "-a", "toy", "-p", "Sphere:dim=2", "--runs", "2", "--max-iter", "3",
            "--seed", sys.argv[2], "--in-process", "-q"]
    print("ready", flush=True)
    for line in sys.stdin:
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            try:
                rc = main([*args, "-o", line.strip()])
            except SystemExit as exc:
                rc = exc.code
        print(json.dumps([rc, err.getvalue()]), flush=True)
    """
)


@pytest.mark.slow
def test_concurrent_benches_on_a_new_file_lose_no_run(tmp_path):
    n, rounds = 4, 3
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _CHILD, str(TESTS), str(10 * i)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for i in range(n)
    ]
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "ready"
        for k in range(rounds):
            path = tmp_path / f"round{k}" / "r.jsonl"  # a new file (and folder) each round
            for p in procs:  # release every bench at once
                p.stdin.write(f"{path}\n")
            for p in procs:
                p.stdin.flush()
            answers = [json.loads(p.stdout.readline()) for p in procs]
            winners = {i for i, (rc, _) in enumerate(answers) if rc == 0}
            assert winners, answers
            for rc, err in answers:
                assert rc == 0 or (rc == 2 and "in use by another fofly bench" in err), (rc, err)
            seeds = sorted(r.seed for r in bench.read_results(path))
            assert seeds == sorted(10 * i + j for i in winners for j in (0, 1)), (k, answers)
    finally:
        for p in procs:
            p.stdin.close()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_new_file_is_made_with_the_umask_and_an_empty_one_gets_its_header(toy, tmp_path):
    import os

    old = os.umask(0o027)
    try:
        path = tmp_path / "new" / "r.jsonl"
        with bench.ResultsFile(path) as rf:
            assert rf.records == []
        assert path.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(old)
    assert os.umask(old) == old  # the library left the umask as it was
    empty = tmp_path / "empty.jsonl"
    empty.write_bytes(b"")  # a creation killed before its header
    g = bench.build_grid([toy], ["Sphere:dim=2"], runs=2, max_iter=3)
    assert bench.run_grid(g, empty, executor="inline", quiet=True).ran == 2
    assert [r.seed for r in bench.read_results(empty)] == [0, 1]


def _arm_urdf(scale: float = 1.0) -> str:
    import fofly.robots

    return fofly.robots.make("yumi-left").to_urdf(length_scale=scale)


def test_a_urdf_problem_is_keyed_by_the_files_content(toy, tmp_path, caplog):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_arm_urdf())
    spec = f"IK:urdf={urdf},end_link=tool,length_unit=mm,seed=0"
    g = bench.build_grid([toy], [spec], runs=2, max_iter=2, pop_size=4)
    path = tmp_path / "r.jsonl"
    assert bench.run_grid(g, path, executor="inline", quiet=True).ran == 2
    assert bench.run_grid(g, path, executor="inline", quiet=True).skipped == 2
    urdf.write_text(_arm_urdf(scale=1.5))  # the same path, another robot
    s = bench.run_grid(g, path, executor="inline", quiet=True)
    assert (s.ran, s.skipped) == (2, 0)
    every = bench.read_results(path, check_problems=False)
    digests = {r.problem["digests"]["urdf"] for r in every}
    assert len(every) == 4 and len(digests) == 2 and all(d.startswith("sha256:") for d in digests)
    # a report reads the new robot's runs only, and says what it left out
    with caplog.at_level(logging.WARNING, logger="fofly.bench"):
        now = bench.read_results(path)
    assert [r.source.rsplit(":", 1)[1] for r in now] == ["4", "5"]
    assert "skipped 2 record(s) of fofly/IK-v0" in caplog.text
    assert "a file it names has changed" in caplog.text
    # a problem naming no file keeps the key it had (results files stay resumable)
    plain = bench.ProblemSpec("fofly/Sphere-v0", {"dim": 2})
    assert plain.to_json() == {"id": "fofly/Sphere-v0", "kwargs": {"dim": 2}}


# -- trusted inputs ------------------------------------------------------------------------
def _file(toy, tmp_path, name="r.jsonl") -> Path:
    """A valid results file of 4 toy runs on Sphere (dim 2, 3 iterations)."""
    path = tmp_path / name
    g = bench.build_grid([toy], ["Sphere:dim=2", "Sphere:dim=3"], runs=2, max_iter=3)
    bench.run_grid(g, path, executor="inline", quiet=True)
    return path


def _edit(path: Path, line: int, **changes) -> bytes:
    lines = path.read_bytes().splitlines(keepends=True)
    rec = json.loads(lines[line - 1])
    rec.update(changes)
    lines[line - 1] = (json.dumps(rec) + "\n").encode()
    path.write_bytes(b"".join(lines))
    return path.read_bytes()


_BOMB = encode_curve(np.zeros(1_000_000))  # 8 MB of zeros in about 8 kB of text


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"best_f": float("nan")}, "'best_f' is NaN"),
        ({"nfev": -5}, "'nfev' must be >= 0"),
        ({"nit": 1_000_000}, "'nit' must be in 0 .. max_iter = 3"),
        ({"max_iter": 10**12, "nit": 10**12}, "'max_iter' must be <="),
        ({"curve": _BOMB}, "curve holds more than 4 values"),
        ({"curve": encode_curve([1.0, 0.5])}, "holds 2 values, expected nit \\+ 1"),
        ({"curve": encode_curve([1.0, 0.5, 0.2, 0.1])}, "does not end at best_f"),
        ({"best_x": []}, "non-empty list of finite numbers"),
        ({"best_x": [0.1, float("inf")]}, "non-empty list of finite numbers"),
        ({"best_x": [float("-inf"), float("inf")]}, "non-empty list of finite numbers"),
        ({"best_x": [0.1, float("nan")]}, "non-empty list of finite numbers"),
        ({"best_x": [0.1, True]}, "non-empty list of finite numbers"),
        ({"best_x": [0.1, "0.2"]}, "non-empty list of finite numbers"),
        ({"wall_s": -1.0}, "'wall_s' must be a finite time >= 0"),
        ({"seed": -1}, "'seed' must be >= 0"),
        ({"optimum": float("nan")}, "'optimum' must be finite"),
        ({"problem": {"id": "fofly/Sphere-v0", "kwargs": {}, "digests": [1]}}, "digests"),
        ({"hyper": json.loads("[" * 50 + "]" * 50)}, "wrong type"),
    ],
)
def test_a_record_with_bad_values_is_refused_naming_its_line(toy, tmp_path, changes, match):
    path = _file(toy, tmp_path)
    data = _edit(path, 3, **changes)
    with pytest.raises(bench.ResultsError, match=f"line 3 is corrupt: .*{match}"):
        bench.read_results(path)
    with pytest.raises(bench.ResultsError, match="line 3 is corrupt"):
        bench.ResultsFile(path).open()
    assert path.read_bytes() == data  # left untouched


def test_finite_coordinates_whose_sum_overflows_are_read(toy, tmp_path):
    path = _file(toy, tmp_path)
    _edit(path, 3, best_x=[1.5e308, 1.5e308])  # the sum is inf, every value is finite
    from fofly.bench.results import iter_records

    assert [r.best_x for r in iter_records(path)][1] == [1.5e308, 1.5e308]


def test_deeply_nested_json_is_a_corrupt_line_not_a_crash(toy, tmp_path):
    path = _file(toy, tmp_path)
    path.write_bytes(path.read_bytes() + b"[" * 100_000 + b"]" * 100_000 + b"\n")
    with pytest.raises(bench.ResultsError, match="line 6 is corrupt"):
        bench.read_results(path)


def test_decompression_stops_at_the_cap():
    assert decode_curve(encode_curve([3.0, 2.0]), max_values=2).tolist() == [3.0, 2.0]
    with pytest.raises(ValueError, match="more than 1 values"):
        decode_curve(encode_curve([3.0, 2.0]), max_values=1)
    with pytest.raises(ValueError, match="more than 10 values"):
        decode_curve(_BOMB, max_values=10)
    with pytest.raises(ValueError, match="truncated"):
        decode_curve(encode_curve(np.arange(100.0))[:40], max_values=100)


def test_a_run_that_cannot_be_read_back_is_not_written(toy, tmp_path):
    path = _file(toy, tmp_path)
    good = bench.read_results(path)[0]
    nan = bench.RunRecord(**{**vars(good), "seed": 7, "best_f": float("nan")})
    ok = bench.RunRecord(**{**vars(good), "seed": 8})
    before = len(path.read_bytes().splitlines())
    with bench.ResultsFile(path) as rf, pytest.raises(bench.ResultsError, match="seed 7"):
        rf.append([nan, ok])
    assert [r.seed for r in bench.read_results(path)][-1] == 8  # the good one is kept
    assert len(path.read_bytes().splitlines()) == before + 1


def test_a_whole_last_record_without_its_newline_is_kept(toy, tmp_path):
    path = _file(toy, tmp_path)
    whole = path.read_bytes()
    path.write_bytes(whole[:-1])  # only the last newline lost
    assert len(bench.read_results(path)) == 4
    g = bench.build_grid([toy], ["Sphere:dim=2", "Sphere:dim=3"], runs=2, max_iter=3)
    s = bench.run_grid(g, path, executor="inline", quiet=True)
    assert (s.ran, s.skipped, s.repaired_bytes) == (0, 4, 0)
    assert path.read_bytes() == whole  # the newline is back, nothing cut


def test_conflicting_duplicates_are_reported_and_the_first_kept(toy, tmp_path, caplog):
    path = _file(toy, tmp_path)
    lines = path.read_bytes().splitlines(keepends=True)
    other = json.loads(lines[2])
    other["nfev"] += 1
    same = lines[1]  # an exact repeat is no conflict
    path.write_bytes(b"".join([*lines, (json.dumps(other) + "\n").encode(), same]))
    with caplog.at_level(logging.WARNING, logger="fofly.bench"):
        recs = bench.read_results(path)
    assert len(recs) == 4
    assert recs[1].nfev == other["nfev"] - 1  # line 3, the first, is kept
    assert f"{path}:3 and {path}:6 hold the same run" in caplog.text
    assert caplog.text.count("hold the same run") == 1


def test_records_that_do_not_fit_their_problem_are_skipped_with_a_warning(toy, tmp_path, caplog):
    path = _file(toy, tmp_path)
    _edit(path, 2, best_x=[0.1, 0.2, 0.3])  # a dim-2 run with 3 coordinates
    _edit(path, 5, problem={"id": "fofly/IK-v0", "kwargs": {"urdf": str(tmp_path / "gone")}})
    with caplog.at_level(logging.WARNING, logger="fofly.bench"):
        recs = bench.read_results(path)
    assert [r.source.rsplit(":", 1)[1] for r in recs] == ["3", "4"]
    assert "best_x has 3 values, the problem's dimension is 2" in caplog.text
    assert "skipped 1 record(s) of fofly/IK-v0" in caplog.text
    assert "the problem cannot be made" in caplog.text
    assert len(bench.read_results(path, check_problems=False)) == 4


def test_spelled_out_defaults_are_the_default_run(toy, tmp_path):
    path = tmp_path / "r.jsonl"
    g = bench.build_grid([toy], ["Sphere:dim=2"], runs=2, max_iter=3)
    assert bench.run_grid(g, path, executor="inline", quiet=True).ran == 2
    spelled = bench.build_grid(["toy:shrink=0.9"], ["Sphere:dim=2"], runs=2, max_iter=3)
    assert spelled.cells[0].algorithm == g.cells[0].algorithm
    assert bench.run_grid(spelled, path, executor="inline", quiet=True).skipped == 2
    # also a spec made by hand, and a record written with the default spelled out
    hand = bench.AlgorithmSpec("toy", {"shrink": 0.9})
    cell = bench.Cell(hand, g.cells[0].problem, 60, 3, (0,))
    assert cell.key(0) == g.cells[0].key(0)
    assert bench.build_grid(["toy:shrink=0.5"], ["Sphere:dim=2"], runs=1).cells[0].algorithm.hyper
