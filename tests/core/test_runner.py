"""fofly.minimize: inputs, the OptimizeResult, history, callbacks, batched runs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy.optimize import OptimizeResult

import fofly
from fofly.algorithms.hmfoa import HMFOA


def test_result_fields_for_one_run():
    res = fofly.minimize("Sphere", "hmfoa", pop_size=8, max_iter=20, seed=0)
    assert isinstance(res, OptimizeResult)
    assert res.x.shape == (30,) and isinstance(res.fun, float)
    assert res.nit == 20 and res.nfev == 8 * 21
    assert res.success and res.message == "max_iter = 20 iterations completed"
    assert res.history.shape == (21,)
    assert res.history[-1] == res.fun
    assert (np.diff(res.history) <= 0).all()  # best-so-far never rises
    assert isinstance(res.algorithm, HMFOA) and res.problem.name == "Sphere"
    assert res.problem.evaluate(res.x) == res.fun


def test_history_index_0_is_after_the_initialisation():
    problem = fofly.make("Sphere", dim=4)
    res = fofly.minimize(problem, "lgms-foa", pop_size=5, max_iter=3, seed=1)
    algo = fofly.algorithms.make("lgms-foa", problem, pop_size=5, max_iter=3, seed=1)
    X = algo.ask()  # the incumbent
    algo.tell(X, problem.evaluate(X))
    X = algo.ask()  # generation 0
    algo.tell(X, problem.evaluate(X))
    assert res.history[0] == algo.best_f


def test_runs_give_per_run_arrays_equal_to_single_runs():
    seeds = [4, 5, 6]
    res = fofly.minimize("Rastrigin", "foa", pop_size=10, max_iter=30, seed=seeds, runs=3)
    assert res.x.shape == (3, 30) and res.fun.shape == (3,)
    assert res.nit.tolist() == [30] * 3 and res.nfev.tolist() == [310] * 3
    assert res.history.shape == (3, 31)
    for k, s in enumerate(seeds):
        one = fofly.minimize("Rastrigin", "foa", pop_size=10, max_iter=30, seed=[s])
        assert one.fun == res.fun[k]
        assert np.array_equal(one.history, res.history[k])


@pytest.mark.parametrize(
    "env",
    [
        lambda: "Griewank",
        lambda: "fofly/Griewank-v0",
        lambda: fofly.make("Griewank"),
        lambda: gym.make("fofly/Griewank-v0"),
    ],
    ids=["name", "id", "problem", "gym-env"],
)
def test_problem_forms(env):
    res = fofly.minimize(env(), "sfoa", pop_size=6, max_iter=4, seed=3)
    ref = fofly.minimize(fofly.make("Griewank"), "sfoa", pop_size=6, max_iter=4, seed=3)
    assert res.fun == ref.fun and res.problem.name == "Griewank"


def test_algorithm_forms():
    p = fofly.make("Sphere", dim=5)
    by_name = fofly.minimize(p, "hmfoa", pop_size=6, max_iter=5, seed=2, rand3="scalar")
    by_class = fofly.minimize(p, HMFOA, pop_size=6, max_iter=5, seed=2, rand3="scalar")
    inst = HMFOA(p, pop_size=6, max_iter=5, seed=2, rand3="scalar")
    by_instance = fofly.minimize(p, inst)
    assert by_name.fun == by_class.fun == by_instance.fun
    assert by_instance.algorithm is inst


def test_callback_gets_each_iteration_and_can_stop():
    seen = []

    def cb(intermediate_result):
        seen.append((intermediate_result.nit, intermediate_result.fun))
        return intermediate_result.nit == 4

    res = fofly.minimize("Sphere", "ifoa", pop_size=6, max_iter=50, seed=0, callback=cb)
    assert [n for n, _ in seen] == [1, 2, 3, 4]
    assert not res.success and res.nit == 4
    assert res.message == "stopped by the callback after 4 iteration(s)"
    assert res.history.shape == (5,) and res.history[-1] == seen[-1][1]


def test_callback_stop_iteration_stops_too():
    def cb(intermediate_result):
        if intermediate_result.nit >= 2:
            raise StopIteration

    res = fofly.minimize("Sphere", "hmfoa", pop_size=6, max_iter=50, seed=0, runs=2, callback=cb)
    assert not res.success and res.nit.tolist() == [2, 2]
    assert res.fun.shape == (2,)


def test_minimize_continues_a_resumed_instance():
    p = fofly.make("Ackley", dim=4)
    full = fofly.minimize(p, "hmfoa", pop_size=6, max_iter=12, seed=5)
    first = fofly.minimize(
        p, "hmfoa", pop_size=6, max_iter=12, seed=5, callback=lambda r: r.nit == 7
    )
    resumed = HMFOA(p, pop_size=6, max_iter=12, seed=0)
    resumed.load_state_dict(first.algorithm.state_dict())
    rest = fofly.minimize(p, resumed)
    assert rest.fun == full.fun and rest.nit == 12
    assert np.array_equal(rest.history, full.history[7:])


def test_minimize_tells_a_pending_ask_of_a_restored_state():
    p = fofly.make("Ackley", dim=4)
    full = fofly.minimize(p, "foa", pop_size=6, max_iter=6, seed=5)
    algo = fofly.algorithms.make("foa", p, pop_size=6, max_iter=6, seed=5)
    X = algo.ask()
    algo.tell(X, p.evaluate(X))
    algo.ask()  # pending
    other = fofly.algorithms.make("foa", p, pop_size=6, max_iter=6, seed=1)
    other.load_state_dict(algo.state_dict())
    assert fofly.minimize(p, other).fun == full.fun


def test_bad_arguments():
    with pytest.raises(fofly.UnknownNameError, match="unknown problem 'Spere'; known: "):
        fofly.minimize("Spere", "hmfoa")
    with pytest.raises(LookupError, match=r"unknown algorithm 'hmfo'; known: .*hmfoa"):
        fofly.minimize("Sphere", "hmfo")
    with pytest.raises(TypeError, match="env_or_id must be a fofly problem"):
        fofly.minimize(np.zeros(3), "hmfoa")
    with pytest.raises(TypeError, match="algorithm must be a registry name"):
        fofly.minimize("Sphere", 42)
    inst = HMFOA(fofly.make("Sphere"), max_iter=3)
    with pytest.raises(TypeError, match=r"already an instance; .*\['max_iter'\]"):
        fofly.minimize("Sphere", inst, max_iter=5)
    with pytest.raises(TypeError, match="callback must be callable"):
        fofly.minimize("Sphere", "foa", max_iter=2, callback=3)
    with pytest.raises(TypeError, match=r"unknown hyper-parameter\(s\) \['omega'\]"):
        fofly.minimize("Sphere", "foa", omega=0.3)
