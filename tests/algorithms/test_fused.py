"""Fused runs (issue 20.2): HMFOA's compiled iteration on the IK problem's compiled fitness
gives the ask/tell path's bits; the contract's refusals."""

from __future__ import annotations

import numpy as np
import pytest

import fofly
import fofly.runner as runner
from fofly.envs import CompiledFitness

pytest.importorskip("numba")


def _pair(monkeypatch, fused: bool, **kw):
    monkeypatch.setattr(runner, "FUSED_MIN_EVALS", 0 if fused else 10**18)
    problem = fofly.make("YuMiIK")
    res = fofly.minimize(problem, "hmfoa", **kw)
    return problem, res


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
    for key in ("x", "fun", "nfev", "history", "history_nfev"):
        assert np.array_equal(a[key], b[key]), key
    sa, sb = a.algorithm.state_dict(), b.algorithm.state_dict()
    assert sa["rng"] == sb["rng"] and sa["nit"] == sb["nit"] == 15
    for k, v in sa["state"].items():
        assert np.array_equal(np.asarray(v), np.asarray(sb["state"][k])), k
    assert pa.nfev == pb.nfev and pa.best_fitness == pb.best_fitness
    assert np.array_equal(pa.best_x, pb.best_x)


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
    foa = fofly.algorithms.make("foa", problem, pop_size=6, max_iter=3)
    X = foa.ask()
    foa.tell(X, problem.evaluate(X))
    assert foa.step_fused(fit) is None  # no compiled iteration


def test_the_fused_path_counts_as_the_tells_would():
    problem = fofly.make("YuMiIK")
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=6, max_iter=3, seed=0, runs=3)
    X = algo.ask()
    algo.tell(X, problem.evaluate(X))
    X, F = algo.step_fused(problem.compiled_fitness())
    assert X.shape == (6, 3, problem.dim) and F.shape == (6, 3)
    assert algo.nit == 1 and algo.ntold == 7 and algo.nfev.tolist() == [12, 12, 12]
    assert np.array_equal(F, problem.evaluate(X))  # the kernel's bits are evaluate's


def test_a_budget_in_evaluations_keeps_the_ask_tell_path(monkeypatch):
    kw = dict(pop_size=6, max_evals=50, seed=[1, 2], runs=2)
    pa, a = _pair(monkeypatch, True, **kw)
    pb, b = _pair(monkeypatch, False, **kw)
    assert (a.nfev <= 50).all() and np.array_equal(a.nfev, b.nfev)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.history, b.history)
    assert pa.nfev == pb.nfev
