"""The paper's presets: built from its Section 4.1 settings, registered through entry points."""

from __future__ import annotations

import fofly
from fofly import bench, paper
from fofly.paper import presets


def test_presets_are_the_papers_settings():
    b, ik = paper.SETTINGS["benchmarks"], paper.SETTINGS["ik"]
    assert {"table3", "table4", "shifted", "paper"} <= set(bench.preset_names())
    t3 = bench.preset_grid("table3")
    n_algos = len(presets.ALGORITHMS)
    assert len(t3.cells) == n_algos * 8 and t3.runs == n_algos * 8 * b["runs"]
    assert {c.problem.name for c in t3.cells} == set(fofly.envs.FUNCTIONS)
    assert {(c.pop_size, c.max_iter, c.problem.kwargs["dim"]) for c in t3.cells} == {
        (b["pop_size"], b["max_iter"], b["dim"])
    }
    assert {c.seeds for c in t3.cells} == {tuple(range(b["runs"]))}
    t4 = bench.preset_grid("table4")
    assert [c.problem.id for c in t4.cells] == ["fofly/YuMiIK-v0"] * n_algos
    assert {(c.pop_size, c.max_iter) for c in t4.cells} == {(ik["pop_size"], ik["max_iter"])}
    sh = bench.preset_grid("shifted")
    assert {c.problem.name for c in sh.cells} == {f"Shifted{n}" for n in fofly.envs.FUNCTIONS}
    for g in (t3, t4, sh):
        got = list(dict.fromkeys((c.algorithm.name, str(c.algorithm.hyper)) for c in g.cells))
        want = [(n, str(h)) for n, h in map(bench.grid.parse_spec, presets.ALGORITHMS)]
        assert got[: len(want)] == want
        assert g.order[: len(paper.REGISTRY_NAMES)] == list(paper.REGISTRY_NAMES)
        assert "scipy-de" in g.order
        hmfoa = {c.algorithm.hyper.get("rand5") for c in g.cells if c.algorithm.name == "hmfoa"}
        assert hmfoa == {None, "vector"}  # the paper's reading (default) and the vector one
    assert len(bench.preset_grid("paper").cells) == len(t3.cells) + len(t4.cells) + len(sh.cells)
    quick = bench.preset_grid("table4", algorithms=["hmfoa", "scipy-de"], runs=3, max_iter=10)
    assert [(c.algorithm.name, c.seeds, c.max_iter, c.pop_size) for c in quick.cells] == [
        ("hmfoa", (0, 1, 2), 10, ik["pop_size"]),
        ("scipy-de", (0, 1, 2), 10, ik["pop_size"]),
    ]


def test_optional_baselines_are_skipped_with_a_note_when_not_installed():
    g = bench.preset_grid("shifted", runs=1, max_iter=1)
    names = {c.algorithm.name for c in g.cells}
    for opt in presets.OPTIONAL_BASELINES:
        if opt in fofly.algorithms.available():
            assert opt in names
        else:
            assert opt not in names
            assert f"preset shifted: {opt} skipped (not installed)" in g.notes
