"""The ``fofly`` command: list, bench, report; bad input gives exit 2 and a clear message."""

from __future__ import annotations

import re

import pytest
from helpers.markdown import squash

from fofly import bench
from fofly.bench.report import fmt
from fofly.cli import main


def _fail(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


def test_list_still_lists_problems_and_algorithms(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "fofly/Sphere-v0" in out and "fofly/YuMiIK-v0" in out
    assert "hmfoa" in out and "scipy-de" in out


def test_bench_then_report(toy, tmp_path, capsys):
    res, rep = tmp_path / "r.jsonl", tmp_path / "rep"
    argv = ["bench", "-a", "toy", "-p", "Sphere:dim=3", "--runs", "2", "--max-iter", "5"]
    assert main([*argv, "-o", str(res), "--in-process", "--report", str(rep)]) == 0
    err = capsys.readouterr().err
    assert "2 run(s) finished, 0 already in" in err
    assert len(bench.read_results(res)) == 2
    md = squash((rep / "report.md").read_text())
    assert "| f1 | Best |" in md and "population 60, 5 iterations, 2 runs" in md
    assert main([*argv, "-o", str(res), "--in-process"]) == 0
    assert "2 of 2 runs already in" in capsys.readouterr().err
    assert main(["report", str(res), "-o", str(rep), "--no-figures", "--sr-threshold", "1e3"]) == 0
    assert "| | SR | 100% |" in squash((rep / "report.md").read_text())  # every f <= 1e3


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["bench", "-a", "nope", "-p", "Sphere"], "unknown algorithm 'nope'; known: ae-lgms-foa"),
        (["bench", "-a", "hmfoa", "-p", "Sphre"], "unknown problem 'Sphre'; known: Ackley, "),
        (["bench", "--preset", "table9"], "invalid choice: 'table9' (choose from 'paper'"),
        (["bench", "--preset", "table3", "-p", "Sphere"], "either --preset or --problems"),
        (["bench", "-p", "Sphere"], "give --algorithms"),
        (["bench"], "give a --preset or a list of --problems"),
        (["bench", "--preset", "table3", "--runs", "0"], "expected a positive integer, got '0'"),
        (["bench", "--preset", "table3", "--runs", "x"], "expected a positive integer, got 'x'"),
        (["report", "r.jsonl", "--sr-threshold", "abc"], "expected a number such as 1e-9"),
        (["report", "r.jsonl", "--sr-threshold", "nan"], "expected a number >= 0"),
        (["report", "r.jsonl", "--plot-floor", "0"], "expected a positive finite number"),
        (["bench", "--preset", "table3", "--workers", "2", "--in-process"], "not allowed with"),
    ],
)
def test_usage_errors_exit_2_with_a_clear_message(argv, message, capsys, tmp_path):
    code, err = _fail(argv, capsys)
    assert code == 2
    assert message in err


def test_bad_results_files_exit_2_and_stay_untouched(toy, tmp_path, capsys):
    foreign = tmp_path / "data.csv"
    foreign.write_bytes(b"a,b\n1,2\n")
    corrupt = tmp_path / "c.jsonl"
    corrupt.write_bytes(b'{"format": "fofly-bench-results", "version": 1}\n{"seed": 1}\n')
    empty = tmp_path / "e.jsonl"
    empty.write_bytes(b'{"format": "fofly-bench-results", "version": 1}\n')
    bench_argv = ["bench", "-a", "toy", "-p", "Sphere:dim=3", "--runs", "1", "--max-iter", "2"]
    for path, message in ((foreign, "is not a fofly results file"), (corrupt, "line 2 is corrupt")):
        before = path.read_bytes()
        for argv in (["report", str(path)], [*bench_argv, "--in-process", "-o", str(path)]):
            code, err = _fail(argv, capsys)
            assert code == 2 and message in err
            assert path.read_bytes() == before
    code, err = _fail(["report", str(empty), "-o", str(tmp_path / "rep")], capsys)
    assert code == 2 and "the results hold no runs" in err
    code, err = _fail(["report", str(tmp_path / "missing.jsonl")], capsys)
    assert code == 2 and "no results file at" in err


def test_demo_prints_tables_4_to_6_beside_the_papers(capsys, tmp_path):
    res = tmp_path / "demo.jsonl"
    argv = ["demo", "--seeds", "2", "--max-iter", "20", "-q", "-o", str(res), "--workers", "1"]
    assert main(argv) == 0
    out = squash(capsys.readouterr().out)
    recs = bench.read_results(res)
    assert sorted((r.algorithm, r.seed) for r in recs) == [
        ("hmfoa", 0),
        ("hmfoa", 1),
        ("scipy-de", 0),
        ("scipy-de", 1),
    ]
    assert {(r.problem["id"], r.pop_size, r.max_iter) for r in recs} == {
        ("fofly/YuMiIK-v0", 100, 20)
    }
    assert "| | HMFOA | scipy-DE |" in out
    best = min(r.best_f for r in recs if r.algorithm == "hmfoa")
    assert f"| Best | {fmt(best)} (4.829e-16) |" in out
    assert "| SR (%) |" in out and "(94%)" in out
    assert "| p_x* - p_x (mm) |" in out and "(-3.553e-15)" in out  # Table 6, HMFOA's px
    assert "fofly bench --preset paper" in out
    # the IK solver on the same target, at the L1 floor of eq. 24 (about 1.40e-10)
    solved = re.search(r"fofly.ik.solve .* fitness (\S+) in (\d+) ms", out)
    assert solved and float(solved[1]) <= 1.5e-10 and int(solved[2]) < 1000


def test_report_merges_results_files_counting_each_run_once(toy, tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    argv = ["bench", "-a", "toy", "-p", "Sphere:dim=3", "--max-iter", "5", "--in-process", "-q"]
    assert main([*argv, "--runs", "2", "-o", str(a)]) == 0
    assert main([*argv, "--runs", "3", "-o", str(b)]) == 0
    assert main(["report", str(a), str(b), "-o", str(tmp_path / "ab"), "--no-figures"]) == 0
    assert main(["report", str(b), "-o", str(tmp_path / "b"), "--no-figures"]) == 0
    for name in ("report.md", "functions_d3_m60_t5.csv"):
        assert (tmp_path / "ab" / name).read_text() == (tmp_path / "b" / name).read_text()
    assert "3 runs per algorithm" in (tmp_path / "b" / "report.md").read_text()
    doc = tmp_path / "REPRODUCTION.md"
    assert main(["report", str(b), "--reproduction", str(doc)]) == 0
    assert doc.read_text().startswith("# Reproducing Shi et al. (2020) with fofly")
    assert (tmp_path / "docs" / "figures" / "functions_d3_m60_t5.png").is_file()
