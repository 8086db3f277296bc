"""`fofly report` under hostile results files: injected names, inflating curves, big files,
a full disk, FIFOs and undecodable bytes (issue 19, "Dask and reports")."""

from __future__ import annotations

import csv
import itertools
import json
import os
import re
import subprocess
import sys
import threading

import numpy as np
import pytest

from fofly.bench import RunRecord
from fofly.bench.results import MAX_ITER, ResultsError, _header, encode_curve, iter_records
from fofly.bench.stats import summarize
from fofly.bench.tally import Tally
from fofly.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EVIL = "evil|<script>alert(1)</script>\n# Injected `code` [x](http://e.vil)"


def _rec(algorithm, seed, best_f=1.0, curve=None, hyper=None, nit=2, max_iter=2):
    curve = np.linspace(10.0, best_f, nit + 1) if curve is None else curve
    return RunRecord(
        algorithm=algorithm,
        problem={"id": "fofly/Sphere-v0", "kwargs": {"dim": 2}},
        pop_size=5,
        max_iter=max_iter,
        seed=seed,
        best_f=float(best_f),
        best_x=[0.0, 0.0],
        nfev=5 * (nit + 1),
        nit=nit,
        curve=np.asarray(curve, dtype=float),
        hyper=hyper or {},
        optimum=0.0,
    )


def _write(path, records):
    with open(path, "wb") as fh:
        fh.write(_header())
        for r in records:
            fh.write((json.dumps(r.to_json()) + "\n").encode())
    return path


def _child(code, *args, mem=None, fsize=None, timeout=120):
    """Run ``code`` in a child Python with an address-space / file-size limit; the child
    prints its peak RSS (MiB) on its last line."""
    pre = "import resource, signal, sys\n"
    if mem is not None:
        pre += f"resource.setrlimit(resource.RLIMIT_AS, ({mem}, {mem}))\n"
    if fsize is not None:
        pre += "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
        pre += f"resource.setrlimit(resource.RLIMIT_FSIZE, ({fsize}, {fsize}))\n"
    post = "\nprint('peak', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)\n"
    env = {**os.environ, "PYTHONPATH": ROOT, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-c", pre + code + post, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def _cli(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # an error: argparse's exit with its message
        return int(exc.code)


def _peak(out) -> int:
    return int(re.findall(r"^peak (\d+)$", out.stdout, re.M)[-1])


def _report_in_bounded_memory(path, out_dir, *flags: str, mem: int, timeout: float) -> None:
    """``fofly report path -o out_dir *flags`` in a child under an address-space limit of
    ``mem`` bytes: it succeeds, at a peak of less than 1 GiB."""
    code = (
        "from fofly.cli import main\n"
        "rc = main(['report', sys.argv[1], '-o', sys.argv[2], *sys.argv[3:]])\n"
        "assert rc == 0, rc\n"
    )
    out = _child(code, path, out_dir, *flags, mem=mem, timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    assert _peak(out) < 1024, out.stdout


# --------------------------------------------------------------------------- injection


def test_names_from_a_results_file_are_inert_in_report_md(tmp_path):
    recs = [_rec("foa", s, 1.0 + s) for s in range(3)]
    recs += [_rec(EVIL, s, 2.0 + s) for s in range(3)]
    recs += [
        _rec("hmfoa", s, 3.0 + s, hyper={"note": "<img src=x onerror=alert(1)>|"}) for s in range(3)
    ]
    res = _write(tmp_path / "r.jsonl", recs)
    assert main(["report", str(res), "-o", str(tmp_path / "rep"), "--no-figures"]) == 0
    md = (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    assert "<script>" not in md and "<img" not in md
    assert "&lt;script&gt;" in md  # shown, not run
    assert not re.search(r"^# Injected", md, re.M)  # no heading from a name
    assert "](http://e.vil)" not in md  # no link
    assert "`code`" not in md
    pipes = [
        len(re.findall(r"(?<!\\)\|", ln)) if ln.startswith("|") else 0 for ln in md.splitlines()
    ]
    for a, b in itertools.pairwise(pipes):  # every row of a table keeps its columns
        assert not (a and b) or a == b, md


def test_csv_cells_that_would_run_as_formulas_are_neutralised_numbers_kept(tmp_path):
    names = ["+SUM(A1:A9)", "=cmd|' /C calc'!A0", "@SUM(1)", "-2+3", "\tx", "\rx"]
    recs = [_rec(n, s, -1.5e-3 - s) for n in names for s in range(2)]
    res = _write(tmp_path / "r.jsonl", recs)
    assert main(["report", str(res), "-o", str(tmp_path / "rep"), "--no-figures"]) == 0
    cells = []
    for p in sorted((tmp_path / "rep").glob("*.csv")):
        with open(p, newline="", encoding="utf-8") as fh:
            cells += [c for row in csv.reader(fh) for c in row]
    risky = [c for c in cells if c[:1] in ("=", "+", "-", "@", "\t", "\r")]
    assert risky, "the numbers should be there"
    for c in risky:
        float(c)  # only numbers start that way: -0.0015 and the like
    assert "-0.0015" in cells  # a negative number stays a number
    assert any(c.startswith("'+SUM(A1:A9)") for c in cells)
    assert any(c.startswith("'=cmd|") for c in cells)


def test_the_escaping_leaves_fofly_s_own_names_alone():
    from fofly.bench.escape import csv_cell, md

    for name in ("HMFOA[bound=clip]", "Sphere[dim=30]", "LGMS-FOA", "f1 Sphere", "scipy-DE"):
        assert md(name) == name and csv_cell(name) == name
    assert md("a|b\nc") == "a\\|b c" and md("# x") == "\\# x"
    assert csv_cell("-1.5e-3") == "-1.5e-3" and csv_cell(-1.5) == -1.5
    assert csv_cell("-x") == "'-x"


# --------------------------------------------------------------------------- memory


@pytest.mark.slow
def test_curves_that_inflate_report_in_bounded_memory(tmp_path):
    """12 records of 10 M-point constant curves: 1.9 MB of file, 0.96 GB of curves."""
    n = MAX_ITER
    curve = encode_curve(np.ones(n + 1))
    path = tmp_path / "inflate.jsonl"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(_header().decode())
        for algo in ("foa", "hmfoa"):
            for seed in range(6):
                d = _rec(algo, seed, 1.0, curve=[1.0], nit=0, max_iter=n).to_json()
                d.update(nit=n, curve=curve, nfev=5 * (n + 1))
                fh.write(json.dumps(d) + "\n")
    assert path.stat().st_size < 2.5e6
    _report_in_bounded_memory(path, tmp_path / "rep", mem=2 * 2**30, timeout=180)
    md = (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    assert "12 runs" in md and "at most 1001 iterations" in md


def test_a_curve_longer_than_its_nit_is_refused_before_it_is_inflated(tmp_path):
    d = _rec("foa", 0, 1.0).to_json()
    d["curve"] = encode_curve(np.ones(MAX_ITER + 1))  # 10 M values for nit = 2
    path = tmp_path / "r.jsonl"
    path.write_text(_header().decode() + json.dumps(d) + "\n", encoding="utf-8")
    code = (
        "from fofly.cli import main\n"
        "try:\n"
        "    rc = main(['report', sys.argv[1], '-o', sys.argv[2]])\n"
        "except SystemExit as exc:\n"
        "    rc = exc.code\n"
        "print('rc', rc)\n"
    )
    out = _child(code, path, tmp_path / "rep", mem=1 * 2**30, timeout=60)
    assert "rc 2" in out.stdout, out.stderr[-2000:]
    assert "line 2" in out.stderr and "more than 3 values" in out.stderr
    with pytest.raises(ResultsError, match="line 2 is corrupt"):
        list(iter_records(path))


def _big_file(path, records=83_455):
    """~110 MiB: 3 algorithms x 27,818 seeds on a 50-D problem, 1000 iterations each; the
    best-so-far curves improve a dozen times, so 1001 points take ~200 bytes of the file
    (and 8 kB once inflated)."""
    rng = np.random.default_rng(1)
    pool = []
    for _ in range(500):
        levels = np.sort(rng.random(12) * 100.0)[::-1]
        steps = np.sort(rng.choice(np.arange(1, 1001), size=11, replace=False))
        c = np.repeat(levels, np.diff(np.r_[0, steps, 1001]))
        pool.append((float(c[-1]), encode_curve(c), rng.uniform(-5, 5, 50).tolist()))
    algos = ("foa", "hmfoa", "ifoa")
    base = _rec("foa", 0, 1.0, curve=np.zeros(1001), nit=1000, max_iter=1000).to_json()
    base["problem"]["kwargs"]["dim"] = 50
    lines: dict[tuple[int, int], tuple[str, str]] = {}  # each line's text around its seed
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(_header().decode())
        for i in range(records):
            key = (i % len(pool), i % 3)
            if key not in lines:
                f, c, x = pool[key[0]]
                base.update(algorithm=algos[key[1]], seed=123456789, best_f=f, curve=c, best_x=x)
                head, tail = json.dumps(base).split('"seed": 123456789')
                lines[key] = (head + '"seed": ', tail + "\n")
            head, tail = lines[key]
            fh.write(head + str(i // 3) + tail)


@pytest.mark.slow
def test_a_100_mib_results_file_reports_in_under_1_gib(tmp_path):
    path = tmp_path / "big.jsonl"
    _big_file(path)
    assert path.stat().st_size >= 100 * 2**20  # before the fix: a peak of 2.0 GiB
    _report_in_bounded_memory(path, tmp_path / "rep", "--bands", mem=3 * 2**30, timeout=300)
    md = (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    assert "83455 runs" in md and "at most 100 runs" in md


def test_a_tally_gives_the_statistics_of_the_whole_records():
    recs = [
        _rec("foa", s, float(v), curve=np.linspace(9, v, 4), nit=3, max_iter=3)
        for s, v in zip([5, 1, 3, 0, 2], [0.5, 2.0, 0.5, 3.0, 1e-12], strict=True)
    ]
    whole = summarize(sorted(recs, key=lambda r: r.seed))  # as group_records gives them
    (by_algo,) = Tally().update(reversed(recs)).stats().values()
    (s,) = by_algo.values()
    for k in ("n", "best", "mean", "worst", "std", "sr", "std_sample"):
        assert getattr(s, k) == getattr(whole, k), k
    assert s.best_run.seed == whole.best_run.seed == 2 and s.best_run.best_x == [0.0, 0.0]
    assert np.array_equal(s.curves, whole.curves) and s.iterations is None
    assert [r.seed for r in s.runs] == [r.seed for r in whole.runs]
    from fofly.bench.anytime import ert, hitting_evaluations, log_targets

    t = log_targets()
    assert np.array_equal(hitting_evaluations(s.runs, t), hitting_evaluations(whole.runs, t))
    assert ert(s.runs, 1e-8) == ert(whole.runs, 1e-8)
    small = Tally(sample_runs=2, curve_points=3).update(recs).stats()
    (s2,) = next(iter(small.values())).values()
    assert s2.curves.shape == (2, 3) and s2.iterations.tolist() == [0, 2, 3]
    assert s2.curves[:, -1].tolist() == [3.0, 2.0]  # seeds 0 and 1


# --------------------------------------------------------------------------- files


@pytest.mark.slow
def test_a_full_disk_is_an_error_and_no_file_is_left_cut(tmp_path):
    res = _write(tmp_path / "r.jsonl", [_rec("foa", s, 1.0 + s) for s in range(3)])
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "report.md").write_text("old")
    code = (
        "from fofly.cli import main\n"
        "try:\n"
        "    rc = main(['report', sys.argv[1], '-o', sys.argv[2]])\n"
        "except SystemExit as exc:\n"
        "    rc = exc.code\n"
        "print('rc', rc)\n"
    )
    out = _child(code, res, rep, fsize=2048, timeout=120)
    assert "rc 2" in out.stdout, (out.stdout, out.stderr[-2000:])
    assert "cannot write" in out.stderr
    assert (rep / "report.md").read_text() == "old"
    for p in rep.iterdir():  # whole files or none: no temporary, nothing cut at the limit
        assert not p.name.startswith("."), p
        assert p.stat().st_size < 2048


def test_a_fifo_is_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "pipe.jsonl"
    os.mkfifo(fifo)
    codes: list[int] = []
    t = threading.Thread(
        target=lambda: codes.append(_cli(["report", str(fifo), "-o", str(tmp_path / "o")])),
        daemon=True,
    )
    t.start()
    t.join(20)
    if t.is_alive():  # unblock the reader before failing
        with open(fifo, "wb"):
            pass
        pytest.fail("fofly report blocked on a FIFO")
    assert codes == [2]
    assert "not a regular file" in capsys.readouterr().err


def test_a_line_that_is_not_utf8_names_the_file_and_line(tmp_path, capsys):
    res = _write(tmp_path / "r.jsonl", [_rec("foa", s) for s in range(2)])
    data = res.read_bytes().replace(b'"foa"', b'"f\xe9a"', 1)  # Latin-1 in line 2
    res.write_bytes(data)
    assert _cli(["report", str(res), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "r.jsonl line 2 is not UTF-8 text" in err and "0xe9" in err
