"""``fofly bench --suite bbob``: COCO's observer writes data that ``python -m cocopp`` reads."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fofly.bench import coco
from fofly.cli import main

ARGS = ["--functions", "1", "8", "15", "--instances", "1", "2", "--dims", "2", "5"]
ARGS += ["--budget-multiplier", "12", "-q"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("coco") / "exdata"
    assert main(["bench", "--suite", "bbob", "-a", "cma-es", "foa", *ARGS, "-o", str(out)]) == 0
    return out


def test_one_coco_folder_per_algorithm_with_every_problem(run, capsys):
    assert sorted(p.name for p in run.iterdir()) == ["CMA-ES", "FOA"]
    for name, pop in (("CMA-ES", {2: 6, 5: 8}), ("FOA", {2: 60, 5: 60})):
        records = coco.read_info(run / name)
        keys = [(r.function, r.dim, r.instance) for r in records]
        assert keys == [(f, d, i) for f in (1, 8, 15) for d in (2, 5) for i in (1, 2)]
        for r in records:
            budget = 12 * r.dim  # the run stops at the first ask that reaches the budget
            n, m = r.evaluations, pop[r.dim]
            assert budget <= n < budget + m or (n == m > budget)
            assert r.precision > 0
        assert (run / name / "data_f8" / "bbobexp_f8_DIM5.dat").is_file()
    assert not Path("exdata").exists()  # nothing left in the working directory


def test_coco_records_what_fofly_computes(run):
    """The same run on the plain (unobserved) problem: COCO logged fofly's own numbers."""
    from fofly.envs.bbob import BBOBProblem

    (record,) = [
        r for r in coco.read_info(run / "CMA-ES") if (r.function, r.dim, r.instance) == (8, 5, 2)
    ]
    p = BBOBProblem(8, 2, 5)
    n = coco.solve("cma-es", p, 12 * 5, seed=coco.problem_seed(0, 8, 5, 2))
    assert n == record.evaluations
    assert f"{p.best_fitness - p.optimum:.1e}" == f"{record.precision:.1e}"


@pytest.mark.slow
def test_cocopp_post_processes_the_data(run, tmp_path):
    # cocopp's quickest settings: few bootstrap samples, no SVG, no per-function ECDFs
    fast = ["--in-a-hurry=1000", "--no-svg", "--no-rld-single-fcts"]
    folders = [str(run / "CMA-ES"), str(run / "FOA")]
    proc = subprocess.run(
        [sys.executable, "-m", "cocopp", *fast, "-o", str(tmp_path / "pp"), *folders],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "ALL done" in proc.stdout
    (folder,) = (p.parent for p in (tmp_path / "pp").glob("*/index.html"))
    for dim in ("02D", "05D"):  # COCO's ECDF figure over all functions, per dimension
        assert (folder / f"pprldmany_{dim}_noiselessall.pdf").stat().st_size > 0
    assert "CMA-ES" in (folder / "ppfigs.html").read_text()


def test_a_rerun_gives_the_same_numbers_in_a_fresh_folder(run, tmp_path):
    folders = coco.run_suite(
        ["cma-es"],
        run,
        functions=[8],
        instances=[1, 2],
        dims=[2],
        budget_multiplier=12,
        quiet=True,
    )
    assert folders == [(run / "CMA-ES-0001").resolve()]
    first = (run / "CMA-ES" / "data_f8" / "bbobexp_f8_DIM2.tdat").read_text()
    again = (folders[0] / "data_f8" / "bbobexp_f8_DIM2.tdat").read_text()
    body = [ln for ln in first.splitlines() if not ln.startswith("%")]
    assert body and body == [ln for ln in again.splitlines() if not ln.startswith("%")]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["-a", "foa", "-p", "Sphere"], "--suite runs the suite's problems"),
        ([], "give --algorithms for --suite"),
        (["-a", "foa", "--functions", "25"], "function must be a BBOB function 1 .. 24"),
        (["-a", "foa", "--dims", "7"], "dims must be among COCO's (2, 3, 5, 10, 20, 40)"),
        (["-a", "foa", "--budget-multiplier", "0"], "expected a positive finite number"),
        (["-a", "nope"], "unknown algorithm 'nope'"),
    ],
)
def test_bad_suite_input_exits_2(argv, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", "bbob", *argv, "-o", str(tmp_path / "x"), "-q"])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_summary_table_holds_the_median_precision_and_solved_counts(run, tmp_path):
    folders = [run / "CMA-ES", run / "FOA"]
    path = coco.write_summary(folders, tmp_path / "bbob.md", command="fofly bench --suite bbob")
    text = path.read_text()
    assert "fofly bench --suite bbob" in text
    cells = {}
    for line in text.splitlines():
        if re.match(r"\| f\d+ ", line):
            f, d, *rest = (c.strip() for c in line.strip("|").split("|"))
            cells[f, int(d)] = rest
    assert set(cells) == {(f"f{f}", d) for f in (1, 8, 15) for d in (2, 5)}
    for k, folder in enumerate(folders):
        records = coco.read_info(folder)
        for (f, d), row in cells.items():
            vals = [r.precision for r in records if (f"f{r.function}", r.dim) == (f, d)]
            solved = sum(v <= coco.SOLVED for v in vals)
            assert row[k] == f"{float(np.median(vals)):.2e} ({solved}/{len(vals)})"


def test_summary_of_an_empty_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"no COCO \.info data"):
        coco.summary([tmp_path])
