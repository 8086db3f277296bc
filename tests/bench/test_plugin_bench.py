"""A plugin installed like any package gets its own name, population, colour and table
position in ``fofly bench`` / ``fofly report``, with no change to fofly."""

from __future__ import annotations

import sys
import textwrap

import pytest
from helpers.markdown import squash

import fofly
from fofly import bench
from fofly.bench.meta import STYLE_CYCLE
from fofly.bench.plots import convergence_figure
from fofly.bench.report import build_sections
from fofly.cli import main

PLUGIN = """
from helpers.toy import ToyAlgo
from fofly.bench import Preset


class FakePSO(ToyAlgo):
    name = "fake-pso"
    display_name = "Fake PSO"
    default_pop_size = 17
    description = "a shrinking random search dressed as a PSO"
    paper = "nobody, 2026"


SUITE = Preset(
    name="fake-suite",
    description="the fake plugin's own grid",
    problems=("Sphere",),
    algorithms=("fake-pso", "foa"),
    optional=("not-installed-anywhere",),
    max_iter=3,
    runs=2,
    dim=3,
)
"""


@pytest.fixture
def fake_plugin(fake_site):
    (fake_site / "fake_pso_plugin.py").write_text(textwrap.dedent(PLUGIN))
    info = fake_site / "fake_pso_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-pso-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[fofly.algorithms]\nfake-pso = fake_pso_plugin:FakePSO\n\n"
        "[fofly.presets]\nfake-suite = fake_pso_plugin:SUITE\n"
    )
    fofly.algorithms.REGISTRY.refresh()
    bench.presets.REGISTRY.refresh()
    yield "fake-pso"
    sys.modules.pop("fake_pso_plugin", None)
    bench.presets.REGISTRY.refresh()


def test_a_plugin_gets_its_metadata_its_preset_and_its_place(fake_plugin, tmp_path, capsys):
    meta = bench.algorithm_meta(fake_plugin)
    assert (meta.display_name, meta.default_pop_size, meta.paper) == (
        "Fake PSO",
        17,
        "nobody, 2026",
    )
    assert "fake-suite" in bench.preset_names()
    res, rep = tmp_path / "r.jsonl", tmp_path / "rep"
    argv = ["bench", "--preset", "fake-suite", "-o", str(res), "--in-process", "--report", str(rep)]
    assert main(argv) == 0
    assert "not-installed-anywhere skipped (not installed)" in capsys.readouterr().err
    # each algorithm at its own default population: the plugin's 17, FOA's 60
    recs = bench.read_results(res)
    assert {(r.algorithm, r.pop_size, r.max_iter) for r in recs} == {
        ("fake-pso", 17, 3),
        ("foa", 60, 3),
    }
    # one population each, so two tables; now both at one population, in one table
    argv = ["bench", "-a", "foa", "fake-pso", "-p", "Sphere:dim=3", "--pop-size", "5"]
    argv += ["--runs", "2", "--max-iter", "3", "--in-process", "-q", "-o", str(res)]
    assert main(argv) == 0
    assert main(["report", str(res), "-o", str(rep), "--no-figures"]) == 0
    md = squash((rep / "report.md").read_text())
    # its own preset lists it before FOA, so its column comes first, under its own name
    foa = bench.display_name("foa")
    assert f"| Function | | Fake PSO | {foa} |" in md
    assert "population 5, 3 iterations, 2 runs" in md


def test_a_plugin_gets_the_next_style_of_the_cycle(fake_plugin, tmp_path):
    g = bench.build_grid(["foa", fake_plugin], ["Sphere:dim=3"], runs=2, max_iter=2, pop_size=4)
    bench.run_grid(g, tmp_path / "r.jsonl", executor="inline", quiet=True)
    (sec,) = build_sections(bench.read_results(tmp_path / "r.jsonl"), order=g.order)
    lines = convergence_figure(sec.panels).axes[0].lines
    assert [ln.get_label() for ln in lines] == [bench.display_name("foa"), "Fake PSO"]
    assert [(ln.get_color(), ln.get_linestyle()) for ln in lines] == list(STYLE_CYCLE[:2])


def test_an_optional_algorithm_whose_library_is_missing_is_skipped_with_a_note(toy):
    from fofly.errors import MissingDependencyError

    class Needy(fofly.algorithms.Algorithm):
        def __init__(self, *args, **kwargs):
            raise MissingDependencyError("libneedy is needed for needy but is not installed")

    fofly.algorithms.register("needy", Needy)
    preset = bench.Preset("needs", "a preset", ("Sphere",), (toy,), optional=("needy", toy))
    bench.register_preset(preset)
    try:
        g = bench.preset_grid("needs", runs=1, max_iter=1)
    finally:
        bench.unregister_preset("needs")
        fofly.algorithms.unregister("needy")
    assert g.notes == [
        "preset needs: needy skipped (libneedy is needed for needy but is not installed)"
    ]
    assert [c.algorithm.name for c in g.cells] == [toy]  # the installed optional one kept once
    with pytest.raises(bench.GridError, match="unknown preset 'needs'"):
        bench.preset_grid("needs")
