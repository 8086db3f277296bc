"""Reliability of the results file: concurrent benches, trusted inputs, what is skipped."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

from fofly import bench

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


def test_a_urdf_problem_is_keyed_by_the_files_content(toy, tmp_path):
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
    digests = {r.problem["digests"]["urdf"] for r in bench.read_results(path)}
    assert len(digests) == 2 and all(d.startswith("sha256:") for d in digests)
    # a problem naming no file keeps the key it had (results files stay resumable)
    plain = bench.ProblemSpec("fofly/Sphere-v0", {"dim": 2})
    assert plain.to_json() == {"id": "fofly/Sphere-v0", "kwargs": {"dim": 2}}
