"""fofly.bench statistics, tables and figures, checked against values computed by hand."""

from __future__ import annotations

import math
import random
import warnings

import numpy as np
import pytest

from fofly import paper
from fofly.bench import RunRecord
from fofly.bench.plots import plot_convergence
from fofly.bench.report import build_sections, fmt, write_report
from fofly.bench.stats import group_records, mean_curve, summarize


def _rec(best_f, seed, algorithm="foa", problem="fofly/Sphere-v0", curve=None, **kw):
    kwargs = kw.pop("kwargs", {"dim": 30})
    curve = np.array([10.0, best_f] if curve is None else curve, dtype=float)
    return RunRecord(
        algorithm=algorithm,
        problem={"id": problem, "kwargs": kwargs},
        pop_size=kw.pop("pop_size", 60),
        max_iter=kw.pop("max_iter", 1),
        seed=seed,
        best_f=float(best_f),
        best_x=[0.0, 0.0],
        nfev=120,
        nit=1,
        curve=curve,
        hyper=kw.pop("hyper", {}),
        optimum=kw.pop("optimum", 0.0),
    )


def test_statistics_by_hand():
    runs = [_rec(f, s) for s, f in enumerate([3.0, 1.0, 2.0, 6.0])]
    s = summarize(runs, threshold=1.5)
    assert (s.n, s.best, s.mean, s.worst) == (4, 1.0, 3.0, 6.0)
    # deviations from the mean 3: 0, -2, -1, 3 -> squares sum to 14; sample std: / (4 - 1)
    assert s.std == pytest.approx(math.sqrt(14 / 3), rel=1e-15)
    assert s.sr == 25.0  # only 1.0 <= 1.5
    assert summarize(runs, threshold=2.0).sr == 50.0  # <=: 2.0 counts
    assert summarize(runs, threshold=0.5).sr == 0.0
    shifted = [_rec(f, s, optimum=0.5) for s, f in enumerate([3.0, 1.0, 2.0, 6.0])]
    assert summarize(shifted, threshold=1.5).sr == 50.0  # f - f* = 2.5, 0.5, 1.5, 5.5
    assert s.best_run.seed == 1
    assert summarize([_rec(7.0, 0)]).std == 0.0


def test_mean_curve_holds_short_curves_at_their_end():
    runs = [_rec(1.0, 0, curve=[4.0, 2.0, 1.0]), _rec(3.0, 1, curve=[6.0, 3.0])]
    assert mean_curve(runs).tolist() == [5.0, 2.5, 2.0]


def test_summarize_refuses_mixed_groups():
    with pytest.raises(ValueError, match="one algorithm in one experiment"):
        summarize([_rec(1.0, 0), _rec(1.0, 1, algorithm="hmfoa")])
    with pytest.raises(ValueError, match="no runs"):
        summarize([])


def test_grouping_separates_settings_and_hyper_parameters():
    recs = [
        _rec(1.0, 0),
        _rec(2.0, 1),
        _rec(1.0, 0, pop_size=30),
        _rec(1.0, 0, hyper={"bound": "clip"}),
        _rec(1.0, 0, kwargs={"dim": 10}),
    ]
    groups = group_records(recs)
    assert len(groups) == 3
    sizes = sorted(len(runs) for algos in groups.values() for runs in algos.values())
    assert sizes == [1, 1, 1, 2]


def test_fmt():
    assert fmt(0.0) == "0"
    assert fmt(None) == "—" and fmt(float("nan")) == "—"
    assert fmt(28.693051) == "28.69"
    assert fmt(3.466251e-40) == "3.466e-40"
    assert fmt(-469.35429781) == "-469.4"
    assert fmt(12345.0) == "1.234e+04"


def _table3_records():
    recs = []
    for s, f in enumerate([4e-4, 5e-4, 6e-4]):
        recs.append(_rec(f, s, curve=[1.0, 0.5, f]))
        recs.append(_rec(0.0, s, algorithm="hmfoa", curve=[1.0, 1e-200, 0.0]))
        recs.append(_rec(2 * f, s, algorithm="scipy-de", curve=[1.0, 0.7, 2 * f]))
        recs.append(_rec(f + 1.0, s, problem="fofly/ShiftedSphere-v0", curve=[1.0, 1.0, f + 1]))
    for s, f in enumerate([28.0, 29.0]):
        recs.append(_rec(f, s, problem="fofly/Rosenbrock-v0", curve=[90.0, 50.0, f]))
    return recs


def test_table3_layout_with_the_papers_values_beside():
    sections = build_sections(_table3_records(), threshold=1e-9)
    assert [s.title for s in sections] == ["Benchmark functions", "Shifted functions"]
    (t,) = sections[0].tables
    assert t.header == ["Function", "", "FOA", "HMFOA", "scipy-DE"]
    f1 = paper.TABLE3["f1"]
    # by hand: FOA runs 4e-4, 5e-4, 6e-4 -> mean 5e-4, sample std 1e-4
    assert t.rows[0][:3] == ["f1", "Best", f"4.000e-04 ({fmt(f1['FOA']['Best'])})"]
    assert t.rows[1][2] == f"5.000e-04 ({fmt(f1['FOA']['Mean'])})"
    assert t.rows[3][2] == f"1.000e-04 ({fmt(f1['FOA']['Std'])})"
    assert t.rows[1][3] == "0 (0)"  # HMFOA: measured 0, the paper's 0
    assert t.rows[1][4] == "0.001"  # scipy-DE: no paper value
    assert t.rows[4][2:] == ["0%", "100%", "0%"]  # SR at 1e-9: only HMFOA's exact 0
    assert t.rows[5][:3] == ["f2", "Best", f"28 ({fmt(paper.TABLE3['f2']['FOA']['Best'])})"]
    csv = t.csv().splitlines()
    assert csv[0].startswith("problem,paper_key,stat,FOA,FOA (paper),HMFOA,HMFOA (paper)")
    mean = csv[2].split(",")
    assert mean[:3] == ["Sphere", "f1", "Mean"]
    assert float(mean[3]) == np.mean([4e-4, 5e-4, 6e-4])
    assert float(mean[4]) == f1["FOA"]["Mean"]
    assert float(mean[7]) == 0.001 and mean[8] == ""  # scipy-DE: no paper value


def test_shifted_table_shows_the_unshifted_value_beside():
    sections = build_sections(_table3_records())
    (t,) = sections[1].tables
    assert t.header == ["Function", "", "FOA"]
    assert t.rows[0][:2] == ["Sphere shifted", "Best"]
    # shifted runs 1.0004, 1.0005, 1.0006 beside the unshifted 4e-4, 5e-4, 6e-4
    assert t.rows[0][2] == "1 [4.000e-04]"
    assert t.rows[1][2] == "1 [5.000e-04]"
    assert t.rows[2][2] == "1.001 [6.000e-04]"


def test_report_files_do_not_depend_on_record_order(tmp_path):
    recs = _table3_records()
    a, b = tmp_path / "a", tmp_path / "b"
    write_report(recs, a)
    random.Random(3).shuffle(recs)
    write_report(recs, b)
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    assert names == sorted(
        ["report.md"]
        + [f"{k}_d30_m60_t1.{e}" for k in ("functions", "shifted") for e in ("csv", "png")]
    )
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    md = (a / "report.md").read_text()
    assert "| f1 | Best | 4.000e-04 (1.412e-04) |" in md
    assert "![convergence: Benchmark functions](functions_d30_m60_t1.png)" in md


def test_threshold_must_be_a_number(tmp_path):
    with pytest.raises(ValueError, match="SR threshold must be a number, got 'abc'"):
        write_report(_table3_records(), tmp_path, threshold="abc")
    with pytest.raises(ValueError, match="got nan"):
        build_sections(_table3_records(), threshold=float("nan"))


def test_plot_of_exact_zeros_draws_them_at_the_floor(tmp_path):
    sections = build_sections(_table3_records())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no log10(0) warning
        p = plot_convergence(sections[0].panels, tmp_path / "f.png", floor=1e-300)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="floor must be a positive finite number"):
        plot_convergence(sections[0].panels, tmp_path / "g.png", floor=0.0)
    with pytest.raises(ValueError, match="nothing to plot"):
        plot_convergence([], tmp_path / "h.png")


def test_verdicts_by_hand():
    from fofly.paper.reproduction import verdict

    assert verdict(4.8e-4, 4.6e-4) == ("✓", "×1")
    assert verdict(2.0, 0.25) == ("✓", "×8")
    assert verdict(28.0, 0.0) == ("✗", "28 vs 0")
    assert verdict(0.0, 3e-13) == ("≈0", "0 vs 3.000e-13")
    assert verdict(1e-20, 1e-13) == ("≈0", "1.000e-20 vs 1.000e-13")
    assert verdict(1e-10, 2e-3) == ("✗", "×5e-08")
    assert verdict(1.0, None) == ("", "")


def test_reproduction_document(tmp_path):
    from fofly.paper.reproduction import write_reproduction

    recs = []
    for s in range(2):  # FOA on f1 at the paper's settings: mean 4.6e-4 (paper 4.62e-4)
        recs.append(_rec(4.6e-4, s, max_iter=1000, curve=np.linspace(1.0, 4.6e-4, 1001)))
        recs.append(_rec(28.0, s, algorithm="hmfoa", problem="fofly/Rosenbrock-v0", max_iter=1000))
        recs.append(_rec(5.0, s, algorithm="foa", problem="fofly/ShiftedSphere-v0", max_iter=1000))
    path = tmp_path / "REPRODUCTION.md"
    written = write_reproduction(recs, path, threshold=1e-9)
    assert written[0] == path
    assert [p.relative_to(tmp_path).as_posix() for p in written[1:]] == [
        "docs/figures/functions_d30_m60_t1000.png",
        "docs/figures/shifted_d30_m60_t1000.png",
    ]
    text = path.read_text()
    assert "| f1 Sphere | ✓ ×0.99 | — | — | — | — | — |" in text
    assert "| f2 Rosenbrock | — | — | — | — | — | ✗ 28 vs 0 |" in text
    assert "* HMFOA: f2 (28 vs 0, higher)" in text
    assert "| f1 Sphere | 4.600e-04 → 5 |" in text  # plain -> shifted mean
    fig5 = "Figure 5 layout: Benchmark functions"
    assert f"![{fig5}](docs/figures/functions_d30_m60_t1000.png)" in text
    assert "Of the 2 published means measured here, 1 are within a factor of 10" in text


def test_reproduction_compares_hmfoas_two_rand3_readings(tmp_path):
    from fofly.paper.reproduction import write_reproduction

    recs = []
    for s in range(2):  # vector: Ackley runs 1e-15 and 21 (mean 10.5); scalar: 4.4e-16 both
        recs.append(
            _rec([1e-15, 21.0][s], s, algorithm="hmfoa", problem="fofly/Ackley-v0", max_iter=1000)
        )
        recs.append(
            _rec(
                4.4e-16,
                s,
                algorithm="hmfoa",
                problem="fofly/Ackley-v0",
                max_iter=1000,
                hyper={"rand3": "scalar"},
            )
        )
    path = tmp_path / "REPRODUCTION.md"
    write_reproduction(recs, path, threshold=1e-9)
    text = path.read_text()
    assert "HMFOA's rand3: a D-vector or a scalar" in text
    assert "f7 10.5 → 4.400e-16 (paper 8.882e-16)" in text
    # without the scalar runs the paragraph is not written
    write_reproduction(recs[::2], path, threshold=1e-9)
    assert "HMFOA's rand3" not in path.read_text()
