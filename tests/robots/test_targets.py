"""Target poses from positions and orientations, and target files (fofly.robots.targets)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fofly.errors import ArgumentValueError
from fofly.robots import pose_from_xyz, read_targets
from fofly.robots.chain import rpy_matrix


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
    with pytest.raises(ArgumentValueError, match="not all 0"):
        pose_from_xyz([0, 0, 0], quat=[0, 0, 0, 0])
    with pytest.raises(ArgumentValueError, match="not both"):
        pose_from_xyz([0, 0, 0], quat=[1, 0, 0, 0], rpy=[0, 0, 0])
    with pytest.raises(ArgumentValueError, match="3 finite numbers"):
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
    with pytest.raises(ArgumentValueError, match=match):
        read_targets(str(path))


def test_missing_target_file_and_bad_json_text():
    with pytest.raises(ArgumentValueError, match=r"no target file at 'nope\.npy'"):
        read_targets("nope.npy")
    with pytest.raises(ArgumentValueError, match="not valid JSON"):
        read_targets("[[1, 0")


# -- CSV: plain groups in one call, the rest line by line --------------------------------------
@pytest.fixture
def small_chunks(monkeypatch):
    """Chunks of 500 rows (65,536 in use), groups of about 20 kB (8 MiB) halved down to 16
    lines (1024), so a small file spans several."""
    from fofly.robots import targets

    monkeypatch.setattr(targets, "_CSV_CHUNK", 500)
    monkeypatch.setattr(targets, "_CSV_GROUP_BYTES", 20_000)
    monkeypatch.setattr(targets, "_CSV_PIECE", 16)


def _by_line(monkeypatch):
    """Every group read line by line (the reader before groups were converted in one call)."""
    from fofly.robots import targets

    monkeypatch.setattr(targets, "_plain_rows", lambda *args: None)


def _csv_file(path, rows, *, header="x,y,z,qw,qx,qy,qz", extra=None):
    lines = [header]
    for k, r in enumerate(rows):
        lines.append(",".join(r))
        if extra is not None:
            lines.extend(extra(k))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


def _texts(rng, n):
    """Numbers as people and programs write them: repr's 17 digits, exponents, signs,
    padding, integers."""
    v = rng.normal(size=(n, 7)) * 10.0 ** rng.integers(-3, 4, size=(n, 7))
    styles = [repr, lambda x: f"{x:.3e}", lambda x: f" {x:+.6f} ", lambda x: f"{x:.0f}"]
    return [[styles[(k + j) % 4](float(x)) for j, x in enumerate(row)] for k, row in enumerate(v)]


def test_csv_groups_read_in_one_call_give_the_line_by_line_bits(
    tmp_path, monkeypatch, small_chunks
):
    rng = np.random.default_rng(4)
    rows = _texts(rng, 1400)  # three groups
    # the second group has a blank line, a CRLF line and a row with a spare column
    extras = {700: [""], 701: ["1,2,3,1,0,0,0\r"], 702: ["1,2,3,1,0,0,0,spare"]}
    plain = _csv_file(tmp_path / "plain.csv", rows)
    mixed = _csv_file(tmp_path / "mixed.csv", rows, extra=lambda k: extras.get(k, []))
    quoted = _csv_file(
        tmp_path / "quoted.csv", rows, extra=lambda k: ['"1",2,3,1,0,0,0'] * (k == 9)
    )
    order = _csv_file(
        tmp_path / "rpy.csv", [r[:6] for r in rows[:5000]], header="yaw,x,y,z,roll,pitch"
    )
    from fofly.robots import targets

    one_call = targets._plain_rows
    seen: list[tuple[int, bool]] = []  # per group or part: its lines, converted in one call
    monkeypatch.setattr(
        targets,
        "_plain_rows",
        lambda *a: seen.append((len(a[1]), (A := one_call(*a)) is not None)) or A,
    )
    got, groups = {}, {}
    for p in (plain, mixed, quoted, order):
        seen.clear()
        got[p], groups[p] = read_targets(p), list(seen)
    assert len(groups[plain]) >= 3 and all(ok for _, ok in groups[plain] + groups[order])
    in_one_call = sum(n for n, ok in groups[mixed] if ok)
    assert 1403 - 3 * 16 <= in_one_call < 1403  # the group with the odd lines, halved
    assert groups[quoted] == []  # the first group has a quote: all line by line
    _by_line(monkeypatch)
    for p, T in got.items():
        want = read_targets(p)
        assert T.shape == want.shape and np.array_equal(T, want), p
    assert len(got[mixed]) == len(rows) + 2


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        # a zero quaternion in the first chunk is refused before a short line in the third
        ({5: "1,2,3,0,0,0,0", 1400: "1,2"}, "line 7 has a zero quaternion"),
        # ... but a short line in the same chunk is met first (the chunk is not read yet)
        ({5: "1,2,3,0,0,0,0", 300: "1,2"}, "line 303 has 2 field(s), the header names 7"),
        # a value in the second group, after a blank line moved the chunks' lines
        ({30: "", 800: "1,2,3,nan,0,0,0"}, "line 803, column qw: 'nan' is not numeric"),
        ({1000: b"1,2,3,1,0,0,0\xff"}, "line 1002"),  # not UTF-8 text
        ({8: "1,2,3,1,0,0,0," + "9" * 70_000}, "line 10 is over 65,536 bytes long"),
    ],
)
def test_csv_faults_are_refused_as_line_by_line(
    tmp_path, monkeypatch, small_chunks, fault, message
):
    rows = [["0.3", "0.1", "0.2", "1", "0", "0", "0"]] * 1500
    path = tmp_path / "bad.csv"
    text = [b"x,y,z,qw,qx,qy,qz"] + [",".join(r).encode() for r in rows]
    for k, line in sorted(fault.items(), reverse=True):
        text.insert(k + 1, line if isinstance(line, bytes) else line.encode())  # after row k
    path.write_bytes(b"\n".join(text) + b"\n")
    errors = []
    for by_line in (False, True):
        if by_line:
            _by_line(monkeypatch)
        with pytest.raises(Exception) as err:  # the two readers' errors are compared below
            read_targets(str(path))
        errors.append((type(err.value), str(err.value)))
    assert errors[0] == errors[1]
    assert message in errors[0][1]
