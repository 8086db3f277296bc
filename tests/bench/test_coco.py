"""``fofly bench --suite bbob``: COCO's observer writes data that ``python -m cocopp`` reads."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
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
        assert (run / name / "f08_d05_i001" / "data_f8" / "bbobexp_f8_DIM5.dat").is_file()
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
    # cocopp's quickest settings: few bootstrap samples, no SVG, no per-function ECDFs,
    # figures as PNG (a PDF embeds its fonts: twice the time), no scatter plot of the two
    # algorithms' run lengths (it reads the same data the ECDFs and tables read)
    fast = ["--in-a-hurry=1000", "--no-svg", "--no-rld-single-fcts"]
    folders = [str(run / "CMA-ES"), str(run / "FOA")]
    code = (
        "import sys, cocopp\n"
        "cocopp.genericsettings.isScatter = False\n"
        "cocopp.genericsettings.figure_file_formats = ['png']\n"
        "cocopp.main(sys.argv[1:])\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, *fast, "-o", str(tmp_path / "pp"), *folders],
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
        assert (folder / f"pprldmany_{dim}_noiselessall.png").stat().st_size > 0
    assert "CMA-ES" in (folder / "ppfigs.html").read_text()


def _bodies(folder: Path) -> dict[str, list[str]]:
    """Every COCO data file under ``folder`` without its comment lines (which hold times)."""
    return {
        str(p.relative_to(folder)): [ln for ln in p.read_text().splitlines() if ln[:1] != "%"]
        for p in sorted(folder.rglob("*.tdat"))
    }


def test_a_rerun_into_the_same_folder_resumes_without_running_again(run):
    before = {p: p.stat().st_mtime_ns for p in (run / "CMA-ES").rglob("*") if p.is_file()}
    folders = coco.run_suite(
        ["cma-es"], run, functions=[8], instances=[1, 2], dims=[2], budget_multiplier=12, quiet=True
    )
    assert folders == [(run / "CMA-ES").resolve()]
    assert sorted(p.name for p in run.iterdir()) == ["CMA-ES", "FOA"]  # no CMA-ES-0001
    after = {p: p.stat().st_mtime_ns for p in (run / "CMA-ES").rglob("*") if p.is_file()}
    assert after == before  # every problem was there: nothing ran, nothing was rewritten


def test_the_executors_give_the_same_numbers(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    kw = {"functions": [1, 8, 15], "instances": [1, 2], "dims": [2, 5]}
    (inline,) = coco.run_suite(
        ["cma-es"], tmp_path / "out", budget_multiplier=12, quiet=True, executor="inline", **kw
    )
    assert _bodies(inline) == _bodies(run / "CMA-ES")
    assert not (tmp_path / "exdata").exists()


@pytest.mark.slow
def test_a_killed_suite_resumes_without_duplicates(tmp_path, monkeypatch):
    """SIGKILL part-way, then the same command: every problem once, with the numbers of an
    uninterrupted run; cocopp reads the result."""
    out = tmp_path / "exdata"

    def command(folder: Path) -> list[str]:
        argv = [sys.executable, "-m", "fofly.cli", "bench", "--suite", "bbob", "-a", "foa"]
        argv += ["--functions", "1", "2", "3", "--instances", "1", "2", "3", "--dims", "2", "5"]
        return [*argv, "--budget-multiplier", "400", "--workers", "1", "-q", "-o", str(folder)]

    proc = subprocess.Popen(command(out), cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("FOA/*/fofly-run.json"))) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        proc.kill()
        proc.wait()
    done = len(list(out.glob("FOA/*/fofly-run.json")))
    assert 2 <= done < 18  # killed part-way
    monkeypatch.chdir(tmp_path)
    assert main(command(out)[3:]) == 0  # the same command, rerun (in this process)
    records = coco.read_info(out / "FOA")
    keys = [(r.function, r.dim, r.instance) for r in records]
    assert keys == [(f, d, i) for f in (1, 2, 3) for d in (2, 5) for i in (1, 2, 3)]
    assert sorted(p.name for p in (out / "FOA").iterdir()) == sorted(
        coco.problem_folder(*k) for k in keys
    )  # no partial folders, no duplicates
    (folder,) = coco.run_suite(
        ["foa"], tmp_path / "fresh", functions=[1, 2, 3], instances=[1, 2, 3], dims=[2, 5],
        budget_multiplier=400, quiet=True, workers=1,
    )  # fmt: skip
    uninterrupted = _bodies(folder)
    assert uninterrupted and _bodies(out / "FOA") == uninterrupted
    probe = "import cocopp, sys; d = cocopp.load(sys.argv[1]); print(sum(x.nbRuns() for x in d))"
    got = subprocess.run(
        [sys.executable, "-c", probe, str(out / "FOA")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert got.returncode == 0, got.stderr[-2000:]
    assert got.stdout.split()[-1] == "18"


def test_an_algorithm_that_stops_early_is_restarted_until_the_budget_is_spent():
    from fofly.envs.bbob import BBOBProblem

    p = BBOBProblem(1, 1, 2)
    seed = coco.problem_seed(0, 1, 2, 1)
    run = coco.run_problem("cma-es", p, 5000, seed=seed)
    assert run.restarts >= 1 and 5000 <= run.evaluations == p.nfev < 5000 + 6
    # the first run is the unrestarted run's: its evaluations are the first ones recorded
    alone = BBOBProblem(1, 1, 2)
    coco.run_problem("cma-es", alone, 24, seed=seed)
    assert coco.restart_seed(seed, 1).spawn_key == (1, 2, 1, 1)
    again = BBOBProblem(1, 1, 2)
    assert coco.run_problem("cma-es", again, 5000, seed=seed) == run  # same seed, same run


def test_restarts_are_recorded_beside_cocos_data(run):
    for path in (run / "CMA-ES").glob("*/fofly-run.json"):
        rec = json.loads(path.read_text())
        assert path.parent.name == coco.problem_folder(rec["function"], rec["dim"], rec["instance"])
        assert rec["budget"] == 12 * rec["dim"] <= rec["evaluations"]
        assert rec["restarts"] >= 0 and rec["algorithm"] == "CMA-ES"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["-a", "foa", "-p", "Sphere"], "--suite runs the suite's problems"),
        ([], "give --algorithms for --suite"),
        (["-a", "foa", "--functions", "25"], "function must be a BBOB function 1 .. 24"),
        (["-a", "foa", "--dims", "7"], "dims must be among COCO's (2, 3, 5, 10, 20, 40)"),
        (["-a", "foa", "--budget-multiplier", "0"], "expected a positive finite number"),
        (["-a", "nope"], "unknown algorithm 'nope'"),
        (["-a", "foa", "--runs", "3"], "--runs does not apply to --suite"),
        (["-a", "foa", "--max-iter", "5", "--bands"], "--max-iter, --bands do not apply"),
        (["-a", "foa", "--report", "r"], "--report does not apply to --suite"),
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


@pytest.mark.slow
def test_the_suite_runs_on_a_dask_cluster_with_the_same_numbers(run, tmp_path):
    import distributed

    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        (folder,) = coco.run_suite(
            ["cma-es"], tmp_path / "out", functions=[1, 8, 15], instances=[1, 2], dims=[2, 5],
            budget_multiplier=12, quiet=True, executor="dask", scheduler=cluster.scheduler_address,
        )  # fmt: skip
    assert _bodies(folder) == _bodies(run / "CMA-ES")


def test_a_full_disk_is_an_error_and_leaves_no_partial_problem(tmp_path):
    """A 4 kB file-size limit (a full disk): exit 2 naming the folder, no problem folder cut
    short (a problem folder that exists is whole), and the same command then completes."""
    out = tmp_path / "exdata"
    code = (
        "import resource, signal, sys\n"
        "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n"
        "from fofly.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    argv = ["bench", "--suite", "bbob", "-a", "foa", "--functions", "1", "--instances", "1", "2"]
    argv += ["--dims", "2", "--budget-multiplier", "20000", "--in-process", "-q", "-o", str(out)]
    proc = subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=tmp_path,
        timeout=300,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "is the disk full?" in proc.stderr or "File too large" in proc.stderr
    for folder in (out / "FOA").glob("f*"):  # whatever was kept is complete
        assert (folder / coco.RUN_FILE).is_file()
    assert not list((out / "FOA").glob(".partial-*"))
    assert main([*argv]) == 0
    assert [r.instance for r in coco.read_info(out / "FOA")] == [1, 2]


def test_a_read_only_working_directory_is_not_written(tmp_path):
    """COCO writes under ./exdata; fofly runs it in private folders, so a working directory
    where nothing can be created (/proc: not even by root) does not matter."""
    out = tmp_path / "exdata"
    argv = [sys.executable, "-m", "fofly.cli", "bench", "--suite", "bbob", "-a", "foa"]
    argv += ["--functions", "1", "--instances", "1", "--dims", "2", "--budget-multiplier", "20"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parents[2])])}
    proc = subprocess.run(
        [*argv, "--workers", "1", "-q", "-o", str(out)], cwd="/proc", env=env,
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert [r.instance for r in coco.read_info(out / "FOA")] == [1]
