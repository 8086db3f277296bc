"""Fused runs (issue 20.2): every built-in's compiled iteration (HMFOA, the FOA family) on
every built-in problem's compiled fitness (the IK problem, Table 2's functions and their
shifted forms) gives the ask/tell path's bits; the contract's refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fofly
import fofly.runner as runner
from fofly.envs import CompiledFitness

pytest.importorskip("numba")


def _pair(monkeypatch, fused: bool, problem="YuMiIK", algorithm="hmfoa", **kw):
    monkeypatch.setattr(runner, "FUSED_MIN_EVALS", 0 if fused else 10**18)
    problem = fofly.make(problem, **({} if problem == "YuMiIK" else {"dim": 5}))
    res = fofly.minimize(problem, algorithm, **kw)
    return problem, res


def _same(pa, a, pb, b):
    """The two runs' results, algorithm states and problem records are the same bits."""
    for key in ("x", "fun", "nfev", "history", "history_nfev"):
        assert np.array_equal(a[key], b[key]), key
    sa, sb = a.algorithm.state_dict(), b.algorithm.state_dict()
    assert sa["rng"] == sb["rng"] and sa["nit"] == sb["nit"] and sa["ntold"] == sb["ntold"]
    for k, v in sa["state"].items():
        assert np.array_equal(np.asarray(v), np.asarray(sb["state"][k])), k
    assert pa.nfev == pb.nfev and pa.best_fitness == pb.best_fitness
    assert np.array_equal(pa.best_x, pb.best_x)


def _offering():
    """Every built-in problem that offers a compiled fitness (at D = 5), by id."""
    ids = [i.removeprefix("fofly/").removesuffix("-v0") for i in fofly.envs.problem_ids()]
    ids = [i for i in ids if i not in ("BBOB", "CEC2022", "IK")]  # made with other kwargs
    kw = {"YuMiIK": {}}
    return [i for i in ids if fofly.make(i, **kw.get(i, {"dim": 5})).compiled_fitness()]


FUSED = ("foa", "sfoa", "ifoa", "lgms-foa", "ae-lgms-foa", "hmfoa")


def test_the_problems_that_offer_a_kernel():
    names = set(_offering())
    table2 = {"Sphere", "Rosenbrock", "Schwefel12", "Griewank", "Rastrigin", "Schaffer"}
    assert names == {"YuMiIK"} | table2 | {f"Shifted{n}" for n in table2}
    for name in fofly.algorithms.available():  # every built-in with a compiled iteration
        cls = fofly.algorithms.get(name)
        offers = cls.fused_iteration is not fofly.algorithms.Algorithm.fused_iteration
        assert offers == (name in FUSED), name


@pytest.mark.parametrize("algorithm", FUSED)
def test_every_fused_builtin_gives_the_ask_tell_bits_on_every_problem(monkeypatch, algorithm):
    kw = dict(pop_size=6, max_iter=6, seed=[3, 4], runs=2, algorithm=algorithm)
    for problem in _offering():
        pa, a = _pair(monkeypatch, True, problem, **kw)
        pb, b = _pair(monkeypatch, False, problem, **kw)
        _same(pa, a, pb, b)


@pytest.mark.parametrize(
    ("algorithm", "hyper"),
    [
        ("foa", {"bound": "rule21", "step": "shared"}),
        ("sfoa", {"zone": (-5.0, 5.0), "bound": "rule21"}),
        ("ifoa", {"bound": "rule21", "local": 0.3}),
        ("lgms-foa", {"bound": "rule21", "start": "best-fly"}),
        ("ae-lgms-foa", {"bound": "rule21", "match_budget": True}),
        ("ae-lgms-foa", {"start": "best-fly", "elite": 0.3}),
    ],
)
def test_the_fused_family_with_other_settings(monkeypatch, algorithm, hyper):
    kw = dict(pop_size=7, max_iter=12, seed=[5, 6, 7], runs=3, algorithm=algorithm, **hyper)
    for problem in ("ShiftedRastrigin", "Schaffer"):
        pa, a = _pair(monkeypatch, True, problem, **kw)
        pb, b = _pair(monkeypatch, False, problem, **kw)
        _same(pa, a, pb, b)


@pytest.mark.parametrize(
    "hyper",
    [{}, {"bound": "clip"}, {"rand3": "vector", "rand5": "vector"}],
    ids=["paper", "clip", "vector"],
)
def test_fused_hmfoa_on_the_ik_gives_the_ask_tell_bits(monkeypatch, hyper):
    kw = dict(pop_size=9, max_iter=15, seed=[5, 6, 7, 8], runs=4, **hyper)
    pa, a = _pair(monkeypatch, True, **kw)
    pb, b = _pair(monkeypatch, False, **kw)
    assert a.algorithm.ntold == b.algorithm.ntold == 1 + 9 * 15
    assert a.algorithm.nit == 15
    _same(pa, a, pb, b)


def test_a_fused_run_continues_a_checkpoint_bit_for_bit(monkeypatch, tmp_path):
    monkeypatch.setattr(runner, "FUSED_MIN_EVALS", 0)
    problem = fofly.make("YuMiIK")
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=8, max_iter=10, seed=[1, 2], runs=2)
    for _ in range(1 + 8 * 3):  # the initialisation and 3 iterations through ask/tell
        X = algo.ask()
        algo.tell(X, problem.evaluate(X))
    X = algo.ask()  # and one fly of the fourth: not at an iteration boundary
    algo.tell(X, problem.evaluate(X))
    path = algo.save(tmp_path / "run.npz")
    fused = fofly.minimize(problem, algo)
    assert algo.step_fused(problem.compiled_fitness()) is None  # complete
    plain = fofly.algorithms.Algorithm.load(path)
    while not plain.stop:
        X = plain.ask()
        plain.tell(X, problem.evaluate(X))
    assert np.array_equal(fused.x, plain.best_x) and np.array_equal(fused.nfev, plain.nfev)


def test_what_is_not_offered():
    problem = fofly.make("YuMiIK")
    fit = problem.compiled_fitness()
    assert isinstance(fit, CompiledFitness)
    assert fofly.make("Ackley", dim=3).compiled_fitness() is None  # not offered
    gen = fofly.algorithms.make("hmfoa", problem, pop_size=6, max_iter=3, update="generation")
    X = gen.ask()
    assert gen.step_fused(fit) is None  # before the initialisation is told
    gen.tell(X, problem.evaluate(X))
    assert gen.step_fused(fit) is None and gen.nit == 0  # generation updates: ask/tell
    cma = fofly.algorithms.make("cma-es", problem, pop_size=6, max_iter=3)
    X = cma.ask()
    cma.tell(X, problem.evaluate(X))
    assert cma.step_fused(fit) is None  # no compiled iteration

    class Smelly(fofly.algorithms.get("foa")):  # a plugin that changes the smell
        def _smell(self, X, Y):
            return super()._smell(X, Y) * 0.5

    own = Smelly(problem, pop_size=6, max_iter=3)
    X = own.ask()
    own.tell(X, problem.evaluate(X))
    assert own.step_fused(fit) is None  # keeps ask/tell


def test_the_fused_path_counts_as_the_tells_would():
    problem = fofly.make("YuMiIK")
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=6, max_iter=3, seed=0, runs=3)
    X = algo.ask()
    algo.tell(X, problem.evaluate(X))
    X, F = algo.step_fused(problem.compiled_fitness())
    assert X.shape == (6, 3, problem.dim) and F.shape == (6, 3)
    assert algo.nit == 1 and algo.ntold == 7 and algo.nfev.tolist() == [12, 12, 12]
    assert np.array_equal(F, problem.evaluate(X))  # the kernel's bits are evaluate's


def test_a_generation_counts_as_its_tells_would():
    problem = fofly.make("Griewank", dim=4)
    algo = fofly.algorithms.make("ae-lgms-foa", problem, pop_size=5, max_iter=3, seed=0, runs=3)
    while not algo.initialized:
        X = algo.ask()
        algo.tell(X, problem.evaluate(X))
    asks = algo.step_fused(problem.compiled_fitness())
    assert [(X.shape, F.shape) for X, F in asks] == [((3, 5, 4), (3, 5)), ((3, 1, 4), (3, 1))]
    assert algo.nit == 1 and algo.ntold == 5 and algo.nfev.tolist() == [13, 13, 13]
    for X, F in asks:
        assert np.array_equal(F, problem.evaluate(X))  # the kernel's bits are evaluate's
    best = min(float(F.min()) for _, F in asks)
    assert float(algo.best_f.min()) <= best


def test_a_budget_in_evaluations_keeps_the_ask_tell_path(monkeypatch):
    kw = dict(pop_size=6, max_evals=50, seed=[1, 2], runs=2)
    pa, a = _pair(monkeypatch, True, **kw)
    pb, b = _pair(monkeypatch, False, **kw)
    assert (a.nfev <= 50).all() and np.array_equal(a.nfev, b.nfev)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.history, b.history)
    assert pa.nfev == pb.nfev


class _OwnKernel(fofly.envs.Problem):
    """A plugin's problem that compiles its kernel per instance (a closure over its scale)."""

    def __init__(self, scale: float = 2.0) -> None:
        super().__init__(lower=-np.ones(3), upper=np.ones(3), optimum=0.0)
        self.scale = scale

    def fitness(self, X):
        return self.scale * np.sum(X * X, axis=-1)

    def compiled_fitness(self):
        from numba import njit

        scale = self.scale

        @njit
        def kernel(X, out, args):
            for i in range(X.shape[0]):
                s = 0.0
                for j in range(X.shape[1]):
                    s += X[i, j] * X[i, j]
                out[i] = scale * s

        return CompiledFitness(kernel, ())


def test_fused_hmfoa_serves_every_kernel_of_a_signature_from_one_compiled_iteration(
    monkeypatch,
):
    """HMFOA's kernel takes the problem's kernel as a first-class function of its signature:
    two plugin kernels (closures, so two numba dispatchers) share one compiled iteration,
    and nothing new goes into numba's cache for the second.  Passed as itself, a kernel was
    part of the cache key: every process compiled again (about 1.5 s), entries piled up
    beside the module, and saving their index once a kernel was gone failed a test run
    ("ReferenceError: underlying object has vanished")."""
    from fofly.algorithms import _hmfoa_compiled

    folder = Path(_hmfoa_compiled.__file__).parent / "__pycache__"
    kw = dict(pop_size=6, max_iter=3, seed=0)
    files, entries = [], []
    for scale in (2.0, 4.0):  # powers of two: scaling back is exact
        runs = []
        for threshold in (0, 10**18):  # fused, then ask/tell
            monkeypatch.setattr(runner, "FUSED_MIN_EVALS", threshold)
            problem = _OwnKernel(scale)
            runs.append((fofly.minimize(problem, "hmfoa", **kw), problem.nfev))
        (fused, n_fused), (plain, n_plain) = runs
        assert np.array_equal(fused.x, plain.x) and fused.fun == plain.fun
        assert n_fused == n_plain == fused.nfev > 0
        files.append(sorted(folder.glob("_hmfoa_compiled.*.nb[ic]")))
        entries.append(len(_hmfoa_compiled._entries))
    assert files[0] == files[1] and entries[0] == entries[1]  # the second kernel: no compile
