"""``fofly ik``: targets from every input form, the solver's table and files, bad input."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import fofly.robots as robots
from fofly.cli import main
from fofly.cli.args import UsageError
from fofly.cli.ik import pose_from_xyz, read_targets
from fofly.robots.urdf import rpy_matrix


def _fail(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


# -- target input ------------------------------------------------------------------------------
def test_xyz_with_rpy_follows_the_urdf_convention():
    T = pose_from_xyz([1.0, 2.0, 3.0], rpy=[0.3, -0.4, 2.0])
    np.testing.assert_allclose(T[:3, :3], rpy_matrix(0.3, -0.4, 2.0), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(T[:3, 3], [1, 2, 3])
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    Td = pose_from_xyz([0, 0, 0], rpy=[90, 0, 0], degrees=True)
    np.testing.assert_allclose(Td[:3, :3], rpy_matrix(math.pi / 2, 0, 0), atol=1e-15)
    np.testing.assert_array_equal(pose_from_xyz([4, 5, 6])[:3, :3], np.eye(3))


def test_quaternion_is_scalar_first_and_normalised():
    # 90 degrees about z: w = cos 45, z = sin 45 (given unnormalised x 2)
    T = pose_from_xyz([0, 0, 0], quat=[2 * math.cos(math.pi / 4), 0, 0, 2 * math.sin(math.pi / 4)])
    np.testing.assert_allclose(T[:3, :3], rpy_matrix(0, 0, math.pi / 2), atol=1e-15)
    with pytest.raises(UsageError, match="not all 0"):
        pose_from_xyz([0, 0, 0], quat=[0, 0, 0, 0])
    with pytest.raises(UsageError, match="not both"):
        pose_from_xyz([0, 0, 0], quat=[1, 0, 0, 0], rpy=[0, 0, 0])
    with pytest.raises(UsageError, match="3 finite numbers"):
        pose_from_xyz([0, float("nan"), 0])


def _poses(k=3, seed=0):
    rng = np.random.default_rng(seed)
    R = Rotation.random(k, random_state=seed).as_matrix()
    T = np.zeros((k, 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, rng.normal(size=(k, 3)), 1.0
    return T


def test_read_targets_from_json_npy_and_csv(tmp_path):
    T = _poses()
    np.testing.assert_array_equal(read_targets(json.dumps(T[0].tolist())), T[0])
    (tmp_path / "t.json").write_text(json.dumps(T.tolist()))
    np.testing.assert_array_equal(read_targets(str(tmp_path / "t.json")), T)
    np.save(tmp_path / "t.npy", T)
    np.testing.assert_array_equal(read_targets(str(tmp_path / "t.npy")), T)
    quat = Rotation.from_matrix(T[:, :3, :3]).as_quat(scalar_first=True)
    rows = np.concatenate([T[:, :3, 3], quat], axis=1)  # (K, 7)
    np.save(tmp_path / "q.npy", rows)
    np.testing.assert_allclose(read_targets(str(tmp_path / "q.npy")), T, atol=1e-14)
    rpy = Rotation.from_matrix(T[:, :3, :3]).as_euler("xyz")
    with (tmp_path / "r.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["yaw", "pitch", "roll", "z", "y", "x"])  # any column order
        for p, a in zip(T[:, :3, 3], rpy, strict=True):
            w.writerow([repr(float(v)) for v in (*a[::-1], *p[::-1])])
    np.testing.assert_allclose(read_targets(str(tmp_path / "r.csv")), T, atol=1e-14)
    with (tmp_path / "q.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x", "y", "z", "qw", "qx", "qy", "qz"])
        w.writerows(rows.tolist())
    np.testing.assert_allclose(read_targets(str(tmp_path / "q.csv")), T, atol=1e-14)


@pytest.mark.parametrize(
    ("content", "name", "match"),
    [
        ("a,b,c\n1,2,3\n", "t.csv", "the CSV header must name the columns"),
        ("x,y,z,roll,pitch,yaw\n1,2,3,a,0,0\n", "t.csv", "not numeric"),
        ("x,y,z,roll,pitch,yaw\n", "t.csv", "no target rows"),
        ("[1, 2", "t.json", "not valid JSON"),
        ("[[1, 2, 3]]", "t.json", r"got shape \(1, 3\)"),
        ('[["a", 1]]', "t.json", "expected numbers"),
        ("1 2 3", "t.txt", "target files are .npy, .json or .csv"),
    ],
)
def test_bad_target_files(tmp_path, content, name, match):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(UsageError, match=match):
        read_targets(str(path))


def test_missing_target_file_and_bad_json_text():
    with pytest.raises(UsageError, match=r"no target file at 'nope\.npy'"):
        read_targets("nope.npy")
    with pytest.raises(UsageError, match="not valid JSON"):
        read_targets("[[1, 0")


# -- bad command lines exit 2 -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ik"], "give one target: --pose, --xyz"),
        (["ik", "--random", "1", "--xyz", "1", "2", "3"], "(got --xyz, --random)"),
        (["ik", "--rpy", "0", "0", "0", "--random", "1"], "--quat and --rpy go with --xyz"),
        (["ik", "--random", "1", "--robot", "r2d2"], "unknown robot 'r2d2'"),
        (["ik", "--random", "1", "--urdf", "arm.urdf"], "--urdf needs --end-link"),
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
        (["ik", "--random", "1", "--x0", "a,b"], "--x0 must be 7 comma-separated numbers"),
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
