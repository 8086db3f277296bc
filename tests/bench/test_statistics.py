"""Report statistics on a fixed results file: rank-sum + Holm, W/T/L, Friedman ranks,
ECDF and ERT, the IOHprofiler export, and the report rows of problems."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats as sps

from fofly.bench import AlgorithmSpec, RunRecord, display_name, read_results
from fofly.bench.anytime import (
    curve_evaluations,
    ecdf,
    ert,
    erts,
    hitting_evaluations,
    log_targets,
)
from fofly.bench.compare import (
    RANKS_COLUMNS,
    TESTS_COLUMNS,
    friedman,
    holm,
    ranksum,
)
from fofly.bench.ioh import write_ioh
from fofly.bench.report import build_sections, write_report
from fofly.envs.base import Problem
from fofly.errors import ArgumentValueError

DATA = Path(__file__).parent / "data" / "ranksum_results.jsonl"
FOA, SFOA, DE = AlgorithmSpec("foa"), AlgorithmSpec("sfoa"), AlgorithmSpec("scipy-de")
DE_LABEL = display_name("scipy-de")
ORDER = ["foa", "sfoa", "scipy-de"]
#: The final values the fixture holds (5 runs each, D = 2, population 10, 2 iterations).
FINALS = {
    "Sphere": {
        "foa": [1, 2, 3, 4, 5],
        "sfoa": [6, 7, 8, 9, 10],
        "scipy-de": [0.1, 0.2, 0.3, 0.4, 0.5],
    },
    "Rastrigin": {
        "foa": [1, 2, 3, 4, 5],
        "sfoa": [10, 11, 12, 13, 14],
        "scipy-de": [0.5, 1.5, 2.5, 3.5, 4.5],
    },
    "Rosenbrock": {
        "foa": [2, 4, 6, 8, 10],
        "sfoa": [20, 30, 40, 50, 60],
        "scipy-de": [0.01, 0.02, 0.03, 0.04, 0.05],
    },
}


@pytest.fixture(scope="module")
def records():
    return read_results(DATA)


@pytest.fixture(scope="module")
def section(records):
    (sec,) = build_sections(records, order=ORDER, statistics=True)
    return sec


def test_the_fixture_holds_the_values_the_tests_reason_about(records):
    got: dict[str, dict[str, list[float]]] = {}
    for r in sorted(records, key=lambda r: r.seed):
        name = r.problem["id"].split("/")[1].split("-")[0]
        got.setdefault(name, {}).setdefault(r.algorithm, []).append(r.best_f)
    assert got == {k: {a: [float(v) for v in vs] for a, vs in d.items()} for k, d in FINALS.items()}


def test_ranksum_by_hand_and_as_scipy_computes_it():
    # fully separated samples of 5: U = 0, exact two-sided p = 2 / C(10, 5)
    t = ranksum([6, 7, 8, 9, 10], [1, 2, 3, 4, 5])
    assert (t.statistic, t.lower) == (25.0, False)
    assert t.p == pytest.approx(2 / math.comb(10, 5), rel=1e-12)
    t = ranksum([0.1, 0.2, 0.3, 0.4, 0.5], [1, 2, 3, 4, 5])
    assert (t.statistic, t.lower) == (0.0, True)
    # interleaved: U = 0 + 1 + 2 + 3 + 4 = 10 pairs where the first sample is larger
    t = ranksum([0.5, 1.5, 2.5, 3.5, 4.5], [1, 2, 3, 4, 5])
    want = sps.mannwhitneyu([0.5, 1.5, 2.5, 3.5, 4.5], [1, 2, 3, 4, 5], alternative="two-sided")
    assert t.statistic == 10.0 and t.lower
    assert t.p == float(want.pvalue) and t.p == pytest.approx(0.690476, abs=1e-6)
    # ties (normal approximation with the tie correction), and no order at all
    tied = ranksum([0, 0, 1, 2], [0, 1, 1, 3])
    want = sps.mannwhitneyu([0, 0, 1, 2], [0, 1, 1, 3], alternative="two-sided")
    assert (tied.statistic, tied.p) == (float(want.statistic), float(want.pvalue))
    assert ranksum([0.0, 0.0], [0.0, 0.0, 0.0]).p == 1.0


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04 -> 3 * 0.01, max(0.03, 2 * 0.03), max(0.06, 1 * 0.04)
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06], rel=1e-12)
    assert holm([0.5, 0.001]) == pytest.approx([0.5, 0.002], rel=1e-12)
    assert holm([0.6, 0.7]).tolist() == [1.0, 1.0]  # capped at 1
    assert holm([]).size == 0


def test_marks_holm_corrected_over_the_problems(section):
    c = section.comparison
    assert c.reference == FOA and c.alpha == 0.05
    exps = {e.problem.meta.name: e for e in section.stats}
    sep = 2 / math.comb(10, 5)
    inter = float(sps.mannwhitneyu([0.5, 1.5, 2.5, 3.5, 4.5], [1, 2, 3, 4, 5]).pvalue)
    # scipy-de: separated on Sphere and Rosenbrock, interleaved on Rastrigin
    de = {k: c.tests[exps[k]][DE] for k in FINALS}
    assert de["Sphere"].p == pytest.approx(sep) and de["Rastrigin"].p == inter
    assert de["Sphere"].p_holm == pytest.approx(3 * sep)  # the smallest times 3
    assert de["Rosenbrock"].p_holm == pytest.approx(3 * sep)  # max(3 sep, 2 sep)
    assert de["Rastrigin"].p_holm == pytest.approx(inter)  # max(3 sep, inter)
    assert [de[k].mark for k in FINALS] == ["+", "≈", "+"]
    assert [c.tests[exps[k]][SFOA].mark for k in FINALS] == ["−", "−", "−"]
    assert c.wtl(DE) == (2, 1, 0) and c.wtl(SFOA) == (0, 0, 3) and c.wtl(FOA) is None
    assert FOA not in c.tests[exps["Sphere"]]


def test_holm_turns_a_raw_significance_into_a_tie(records):
    # at alpha = 0.02 the raw p 0.0079 is significant, Holm's 3 x 0.0079 = 0.024 is not
    (sec,) = build_sections(records, order=ORDER, statistics=True, alpha=0.02)
    assert 2 / math.comb(10, 5) < 0.02 < 3 * 2 / math.comb(10, 5)
    assert {t.mark for m in sec.comparison.tests.values() for t in m.values()} == {"≈"}


def test_friedman_ranks_by_hand_the_dominated_algorithm_is_worst(section):
    fr = section.comparison.friedman
    assert fr.ranks == {FOA: 2.0, SFOA: 3.0, DE: 1.0} and fr.problems == 3
    assert max(fr.ranks, key=fr.ranks.get) == SFOA
    # chi2 = 12 / (n k (k + 1)) * sum R_j^2 - 3 n (k + 1), n = 3 problems, k = 3, R = 6, 9, 3
    assert fr.statistic == pytest.approx(12 / 36 * (36 + 81 + 9) - 36)  # 6.0
    assert fr.p == pytest.approx(math.exp(-3.0), rel=1e-12)  # chi2(2) survival at 6
    two = friedman({e: {a: v for a, v in m.items() if a != SFOA} for e, m in _means(section)})
    assert two.p is None and two.ranks == {FOA: 2.0, DE: 1.0}  # n/a with 2 algorithms


def _means(section):
    return [(e, {a: s.mean for a, s in m.items()}) for e, m in section.stats.items()]


def test_marks_and_summary_rows_in_the_table(section):
    (t,) = section.tables
    assert t.header == ["Function", "", *map(display_name, ORDER)]
    mean_sphere = t.rows[1]
    assert mean_sphere[1] == "Mean" and mean_sphere[2:] == ["3", "8 −", "0.3 +"]
    # the registry's order: Sphere (f1), Rosenbrock (f2), Rastrigin
    assert [t.rows[i][0] for i in (0, 5, 10)] == ["Sphere", "Rosenbrock", "Rastrigin"]
    assert t.rows[6][2:] == ["6", "40 −", "0.03 +"]
    assert t.rows[11][2:] == ["3", "12 −", "2.5 ≈"]
    assert t.rows[-2] == ["", "W/T/L", "ref.", "0/0/3", "2/1/0"]
    assert t.rows[-1] == ["", "Friedman rank", "2.00", "3.00", "1.00"]
    assert "Holm-corrected over the 3 problems" in t.caption
    assert f"Friedman test p = {math.exp(-3):.3g}" in t.caption
    # without statistics (REPRODUCTION.md's tables): no marks, no extra rows
    (plain,) = build_sections(read_results(DATA), order=ORDER)[0].tables
    assert plain.rows[1][2:] == ["3", "8", "0.3"] and len(plain.rows) == 15


def test_compare_to_another_algorithm_and_a_bad_one(records, tmp_path):
    (sec,) = build_sections(records, order=ORDER, statistics=True, compare_to="scipy-de")
    c = sec.comparison
    assert c.reference == DE and c.wtl(FOA) == (0, 1, 2) and c.wtl(SFOA) == (0, 0, 3)
    assert sec.tables[0].rows[-2][2:] == ["0/1/2", "0/0/3", "ref."]
    with pytest.raises(ArgumentValueError, match="compare_to 'cma-es' has no runs"):
        write_report(records, tmp_path, compare_to="cma-es", figures=False)
    with pytest.raises(ArgumentValueError, match="alpha"):
        build_sections(records, statistics=True, alpha=1.5)


def test_the_csvs_hold_the_same_numbers(records, tmp_path):
    written = write_report(records, tmp_path, order=ORDER, figures=False)
    names = sorted(p.name for p in written)
    slug = "functions_d2_m10_t2"
    assert names == sorted(
        ["report.md", f"{slug}.csv", f"{slug}_tests.csv", f"{slug}_ranks.csv", f"{slug}_ert.csv"]
    )
    tests = list(csv.DictReader(io.StringIO((tmp_path / f"{slug}_tests.csv").read_text())))
    assert tuple(tests[0]) == TESTS_COLUMNS and len(tests) == 6  # 3 problems x 2 algorithms
    row = next(r for r in tests if r["problem"] == "Rastrigin" and r["algorithm"] == DE_LABEL)
    assert row["reference"] == display_name("foa") and (row["n"], row["n_ref"]) == ("5", "5")
    want = sps.mannwhitneyu([0.5, 1.5, 2.5, 3.5, 4.5], [1, 2, 3, 4, 5])
    assert float(row["U"]) == 10.0 and float(row["p"]) == float(want.pvalue)
    assert row["mark"] == "≈" and float(row["alpha"]) == 0.05
    ranks = list(csv.DictReader(io.StringIO((tmp_path / f"{slug}_ranks.csv").read_text())))
    assert tuple(ranks[0]) == RANKS_COLUMNS
    by = {r["algorithm"]: r for r in ranks}
    assert (by["FOA"]["wins"], by["FOA"]["friedman_rank"]) == ("", "2.0")
    assert [by[DE_LABEL][k] for k in ("wins", "ties", "losses", "friedman_rank")] == [
        "2",
        "1",
        "0",
        "1.0",
    ]
    assert float(by["SFOA"]["friedman_p"]) == pytest.approx(math.exp(-3.0))
    md = (tmp_path / "report.md").read_text()
    assert "| 8 −" in md and "W/T/L" in md and "### ERT: Benchmark functions" in md


def _run(curve, nfev, seed=0, optimum=0.0):
    curve = np.asarray(curve, dtype=float)
    return RunRecord(
        algorithm="foa",
        problem={"id": "fofly/Sphere-v0", "kwargs": {"dim": 2}},
        pop_size=10,
        max_iter=len(curve) - 1,
        seed=seed,
        best_f=float(curve[-1]),
        best_x=[0.0, 0.0],
        nfev=nfev,
        nit=len(curve) - 1,
        curve=curve,
        optimum=optimum,
    )


def test_evaluations_per_curve_point():
    assert curve_evaluations(_run([3, 2, 1], 30)).tolist() == [10, 20, 30]
    assert curve_evaluations(_run([3, 2, 1, 1], 301)).tolist() == [75, 150, 225, 301]


def test_ecdf_and_ert_by_hand():
    a = _run([100.0, 1.0, 1e-3], 30)  # at 10, 20, 30 evaluations
    b = _run([5.0, 5.0, 5.0], 30, seed=1)
    targets = [10.0, 1e-2, 1e-4]
    hits = hitting_evaluations([a, b], targets)
    assert hits.tolist() == [[20, 30, math.inf], [10, math.inf, math.inf]]
    budgets, share = ecdf([a, b], targets)
    assert budgets.tolist() == [10, 20, 30] and share.tolist() == [1 / 6, 2 / 6, 3 / 6]
    assert ecdf([a], targets)[1].tolist() == [1 / 3, 2 / 3]
    # against f* = 0.5: b's gap is 4.5
    shifted = _run([5.0, 5.0, 5.0], 30, optimum=0.5)
    assert hitting_evaluations([shifted], [4.5, 4.4]).tolist() == [[10, math.inf]]
    e = ert([a, b], 1e-2)  # a: 30 until it reached 1e-2; b never: all its 30
    assert (e.value, e.successes, e.runs, e.evaluations) == (60.0, 1, 2, 60.0)
    assert ert([a, b], 10.0).value == 15.0  # (20 + 10) / 2
    assert ert([a, b], 1e-4).value == math.inf
    assert erts([a, b], targets) == [ert([a, b], x) for x in targets]  # one pass, the same
    with pytest.raises(ValueError, match="at least one run"):
        erts([], targets)
    t = log_targets()
    assert t.size == 51 and t[0] == 1e2 and t[-1] == pytest.approx(1e-8)
    assert t[5] == pytest.approx(10.0)  # 5 per decade


def test_ert_table_and_ecdf_figure(records, tmp_path):
    written = write_report(records, tmp_path, order=ORDER, ert_targets=(5.0, 1.0))
    assert (tmp_path / "functions_d2_m10_t2_ecdf.png").read_bytes()[:4] == b"\x89PNG"
    assert tmp_path / "functions_d2_m10_t2_ecdf.png" in written
    rows = list(csv.reader(io.StringIO((tmp_path / "functions_d2_m10_t2_ert.csv").read_text())))
    assert rows[0][:6] == ["problem", "label", "target", "FOA ERT", "FOA successes", "FOA runs"]
    # Sphere, FOA, Δf = 5: curves 1000, 10 f, f with f = 1..5 -> each reaches 5 at its last
    # point (30 evaluations) only, all 5 runs: ERT 30; Δf = 1: only f = 1 reaches it
    # (at 30), the others spend 30 each -> 150 / 1
    sphere = [r for r in rows[1:] if r[0] == "Sphere"]
    assert sphere[0][2:6] == ["5.0", "30.0", "5", "5"]
    assert sphere[1][2:6] == ["1.0", "150.0", "1", "5"]
    md = (tmp_path / "report.md").read_text()
    assert "30 (5/5)" in md and "150 (1/5)" in md
    assert "![ECDF: Benchmark functions](functions_d2_m10_t2_ecdf.png)" in md


def _read_ioh(folder: Path) -> dict:
    """A reader of IOHprofiler's documented layout (JSON meta-data + .dat run blocks)."""
    out = {}
    for meta_path in sorted(folder.glob("IOHprofiler_f*_*.json")):
        meta = json.loads(meta_path.read_text())
        for sc in meta["scenarios"]:
            lines = (folder / sc["path"]).read_text().splitlines()
            runs, cur = [], None
            for ln in lines:
                if ln == "evaluations raw_y":
                    cur = []
                    runs.append(cur)
                else:
                    e, y = ln.split(" ")
                    cur.append((int(e), float(y)))
            assert len(runs) == len(sc["runs"])
            out[(meta["function_id"], meta["function_name"], sc["dimension"])] = (meta, sc, runs)
    return out


def test_ioh_export_reads_back(records, tmp_path):
    written = write_ioh(records, tmp_path)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == sorted(
        f"{a}/IOHprofiler_f{i}_{n}.json"
        for a in ("FOA", "SFOA", "scipy-DE")
        for i, n in ((1, "Sphere"), (2, "Rosenbrock"), (3, "Rastrigin"))
    )
    assert (tmp_path / "FOA" / "data_f1_Sphere" / "IOHprofiler_f1_DIM2.dat").is_file()
    got = _read_ioh(tmp_path / "FOA")
    meta, sc, runs = got[(1, "Sphere", 2)]
    assert meta["algorithm"]["name"] == "FOA" and meta["maximization"] is False
    assert meta["attributes"] == ["evaluations", "raw_y"] and meta["suite"] == "fofly"
    assert "pop_size=10" in meta["algorithm"]["info"]
    assert [r["evals"] for r in sc["runs"]] == [30] * 5
    assert [r["best"]["y"] for r in sc["runs"]] == [1.0, 2.0, 3.0, 4.0, 5.0]
    # run 0: curve 1000, 10, 1 at 10, 20, 30 evaluations: every point an improvement
    assert runs[0] == [(10, 1000.0), (20, 10.0), (30, 1.0)]
    for block, info in zip(runs, sc["runs"], strict=True):
        evals = [e for e, _ in block]
        assert evals == sorted(evals) and block[-1] == (30, info["best"]["y"])
    # a flat tail is written once, with the run's last evaluation
    flat = write_ioh([_run([5.0, 2.0, 2.0, 2.0], 40)], tmp_path / "flat")
    (_, _, (block,)) = _read_ioh(flat[0].parent).popitem()[1]
    assert block == [(10, 5.0), (20, 2.0), (40, 2.0)]


#: Written by IOHexperimenter 0.4.2 (``pip install ioh``): its ``ioh.logger.Analyzer`` on
#: BBOB f1 (D = 2, instance 1), 2 runs of 5 random evaluations, algorithm "rs".
IOH_REFERENCE = Path(__file__).parent / "data" / "ioh_reference"


def _keys(meta: dict) -> tuple:
    sc = meta["scenarios"][0]
    run = sc["runs"][0]
    return (sorted(meta), sorted(sc), sorted(run), sorted(run["best"]), sorted(meta["algorithm"]))


def test_ioh_export_has_the_layout_iohexperimenter_writes(records, tmp_path):
    ref = _read_ioh(IOH_REFERENCE)
    (ref_meta, ref_sc, ref_runs) = ref[(1, "Sphere", 2)]
    assert len(ref_runs) == 2 and ref_runs[1][-1][0] == ref_sc["runs"][1]["evals"] == 5
    write_ioh(records, tmp_path)
    (meta, sc, _) = _read_ioh(tmp_path / "FOA")[(1, "Sphere", 2)]
    assert _keys(meta) == _keys(ref_meta)
    assert (meta["attributes"], meta["maximization"]) == (ref_meta["attributes"], False)
    assert sc["path"] == ref_sc["path"] == "data_f1_Sphere/IOHprofiler_f1_DIM2.dat"
    header = (tmp_path / "FOA" / sc["path"]).read_text().splitlines()[0]
    assert header == (IOH_REFERENCE / ref_sc["path"]).read_text().splitlines()[0]


def test_ioh_export_from_the_cli(tmp_path):
    from fofly.cli import main

    assert main(["report", str(DATA), "--ioh", str(tmp_path / "ioh")]) == 0
    assert len(list((tmp_path / "ioh").glob("*/IOHprofiler_f*.json"))) == 9
    assert not (tmp_path / "report").exists()


def test_cli_compare_to_and_alpha(tmp_path, capsys):
    from fofly.cli import main

    out = tmp_path / "r"
    argv = ["report", str(DATA), "--no-figures"]
    assert main([*argv, "-o", str(out), "--compare-to", "scipy-de", "--alpha", "0.01"]) == 0
    text = (out / "functions_d2_m10_t2_ranks.csv").read_text()
    ranks = {r["algorithm"]: r for r in csv.DictReader(io.StringIO(text))}
    assert {r["reference"] for r in ranks.values()} == {DE_LABEL}
    assert ranks[DE_LABEL]["wins"] == "" and ranks["FOA"]["losses"] != ""
    assert "alpha = 0.01" in (out / "report.md").read_text()
    plain = tmp_path / "plain"
    assert main([*argv, "-o", str(plain), "--no-statistics"]) == 0
    assert sorted(p.name for p in plain.iterdir()) == ["functions_d2_m10_t2.csv", "report.md"]
    assert "W/T/L" not in (plain / "report.md").read_text()
    with pytest.raises(SystemExit):
        main([*argv, "--alpha", "1"])
    assert "expected a level in (0, 1)" in capsys.readouterr().err


class Levy(Problem):
    """A problem that states no report rows (kind "custom")."""

    def __init__(self, dim: int = 3) -> None:
        super().__init__(-np.ones(dim), np.ones(dim), optimum=0.0, name="Levy")

    def fitness(self, X):
        return np.sum(np.asarray(X) ** 2, axis=-1)


@pytest.fixture
def levy():
    gym.register(id="statstest/Levy-v0", entry_point=Levy, disable_env_checker=True)
    try:
        yield "statstest/Levy-v0"
    finally:
        del gym.registry["statstest/Levy-v0"]


def test_a_generic_problem_is_labelled_x1_to_xd(levy):
    recs = [
        RunRecord(
            algorithm=a,
            problem={"id": levy, "kwargs": {}},
            pop_size=4,
            max_iter=1,
            seed=s,
            best_f=f,
            best_x=[0.5, -0.25, f],
            nfev=8,
            nit=1,
            curve=np.array([1.0, f]),
            optimum=0.0,
        )
        for a, fs in (("foa", [0.3, 0.4]), ("sfoa", [0.1, 0.2]))
        for s, f in enumerate(fs)
    ]
    sections = build_sections(recs, order=["foa", "sfoa"], statistics=True)
    (sec,) = sections
    fitness, solutions = sec.tables
    assert [t.slug.rsplit("_", 1)[-1] for t in sec.tables][1] == "solutions"
    assert [row[0] for row in solutions.rows] == ["x1", "x2", "x3", "fitness"]
    assert solutions.rows[2][1:] == ["0.3", "0.1"] and solutions.rows[3][2] == "0.1 (seed 0)"
    assert (
        solutions.caption == "The solution of each algorithm's best run (its seed in the last row)."
    )
    text = "\n".join(t.markdown() for t in sec.tables)
    assert "θ" not in text and "rad" not in text and "Pose" not in text
    assert fitness.rows[2][0] == "Mean" and fitness.rows[2][2].endswith("≈")  # 2 runs: p = 0.33
    assert Problem.from_function(lambda X: X.sum(-1), [(0, 3)] * 2).report_rows([1.0, 2.0]) == [
        (
            "solutions",
            "Best solutions",
            "The solution of each algorithm's best run",
            [("x1", "x1", 1.0), ("x2", "x2", 2.0)],
        )
    ]


def test_the_ik_problem_states_joints_and_pose_errors():
    import fofly
    from fofly.data.shi2020 import TABLE5

    p = fofly.make("fofly/YuMiIK-v0")
    q = np.array(TABLE5["HMFOA"])
    sol, err = p.report_rows(q)
    assert sol[0] == "solutions" and [r[1] for r in sol[3]][:2] == ["θ1 (rad)", "θ2 (rad)"]
    assert [r[2] for r in sol[3]] == q.tolist()
    assert err[0] == "pose_errors" and [r[0] for r in err[3]][-2:] == ["position", "orientation"]
    pos, ang = p.pose_errors(q)
    got = {k: v for k, _, v in err[3]}
    assert (got["position"], got["orientation"]) == (float(pos), float(ang))
    entries = np.asarray(p.pose_error_entries(q)).tolist()
    assert [v for _, _, v in err[3][:12]] == entries


def test_the_report_module_knows_no_inverse_kinematics():
    import fofly.bench.report as report

    text = Path(report.__file__).read_text(encoding="utf-8").lower()
    for word in ("θ", "theta", "pose", "joint", "radian", "(rad)", "kinematics"):
        assert word not in text, word
