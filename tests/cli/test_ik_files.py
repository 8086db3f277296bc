"""``fofly ik`` under hostile files (issue 19) and its list options, output and timing lines
(issue 18.8): every bad input is exit 2 with one short line naming the file and the line or
row; ``-o`` replaces an old file whole or not at all."""

from __future__ import annotations

import os
import re
import struct
import subprocess
import sys
import threading

import numpy as np
import pytest

import fofly.robots as robots
from fofly.cli import main
from fofly.errors import FoflyError, InputFileError
from fofly.robots.targets import MAX_NUMBER_CHARS, read_targets

_EYE = "[0,1,0,0],[0,0,1,0],[0,0,0,1]"
_QUAT_HEADER = "x,y,z,qw,qx,qy,qz\n"


def _fail(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


def _npy_header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    """A version 1.0 .npy header alone (no data): what a forged file starts with."""
    text = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}"
    text += " " * (118 - len(text)) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode()


# -- hostile target files: exit 2, one line naming the file, the place and the reason ----------
_HOSTILE = {
    "deep.json": ("[" * 100_000 + "]" * 100_000, "JSON nested over 16 deep at line 1"),
    "digits.json": (
        f"[[1,0,0,{'1' * 5000}],{_EYE}]",
        "a number of 5,000 characters (at most 100) at line 1, column 9",
    ),
    "int400.json": (
        f"[[1,0,0,\n{'7' * 400}],{_EYE}]",
        "a number of 400 characters (at most 100) at line 2, column 1",
    ),
    "float.json": (f"[[1,0,0,1e999],{_EYE}]", "'1e999' is out of the float64 range at line 1"),
    "nan.json": (f"[[1,0,0,NaN],{_EYE}]", "NaN is not a finite number at line 1, column 9"),
    "huge.npy": (
        _npy_header((10**11, 4, 4)),
        "its header declares shape (100000000000, 4, 4) (12,800,000,000,000 bytes), over the",
    ),
    "short.npy": (_npy_header((5, 4, 4)) + b"\0" * 64, "(640 bytes of data) but the file holds 64"),
    "object.npy": (_npy_header((2,), "|O"), "expected a real numeric array, got dtype object"),
    "field.csv": (_QUAT_HEADER + "1" * 200_000 + ",0,0,1,0,0,0\n", "line 2 is over 65,536 bytes"),
    "quoted.csv": (  # one field over csv's own limit, in lines under the line cap
        _QUAT_HEADER + '"' + ("1" * 60_000 + "\n") * 3 + '",0,0,1,0,0,0\n',
        "not readable CSV at line 4: 'field larger than field limit (131072)'",
    ),
    "latin1.csv": (
        (_QUAT_HEADER + "0.1,0,0,1,0,0,0\n0.2,0,0,1,0,0,0,é\n").encode("latin-1"),
        "is not utf-8 text: byte 0xe9 at line 3, column 17 (save it as utf-8)",
    ),
    "short.csv": (_QUAT_HEADER + "0.1,0,0,1,0,0,0\n0.1,0,0\n", "line 3 has 3 field(s), the header"),
    "zero.csv": (_QUAT_HEADER + "\n0.1,0,0,1,0,0,0\n0.1,0,0,0,0,0,0\n", "line 4 has a zero quat"),
    "inf.csv": (_QUAT_HEADER + "0.1,0,0,1,0,0,0\n0.1,inf,0,1,0,0,0\n", "line 3, column y: 'inf'"),
    "rows.json": ("[[0.1,0,0,1,0,0,0],[0.1,0,0,0,0,0,0]]", "row 1 has a zero quaternion"),
}


@pytest.mark.parametrize("name", sorted(_HOSTILE))
def test_a_hostile_target_file_is_one_line_and_exit_2(name, tmp_path, capsys):
    content, message = _HOSTILE[name]
    path = tmp_path / name
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_bytes(content)
    code, err = _fail(["ik", "--targets", str(path)], capsys)
    assert code == 2
    assert err.count("\n") == 1 and len(err) < 400, err[:1000]
    assert err.startswith(f"fofly ik: error: targets file {str(path)!r}")
    assert message in err
    with pytest.raises(FoflyError, match=re.escape(message)):  # the library says the same
        read_targets(str(path))


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "targets.csv"
    os.mkfifo(fifo)
    result: list[BaseException] = []

    def read() -> None:
        try:
            read_targets(str(fifo))
        except BaseException as exc:  # handed to the main thread
            result.append(exc)

    t = threading.Thread(target=read, daemon=True)
    t.start()
    t.join(10)
    assert not t.is_alive()
    (exc,) = result
    assert isinstance(exc, InputFileError)
    assert str(exc) == f"targets file {str(fifo)!r} is not a regular file"


def test_json_text_pose_is_bounded_too(capsys):
    code, err = _fail(["ik", "--pose", "[" * 50_000 + "]" * 50_000], capsys)
    assert code == 2 and "the target: JSON nested over 16 deep" in err


def test_a_urdf_that_is_not_a_regular_file_exits_2(tmp_path, capsys):
    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)
    code, err = _fail(["ik", "--urdf", str(fifo), "--random", "1"], capsys)
    assert code == 2 and f"URDF file {str(fifo)!r} is not a regular file" in err


def test_good_files_still_read_exactly(tmp_path):
    arm = robots.make("franka-panda")
    T = arm.pose(np.random.default_rng(0).uniform(arm.lower, arm.upper, (3, 7)))
    np.save(tmp_path / "t.npy", T)
    np.testing.assert_array_equal(read_targets(str(tmp_path / "t.npy")), T)
    np.save(tmp_path / "f.npy", np.asfortranarray(T))
    np.testing.assert_array_equal(read_targets(str(tmp_path / "f.npy")), T)
    np.save(tmp_path / "i.npy", np.broadcast_to(np.eye(4, dtype=np.int32), (2, 4, 4)))
    np.testing.assert_array_equal(
        read_targets(str(tmp_path / "i.npy")), np.broadcast_to(np.eye(4), (2, 4, 4))
    )
    # a BOM, CRLF line ends, blank lines and a number of MAX_NUMBER_CHARS characters
    long = "0." + "1" * (MAX_NUMBER_CHARS - 2)
    path = tmp_path / "t.csv"
    path.write_bytes(
        ("\ufeff" + _QUAT_HEADER + f"{long},0,0,1,0,0,0\r\n\r\n,,,,,,\n0,0.2,0,1,0,0,0\n").encode()
    )
    got = read_targets(str(path))
    assert got.shape == (2, 4, 4) and got[0, 0, 3] == float(long) and got[1, 1, 3] == 0.2


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
@pytest.mark.slow
def test_a_million_row_csv_bad_in_its_last_row_is_one_line_in_bounded_memory(tmp_path):
    """Before: 38 MB of stderr (the whole array in the message) and +707 MB.  Now the CSV is
    streamed and the first bad row stops it: one line, within 256 MiB over the process's
    size once the CLI's modules are loaded."""
    path = tmp_path / "million.csv"
    with path.open("w") as fh:
        fh.write(_QUAT_HEADER)
        fh.write("0.3,0.1,0.2,1,0,0,0\n" * 999_999)
        fh.write("0.3,0.1,nan,1,0,0,0\n")
    code = (
        "import re, resource, sys\n"
        "import numpy, scipy.spatial.transform, tabulate\n"
        "import fofly.cli, fofly.robots, fofly.robots.targets\n"
        "fofly.robots.make('yumi-left')\n"
        "vm = int(re.search(r'VmSize:\\s+(\\d+) kB', open('/proc/self/status').read())[1])\n"
        "limit = vm * 1024 + 256 * 2**20\n"
        "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
        "sys.exit(fofly.cli.main(['ik', '--targets', sys.argv[1]]))\n"
    )
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", code, str(path)],
        capture_output=True,
        text=True,
        timeout=180,
        env=env,
    )
    assert out.returncode == 2, out.stderr[-2000:]
    assert out.stderr == (
        f"fofly ik: error: targets file {str(path)!r}: line 1000001, column z: 'nan' is not "
        "numeric (a finite float64 is expected)\n"
    )


# -- -o: replaced whole or not at all ---------------------------------------------------------
@pytest.mark.slow
def test_a_full_disk_leaves_the_old_output_whole(tmp_path):
    """A 2 kB file-size limit in a child process stands in for a full disk: exit 2 with a
    message, the old .json / .csv / .npy untouched, no temporary left."""
    old = {s: f"old {s} file\n".encode() for s in ("json", "csv", "npy")}
    for s, data in old.items():
        (tmp_path / f"sol.{s}").write_bytes(data)
    code = (
        "import resource, signal, sys\n"
        "from fofly.cli import main\n"
        "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))\n"
        "for path in sys.argv[1:]:\n"
        "    try:\n"
        "        main(['ik', '--robot', 'franka-panda', '--random', '40', '--engine', 'array',\n"
        "              '--restarts', '4', '--max-iter', '20', '-o', path])\n"
        "        print('exit 0')\n"
        "    except SystemExit as exc:\n"
        "        print('exit', exc.code)\n"
    )
    paths = [str(tmp_path / f"sol.{s}") for s in old]
    out = subprocess.run(
        [sys.executable, "-c", code, *paths], capture_output=True, text=True, timeout=300
    )
    exits = [line for line in out.stdout.splitlines() if line.startswith("exit")]
    assert exits == ["exit 2"] * 3, out.stderr[-2000:]
    for path in paths:
        assert f"fofly ik: error: cannot write {path!r}" in out.stderr
    assert out.stderr.count("the file was left as it was") == 3
    for s, data in old.items():
        assert (tmp_path / f"sol.{s}").read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sol.csv", "sol.json", "sol.npy"]


def test_outputs_replace_an_old_file_and_the_csv_is_plain_numbers(tmp_path, capsys):
    argv = ["ik", "--robot", "franka-panda", "--random", "3", "--num-solutions", "2"]
    for s in ("npy", "csv", "json"):
        path = tmp_path / f"sol.{s}"
        path.write_text("old")
        assert main([*argv, "-o", str(path)]) == 0
        assert path.read_bytes() != b"old"
    assert np.load(tmp_path / "sol.npy", allow_pickle=False).shape == (3, 2, 7)
    table = np.loadtxt(tmp_path / "sol.csv", delimiter=",", skiprows=1, dtype=np.float64)
    assert table.shape[1] == 2 + 7 + 3 and np.isfinite(table).all()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sol.csv", "sol.json", "sol.npy"]
    capsys.readouterr()


# -- list options: one parser, spaces and/or commas --------------------------------------------
def test_every_list_option_takes_spaces_or_commas(tmp_path, capsys):
    arm = robots.make("yumi-left")
    q = np.full(7, 0.3)
    p = arm.pose(q)[:3, 3]
    xyz_spaces = [repr(float(v)) for v in p]
    forms = {
        "spaces": [*xyz_spaces, "--quat", "1", "0", "0", "0"],
        "commas": [",".join(xyz_spaces), "--quat", "1,0,0,0"],
        "mixed": [f"{xyz_spaces[0]},", *xyz_spaces[1:], "--quat", "[1, 0, 0, 0]"],
    }
    outs = {}
    for form, xyz in forms.items():
        out = tmp_path / f"{form}.json"
        q_text = (
            [" ".join(map(repr, q.tolist()))] if form == "mixed" else list(map(repr, q.tolist()))
        )
        if form == "commas":
            q_text = [",".join(map(repr, q.tolist()))]
        argv = ["ik", "--xyz", *xyz, "--x0", *q_text, "--nearest", *q_text, "--restarts", "2"]
        assert main([*argv, "-o", str(out)]) == 0
        outs[form] = out.read_text()
    assert outs["spaces"] == outs["commas"] == outs["mixed"]
    capsys.readouterr()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--xyz", "1", "2", "3", "4"], "--xyz must be 3 finite numbers X Y Z"),
        (["--xyz", "1,2"], "--xyz must be 3 finite numbers X Y Z"),
        (["--xyz", "1", "2", "3", "--quat", "1", "0", "0"], "--quat must be 4 finite numbers"),
        (["--xyz", "1", "2", "3", "--rpy", "0", "0", "x"], "'x' is not a number"),
        (["--random", "1", "--nearest", "1 2 3 4 5 6 inf"], "--nearest must be 7 finite"),
        (["--random", "1", "--x0", "1" * 200, *"234567"], "is not a number"),
    ],
)
def test_list_option_errors(argv, message, capsys):
    code, err = _fail(["ik", *argv], capsys)
    assert code == 2 and message in err and err.count("\n") == 1 and len(err) < 300


# -- timing: the engine's loading is not the solve's time -------------------------------------
def test_engine_loading_is_reported_on_its_own_line(capsys):
    assert main(["ik", "--robot", "franka-panda", "--random", "2", "--engine", "array"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(r"engine array loaded in [0-9.e+-]+ ms", lines[-2])
    assert re.fullmatch(r"\d of 2 target\(s\) solved in [0-9.e+-]+ ms \(franka-panda\)", lines[-1])


@pytest.mark.slow
def test_the_solve_time_excludes_importing_the_engine():
    """In a fresh process the numba engine's import (and cache load or compile) takes far
    longer than solving one target: it is on the loading line, not in the solve time."""
    pytest.importorskip("numba")
    out = subprocess.run(
        [sys.executable, "-m", "fofly.cli", "ik", "--robot", "franka-panda", "--random", "1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    loaded = re.search(r"^engine numba loaded in ([0-9.e+-]+) ms$", out.stdout, re.M)
    solved = re.search(r"^1 of 1 target\(s\) solved in ([0-9.e+-]+) ms", out.stdout, re.M)
    assert loaded and solved, out.stdout
    assert float(solved[1]) < float(loaded[1])
