"""fofly 0.1's names (fofly._compat): mapped when the class is created, nearest wins, and a
0.1 plugin written against the old README keeps passing check_algorithm and the bench."""

from __future__ import annotations

import sys
import textwrap
from typing import ClassVar

import numpy as np
import pytest
from helpers.probe import ThreadProbe
from helpers.toy import ToyAlgo

import fofly
from fofly import bench
from fofly._compat import ALGORITHM_HOOKS, FoflyDeprecationWarning
from fofly.algorithms import Algorithm, StateField
from fofly.envs import Problem
from fofly.testing import CheckProblem, check_algorithm

# The plugin of fofly 0.1's README ("Plugins"), word for word but for its module name.
LEGACY_PLUGIN = """
import numpy as np
from fofly.algos import Algorithm

class RandomSearch(Algorithm):
    name = "legacy-random-search"     # the registry name
    defaults = {}                     # hyper-parameters and their defaults
    _state_keys = ("_started",)       # attributes saved by state_dict()

    def _init_state(self):
        self._started = False

    def _ask(self):                   # (runs, n, dim) inside the box
        u = self._random(self.pop_size, self.dim)   # one generator call per run
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def _tell(self, X, F):            # X, F already checked; bump nit per iteration
        if self._started:
            self.nit += 1
        self._started = True
"""


@pytest.fixture
def legacy_plugin(fake_site):
    (fake_site / "legacy_rs_plugin.py").write_text(textwrap.dedent(LEGACY_PLUGIN))
    info = fake_site / "legacy_rs_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: legacy-rs-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[fofly.algorithms]\nlegacy-random-search = legacy_rs_plugin:RandomSearch\n"
    )
    fofly.algorithms.REGISTRY.refresh()
    sys.modules.pop("fofly.algos", None)  # its import warning is part of what is checked
    with pytest.warns(FoflyDeprecationWarning) as caught:
        cls = fofly.algorithms.get("legacy-random-search")
    messages = [str(w.message) for w in caught]
    assert any("fofly.algos is deprecated" in m for m in messages)
    assert any("_state_keys -> state_fields" in m and "_init_state -> setup" in m for m in messages)
    yield cls
    sys.modules.pop("legacy_rs_plugin", None)


def test_the_0_1_readme_plugin_passes_check_algorithm(legacy_plugin):
    check_algorithm(legacy_plugin)
    check_algorithm("legacy-random-search")
    algo = legacy_plugin(CheckProblem(), pop_size=4, max_iter=3, seed=0, runs=2)
    n = 0
    while not algo.stop:
        X = algo.ask()
        algo.tell(X, (X**2).sum(-1))
        n += 1
    assert n == 4 and algo.nit == 3  # its _tell bumps nit; the base does not count twice
    assert algo.nfev.tolist() == [16, 16]


@pytest.mark.slow
def test_the_0_1_readme_plugin_runs_in_the_bench(legacy_plugin, tmp_path):
    grid = bench.build_grid(["legacy-random-search", "foa"], ["Sphere:dim=3"], runs=2, max_iter=3)
    for where, kw in (("inline", {"workers": 1}), ("process", {"workers": 2})):
        out = tmp_path / f"{where}.jsonl"
        summary = bench.run_grid(grid, out, quiet=True, **kw)
        recs = bench.read_results(out)
        assert len(recs) == 4, summary
        mine = [r for r in recs if r.algorithm == "legacy-random-search"]
        assert len(mine) == 2 and all(r.max_iter == 3 and np.isfinite(r.best_f) for r in mine)


def test_defining_a_0_1_class_without_expecting_it_is_an_error_in_the_tests():
    """pyproject.toml's filterwarnings: fofly's own deprecations fail an unprepared test."""
    with pytest.raises(FoflyDeprecationWarning, match="_ask -> propose"):

        class Unprepared(ToyAlgo):
            def _ask(self):
                return ToyAlgo.propose(self)


def test_the_base_classes_define_no_0_1_name():
    for old in ALGORITHM_HOOKS:
        assert old not in vars(Algorithm), old
    for alias in ("_R", "_draw", "_random", "_init_tells"):
        assert not hasattr(Algorithm, alias), alias
    assert not hasattr(Problem, "_fitness")


def test_the_nearest_definition_wins():
    calls = []

    with pytest.warns(FoflyDeprecationWarning, match=r"\(_ask -> propose\)"):

        class Old(ToyAlgo):  # a 0.1 hook below a public one: the 0.1 hook wins
            def _ask(self):
                calls.append("old")
                return ToyAlgo.propose(self)

    class New(Old):  # and a public hook below that one wins again
        def propose(self):
            calls.append("new")
            return ToyAlgo.propose(self)

    assert Old.propose is Old._ask and New.propose is not Old._ask
    for cls, who in ((Old, "old"), (New, "new")):
        algo = cls(CheckProblem(), pop_size=4, max_iter=2, seed=0)
        algo.tell(X := algo.ask(), (X**2).sum(-1))
        assert calls.pop() == who

    # a class with its public hook beside a helper of the 0.1 name: not mapped, no warning
    # (a warning would fail here: the suite turns fofly's deprecations into errors)
    class Both(ToyAlgo):
        def _ask(self):  # its own helper, not a hook
            return "helper"

        def propose(self):
            return ToyAlgo.propose(self)

    assert Both.propose is not Both._ask


def test_a_0_1_tell_counts_nit_itself_and_a_public_subclass_is_counted_by_the_base():
    with pytest.warns(FoflyDeprecationWarning, match=r"_tell -> observe"):

        class Counting(ToyAlgo):
            def _tell(self, X, F):
                if self.initialized:
                    self.nit += 1  # 0.1: the algorithm counted

    class Public(Counting):
        def observe(self, X, F):
            pass

    for cls in (Counting, Public):
        algo = cls(CheckProblem(), pop_size=4, max_iter=3, seed=1)
        while not algo.stop:
            algo.tell(X := algo.ask(), (X**2).sum(-1))
        assert algo.nit == 3 and algo.nfev == 16
    with pytest.raises(AttributeError, match="nit is counted by the base class"):
        algo.nit = 1


def test_the_0_1_aliases_and_init_tells():
    with pytest.warns(FoflyDeprecationWarning, match=r"_init_state -> setup, _ask -> propose"):

        class TwoStep(Algorithm):
            name = "two-step"
            defaults: ClassVar[dict] = {}
            _init_tells = 2  # 0.1's class attribute
            state_fields = (StateField.scalar("_k", "int"),)

            def _init_state(self):
                self._k = 0
                assert self._init_tells == 2
                self._init_tells = 2  # 0.1's setter

            def _ask(self):
                a = self._random(self.pop_size, self.dim)
                b = self._draw(lambda g: g.random((self.pop_size, self.dim)))
                assert a.shape == b.shape == (self._R, self.pop_size, self.dim)
                return self.lower + a * (self.upper - self.lower)

            def _tell(self, X, F):
                self._k += 1
                if self._k > 2:
                    self.nit += 1

    assert TwoStep.init_tells == 2
    check_algorithm(TwoStep)
    algo = TwoStep(CheckProblem(), pop_size=3, max_iter=2, seed=0, runs=2)
    algo.tell(X := algo.ask(), (X**2).sum(-1))
    assert not algo.initialized and algo._R == 2
    algo.tell(X := algo.ask(), (X**2).sum(-1))
    assert algo.initialized and algo.nit == 0


def test_a_0_1_problem_fitness_is_mapped_and_a_public_subclass_wins():
    with pytest.warns(FoflyDeprecationWarning, match="rename it to the public hook fitness"):

        class Old(Problem):
            def __init__(self):
                super().__init__([-1.0, -1.0], [1.0, 1.0])

            def _fitness(self, X):
                return (X**2).sum(-1)

    class New(Old):
        def fitness(self, X):
            return np.abs(X).sum(-1)

    assert Old().evaluate(np.array([0.5, 0.5])) == 0.5
    assert New().evaluate(np.array([0.5, 0.5])) == 1.0


def test_the_thread_probe_runs_and_refuses_more_than_one_thread():
    """The bench's "one thread per cell" checks use this probe: its hook must be the one run."""
    from threadpoolctl import threadpool_info, threadpool_limits

    assert ThreadProbe.propose is not ToyAlgo.propose
    assert threadpool_info()  # numpy's BLAS at least
    with threadpool_limits(limits=2):
        algo = ThreadProbe(CheckProblem(), pop_size=4, max_iter=2, seed=0)
        with pytest.raises(RuntimeError, match="a cell runs with these thread pools"):
            algo.ask()
    torch = sys.modules.get("torch")
    threads = torch.get_num_threads() if torch is not None else None
    try:
        if torch is not None:
            torch.set_num_threads(1)
        with threadpool_limits(limits=1):
            algo = ThreadProbe(CheckProblem(), pop_size=4, max_iter=2, seed=0)
            assert algo.ask().shape == (4, CheckProblem().dim)
    finally:
        if torch is not None:
            torch.set_num_threads(threads)
