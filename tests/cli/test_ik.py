"""``fofly ik``: targets from every input form, the solver's table and files, bad input."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from helpers.arms import SOFT_URDF
from scipy.spatial.transform import Rotation

import fofly.robots as robots
from fofly.cli import main


def _fail(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


# -- bad command lines exit 2 -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ik"], "give one target: --pose, --xyz"),
        (["ik", "--random", "1", "--xyz", "1", "2", "3"], "(got --xyz, --random)"),
        (["ik", "--rpy", "0", "0", "0", "--random", "1"], "--quat and --rpy go with --xyz"),
        (["ik", "--random", "1", "--robot", "r2d2"], "unknown robot 'r2d2'"),
        (["ik", "--random", "1", "--limits", "soft"], "--limits go with --urdf"),
        (["ik", "--random", "1", "--urdf", "nope.urdf", "--end-link", "t"], "no URDF file at"),
        (["ik", "--random", "1", "--end-link", "tool"], "go with --urdf"),
        (["ik", "--pose", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"], "not orthonormal"),
        (["ik", "--pose", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,2]]"], "not a rigid transform"),
        (["ik", "--random", "1", "-o", "out.txt"], "-o writes .npy, .csv or .json"),
        (["ik", "--random", "0"], "expected a positive integer, got '0'"),
        (["ik", "--random", "1", "--pos-tol", "0"], "expected a positive finite number"),
        (["ik", "--random", "1", "--rot-tol", "nan"], "expected a positive finite number"),
        (["ik", "--random", "1", "--num-solutions", "0"], "expected a positive integer"),
        (["ik", "--random", "1", "--nearest", "1,2"], "--nearest must be 7 finite numbers"),
        (
            ["ik", "--random", "1", "--x0", "a,b"],
            "--x0 must be 7 numbers for yumi-left (space- or comma-separated): 'a' is not",
        ),
        (["ik", "--xyz", "1", "2", "--quat", "1", "0", "0", "0"], "--xyz must be 3 finite"),
        (["ik", "--xyz", "1", "2", "3", "--rpy", "0", "nan", "0"], "--rpy must be 3 finite"),
        (["ik", "--xyz", "1", "2", "3", "--quat", "0", "0", "0", "0"], "not all 0"),
        (["ik", "--random", "1", "--global-stage", "nope"], "unknown algorithm 'nope'"),
        (["ik", "--targets", "nope.csv"], "no target file at 'nope.csv'"),
        (["ik", "--random", "1", "--engine", "fast"], "engine must be one of"),
    ],
)
def test_bad_input_exits_2_with_a_message(argv, message, capsys):
    code, err = _fail(argv, capsys)
    assert code == 2
    assert message in err


# -- solving ------------------------------------------------------------------------------------
def test_random_targets_solved_printed_and_written(tmp_path, capsys):
    out = tmp_path / "sol.json"
    argv = ["ik", "--robot", "kuka-iiwa14", "--random", "2", "--target-seed", "3"]
    assert main([*argv, "--num-solutions", "2", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "joint_1" in text and "pos err (m)" in text and "2 of 2 target(s) solved" in text
    doc = json.loads(out.read_text())
    arm = robots.make("kuka-iiwa14")
    T = np.array(doc["targets"])
    assert doc["robot"] == "kuka-iiwa14" and doc["success"] == [True, True]
    for k in range(2):
        Q = np.array(doc["joints"][k])
        assert 1 <= Q.shape[0] <= 2 and np.all(Q >= arm.lower) and np.all(Q <= arm.upper)
        pos, ang = arm.pose_error(Q, T[k])
        assert np.all(pos <= 1e-5) and np.all(ang <= 1e-5)
        np.testing.assert_allclose(doc["position_error"][k], pos, rtol=0, atol=1e-15)
    for suffix in ("npy", "csv"):
        path = tmp_path / f"sol.{suffix}"
        assert main([*argv, "--num-solutions", "2", "-o", str(path)]) == 0
    Q = np.load(tmp_path / "sol.npy")
    assert Q.shape == (2, 2, 7)
    arr = tmp_path / "array.json"  # the array engine: the same solutions to rounding
    assert main([*argv, "--num-solutions", "2", "--engine", "array", "-o", str(arr)]) == 0
    other = json.loads(arr.read_text())
    assert other["settings"]["engine"] == "array" and doc["settings"]["engine"] == "numba"
    for k in range(2):
        np.testing.assert_allclose(other["joints"][k], doc["joints"][k], rtol=0, atol=1e-9)
    with (tmp_path / "sol.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["target"] == "0" and float(rows[0]["joint_1"]) == Q[0, 0, 0]
    assert all(r["success"] == "1" for r in rows)
    for r in rows:  # plain numbers: float() reads every one (no "np.float64(...)")
        assert all(float(r[c]) >= 0 for c in ("position_error", "orientation_error"))
        assert not any("np." in v for v in r.values())
    capsys.readouterr()


def test_xyz_rpy_target_on_yumi_in_mm_and_the_plot(tmp_path, capsys):
    arm = robots.make("yumi-left")
    T = arm.pose(np.full(7, 0.3))
    rpy = Rotation.from_matrix(T[:3, :3]).as_euler("xyz")
    png = tmp_path / "arm.png"
    argv = ["ik", "--xyz", *map(repr, T[:3, 3].tolist()), "--rpy", *map(repr, rpy.tolist())]
    assert main([*argv, "--pos-tol", "1e-2", "--plot", str(png), "--seed", "1"]) == 0
    assert "1 of 1 target(s) solved" in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_unreachable_target_is_reported_not_raised(capsys):
    far = "[[1,0,0,5000],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"  # 5 m from a 0.5 m YuMi arm
    assert main(["ik", "--pose", far, "--max-iter", "5", "--restarts", "2"]) == 0
    out = capsys.readouterr().out
    assert "0 of 1 target(s) solved" in out and " no" in out


def test_urdf_robot_and_unwritable_output(tmp_path, capsys, example_plugin):
    path = tmp_path / "arm.urdf"
    path.write_text(robots.make("two-link").to_urdf())
    argv = ["ik", "--urdf", str(path), "--end-link", "tip", "--random", "1"]
    assert main(argv) == 0
    assert "shoulder" in capsys.readouterr().out
    code, err = _fail([*argv, "-o", str(tmp_path / "missing" / "x.npy")], capsys)
    assert code == 2 and "cannot write" in err
    # the end link defaults to the single leaf; --limits soft reads <safety_controller>
    soft = tmp_path / "soft.urdf"
    soft.write_text(SOFT_URDF)
    assert main(["ik", "--urdf", str(soft), "--limits", "soft", "--random", "2"]) == 0
    assert "2 of 2 target(s) solved" in capsys.readouterr().out


# -- partial poses (--position-only, --free-axis) ---------------------------------------------
@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ([], "add --position-only"),
        ([], "--free-axis z"),
        (["--free-axis", "z"], "--free-axis needs the axis direction"),
        (["--position-only", "--free-axis", "z"], "not both"),
    ],
)
def test_xyz_alone_needs_position_only(extra, message, capsys):
    code, err = _fail(["ik", "--xyz", "300", "100", "200", *extra], capsys)
    assert code == 2
    assert message in err


def test_position_only_and_free_axis_targets(tmp_path, capsys):
    arm = robots.make("yumi-left")
    p = arm.pose(np.full(7, 0.3))[:3, 3]
    out = tmp_path / "sol.npy"
    xyz = ["ik", "--xyz", *map(repr, p.tolist()), "--pos-tol", "1e-2"]
    assert main([*xyz, "--position-only", "-o", str(out)]) == 0
    assert "1 of 1 target(s) solved" in capsys.readouterr().out
    q = np.load(out)[0, 0]
    assert np.abs(arm.pose(q)[:3, 3] - p).max() <= 1e-2
    # the identity's z axis, any spin about it: reachable for this position
    assert main([*xyz, "--rpy", "0", "0", "0", "--free-axis", "z", "-o", str(out)]) == 0
    assert "1 of 1 target(s) solved" in capsys.readouterr().out
    M = arm.pose(np.load(out)[0, 0])
    assert np.arccos(min(1.0, M[2, 2])) <= 1e-5


def test_tolerances_option(capsys):
    ok = ["ik", "--robot", "kuka-iiwa14", "--random", "2", "--tolerances"]
    assert main([*ok, "1e-3", "1e-3", "1e-3", "0.01", "0.01", "inf"]) == 0
    assert "2 of 2 target(s) solved" in capsys.readouterr().out
    code, err = _fail([*ok, "1e-3", "nan", "1", "0", "0", "0"], capsys)
    assert code == 2 and "--tolerances must be 6 numbers" in err
    code, err = _fail([*ok, "1e-3", "-1", "1", "0", "0", "0"], capsys)
    assert code == 2 and "tolerances must be >= 0" in err
