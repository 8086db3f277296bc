"""fofly.bench statistics, tables and figures, checked against values computed by hand."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from helpers.markdown import squash

from fofly.bench import AlgorithmSpec, Reference, RunRecord, display_name
from fofly.bench.plots import convergence_figure, plot_convergence
from fofly.bench.report import algorithm_order, build_sections, fmt, write_report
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
    # deviations from the mean 3: 0, -2, -1, 3 -> squares sum to 14; the paper's Std: / 4
    assert s.std == pytest.approx(math.sqrt(14 / 4), rel=1e-15)
    assert s.std_sample == pytest.approx(math.sqrt(14 / 3), rel=1e-15)
    assert s.sr == 25.0  # only 1.0 <= 1.5
    assert summarize(runs, threshold=2.0).sr == 50.0  # <=: 2.0 counts
    assert summarize(runs, threshold=0.5).sr == 0.0
    shifted = [_rec(f, s, optimum=0.5) for s, f in enumerate([3.0, 1.0, 2.0, 6.0])]
    assert summarize(shifted, threshold=1.5).sr == 50.0  # f - f* = 2.5, 0.5, 1.5, 5.5
    assert s.best_run.seed == 1
    one = summarize([_rec(7.0, 0)])
    assert (one.std, one.std_sample) == (0.0, 0.0)


def test_mean_curve_holds_short_curves_at_their_end():
    runs = [_rec(1.0, 0, curve=[4.0, 2.0, 1.0]), _rec(3.0, 1, curve=[6.0, 3.0])]
    assert mean_curve(runs).tolist() == [5.0, 2.5, 2.0]
    assert summarize([runs[0], _rec(3.0, 1, curve=[6.0, 3.0])]).curves.tolist() == [
        [4.0, 2.0, 1.0],
        [6.0, 3.0, 3.0],
    ]


def test_summarize_refuses_mixed_groups():
    with pytest.raises(ValueError, match="one algorithm in one experiment"):
        summarize([_rec(1.0, 0), _rec(1.0, 1, algorithm="sfoa")])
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


def test_order_given_names_first_then_by_name_variants_after_their_default():
    a = [
        AlgorithmSpec("zeta"),
        AlgorithmSpec("sfoa"),
        AlgorithmSpec("foa", {"x": 1}),
        AlgorithmSpec("alpha"),
        AlgorithmSpec("foa"),
    ]
    got = [(x.name, x.hyper) for x in algorithm_order(a, ["sfoa", "foa"])]
    assert got == [("sfoa", {}), ("foa", {}), ("foa", {"x": 1}), ("alpha", {}), ("zeta", {})]


def _table_records():
    recs = []
    for s, f in enumerate([4e-4, 5e-4, 6e-4]):
        recs.append(_rec(f, s, curve=[1.0, 0.5, f]))
        recs.append(_rec(0.0, s, algorithm="sfoa", curve=[1.0, 1e-200, 0.0]))
        recs.append(_rec(2 * f, s, algorithm="scipy-de", curve=[1.0, 0.7, 2 * f]))
        recs.append(_rec(f + 1.0, s, problem="fofly/ShiftedSphere-v0", curve=[1.0, 1.0, f + 1]))
    for s, f in enumerate([28.0, 29.0]):
        recs.append(_rec(f, s, problem="fofly/Rosenbrock-v0", curve=[90.0, 50.0, f]))
    return recs


class _Stub(Reference):
    """Published Mean 7.0 for foa on every function."""

    name = "stub"

    def value(self, exp, algorithm, stat):
        return 7.0 if (algorithm.name, stat) == ("foa", "Mean") else None

    def caption(self, exp):
        return "In parentheses: the stub's."

    def problem_label(self, exp):
        return exp.problem.meta.name.lower()


def test_function_table_layout_by_kind_with_a_reference_beside():
    order = ["foa", "sfoa", "scipy-de"]
    plain, shifted = build_sections(_table_records(), 1e-9, order=order)
    assert (plain.kind, shifted.kind) == ("function", "shifted")
    (t,) = plain.tables
    assert t.header == ["Function", "", *map(display_name, order)]
    # by hand: foa runs 4e-4, 5e-4, 6e-4 -> mean 5e-4, population std sqrt(2/3) 1e-4
    assert t.rows[0][:3] == ["Sphere", "Best", "4.000e-04"]
    assert t.rows[1][2:] == ["5.000e-04", "0", "0.001"]
    assert t.rows[3][2] == fmt(math.sqrt(2 / 3) * 1e-4)
    assert t.rows[4][2:] == ["0%", "100%", "0%"]  # SR at 1e-9: only the exact 0
    assert t.rows[5][:3] == ["Rosenbrock", "Best", "28"]  # the registry's order: f1, f2
    (r,) = build_sections(_table_records(), reference=_Stub(), order=order)[0].tables
    assert r.rows[0][0] == "sphere" and r.rows[1][2] == "5.000e-04 (7)"
    assert r.rows[0][2] == "4.000e-04" and r.caption.endswith("In parentheses: the stub's.")
    csv = r.csv().splitlines()
    foa, sfoa = display_name("foa"), display_name("sfoa")
    assert csv[0].startswith(f"problem,label,stat,{foa},{foa} (stub),{sfoa},{sfoa} (stub)")
    mean = csv[2].split(",")
    assert mean[:3] == ["Sphere", "sphere", "Mean"]
    assert float(mean[3]) == np.mean([4e-4, 5e-4, 6e-4]) and float(mean[4]) == 7.0
    assert mean[7] == "0.001" and mean[8] == ""


def test_shifted_table_shows_the_unshifted_value_beside():
    (t,) = build_sections(_table_records())[1].tables
    assert t.header == ["Function", "", display_name("foa")]
    assert t.rows[0][:2] == ["ShiftedSphere", "Best"]
    # shifted runs 1.0004, 1.0005, 1.0006 beside the unshifted 4e-4, 5e-4, 6e-4
    assert t.rows[0][2:] == ["1 [4.000e-04]"]
    assert t.rows[1][2:] == ["1 [5.000e-04]"]
    assert t.rows[2][2:] == ["1.001 [6.000e-04]"]


@pytest.mark.slow
def test_report_files_do_not_depend_on_record_order(tmp_path):
    recs = _table_records()
    a, b = tmp_path / "a", tmp_path / "b"
    write_report(recs, a, reference=_Stub())
    random.Random(3).shuffle(recs)
    write_report(recs, b, reference=_Stub())
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    per_section = (".csv", ".png", "_tests.csv", "_ranks.csv", "_ert.csv", "_ecdf.png")
    assert names == sorted(
        ["report.md"]
        + [f"{k}_d30_m60_t1{e}" for k in ("functions", "shifted") for e in per_section]
    )
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    md = squash((a / "report.md").read_text())
    assert "| sphere | Best | 4.000e-04 |" in md and "| | Mean | 5.000e-04 (7) |" in md
    assert "![convergence: Benchmark functions](functions_d30_m60_t1.png)" in md


def test_threshold_must_be_a_number(tmp_path):
    with pytest.raises(TypeError, match="threshold must be a real number, got str"):
        write_report(_table_records(), tmp_path, threshold="abc")
    with pytest.raises(ValueError, match="got nan"):
        build_sections(_table_records(), threshold=float("nan"))


def test_figure_draws_the_mean_or_the_median_and_quartiles_at_the_floor(tmp_path):
    (plain, _) = build_sections(_table_records(), order=["foa", "sfoa", "scipy-de"])
    fig = convergence_figure(plain.panels, floor=1e-300)
    ax = fig.axes[0]
    foa, sfoa, de = ax.lines
    assert foa.get_ydata().tolist() == [1.0, 0.5, 5e-4]  # the mean of 4e-4, 5e-4, 6e-4
    assert sfoa.get_ydata().tolist() == [1.0, 1e-200, 1e-300]  # the exact 0 at the floor
    assert de.get_ydata()[1] == pytest.approx(0.7) and de.get_label() == display_name("scipy-de")
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "evaluations"
    nfev = np.median([r.nfev for r in plain.panels[0][1][0].runs])  # the x axis: evaluations
    np.testing.assert_allclose(foa.get_xdata(), [nfev / 3, 2 * nfev / 3, nfev], rtol=1e-15)
    by_iteration = convergence_figure(plain.panels, floor=1e-300, x="iterations").axes[0]
    assert by_iteration.lines[0].get_xdata().tolist() == [0, 1, 2]
    assert by_iteration.get_xlabel() == "iteration"
    # one style per algorithm, in table order, from the cycle
    assert [ln.get_color() for ln in ax.lines] == ["C0", "C1", "C2"]
    bands = convergence_figure(plain.panels, floor=1e-300, bands=True).axes[0]
    assert bands.lines[0].get_ydata().tolist() == [1.0, 0.5, 5e-4]  # median of 3 runs
    band = bands.collections[0].get_paths()[0].vertices
    # the interquartile band of foa's last point: 25th / 75th percentile of 4e-4 .. 6e-4
    ys = band[:, 1]
    assert np.isclose(ys, 4.5e-4, rtol=1e-12).any() and np.isclose(ys, 5.5e-4, rtol=1e-12).any()
    assert ys.min() == pytest.approx(4.5e-4) and ys.max() == 1.0
    p = plot_convergence(plain.panels, tmp_path / "f.png", floor=1e-300)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="floor must be a positive finite number"):
        plot_convergence(plain.panels, tmp_path / "g.png", floor=0.0)
    with pytest.raises(ValueError, match="nothing to plot"):
        plot_convergence([], tmp_path / "h.png")
