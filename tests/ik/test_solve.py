"""fofly.ik.solve: limits, seeds, batch invariance, unreachable targets, bad input (issue 11)."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch
from helpers.arms import SLIDER_URDF

import fofly.ik
import fofly.robots as robots
from fofly.errors import ArgumentTypeError, ArgumentValueError, UnknownNameError
from fofly.paper import IK_TARGET

TOL = dict(pos_tol=1e-2, rot_tol=1e-5)  # yumi-left is in mm: 1e-2 mm = 1e-5 m


@pytest.fixture(scope="module")
def arm():
    return robots.make("yumi-left")


@pytest.fixture(scope="module")
def targets(arm):
    q = arm.random_joints(np.random.default_rng(0), 12)
    return arm.pose(q)


def _inside(arm, J):
    ok = ~np.isnan(J[..., 0])
    return bool(np.all((J[ok] >= arm.lower) & (J[ok] <= arm.upper)))


def test_solves_reachable_targets_within_tolerance_and_limits(solve, arm, targets):
    res = solve(arm, targets, seed=0, **TOL)
    assert res.joints.shape == (12, 1, 7) and res.success.shape == (12,)
    assert res.success.all() and (res.n_solutions == 1).all()
    assert np.all(res.position_error <= 1e-2) and np.all(res.orientation_error <= 1e-5)
    assert _inside(arm, res.joints)
    pos, rot = arm.pose_error(res.joints[:, 0], targets)  # the public check agrees
    assert np.all(pos <= 1e-2) and np.all(rot <= 1e-5)
    assert np.all(res.iterations >= 0) and np.all(res.fk_evaluations >= res.attempts)


def test_limits_hold_for_every_row_also_unconverged(solve, arm):
    far = np.eye(4)
    far[:3, 3] = [5000.0, 0.0, 0.0]  # 5 m away: unreachable
    res = solve(arm, np.stack([far, far]), seed=1, restarts=3, max_iter=20, **TOL)
    assert not res.success.any() and (res.n_solutions == 0).all()
    assert np.isfinite(res.joints[:, 0]).all() and _inside(arm, res.joints)
    assert np.all(res.position_error[:, 0] > 1000.0)  # its best errors are reported
    # a warm start outside the limits is projected, not returned outside
    res = solve(arm, IK_TARGET, x0=np.full(7, 9.0), restarts=0, max_iter=5, **TOL)
    assert _inside(arm, res.joints) and np.isfinite(res.joints[0, 0]).all()


def test_same_seed_same_solutions_and_batch_equals_alone(solve, arm, targets):
    T = targets[:5]
    a = solve(arm, T, seed=[10, 11, 12, 13, 14], **TOL)
    b = solve(arm, T, seed=[10, 11, 12, 13, 14], **TOL)
    np.testing.assert_array_equal(a.joints, b.joints)
    for k in range(5):
        alone = solve(arm, T[k], seed=10 + k, **TOL)
        np.testing.assert_array_equal(alone.joints[0], a.joints[k])
    # with one seed, target k draws from stream k: a prefix of the batch is unchanged
    c = solve(arm, T, seed=3, **TOL)
    d = solve(arm, T[:2], seed=3, **TOL)
    np.testing.assert_array_equal(c.joints[:2], d.joints)
    e = solve(arm, T, seed=4, **TOL)
    assert not np.array_equal(c.joints, e.joints)


def test_num_solutions_are_distinct_and_nearest_orders_them(solve, arm, targets):
    res = solve(arm, targets[:3], num_solutions=4, seed=2, **TOL)
    assert res.joints.shape == (3, 4, 7)
    for k in range(3):
        m = int(res.n_solutions[k])
        assert m >= 2
        J = res.joints[k, :m]
        d = np.abs(J[:, None] - J[None]).max(-1) + np.eye(m) * 1e9
        assert d.min() >= 0.1
        assert np.all(res.position_error[k, :m] <= 1e-2)
        assert np.isnan(res.joints[k, m:]).all()
    ref = np.zeros(7)
    near = solve(arm, targets[:3], num_solutions=4, seed=2, nearest=ref, **TOL)
    for k in range(3):
        m = int(near.n_solutions[k])
        assert m == 4
        dist = np.linalg.norm(near.joints[k, :m] - ref, axis=-1)
        assert np.all(np.diff(dist) >= 0)
        plain = np.sort(np.linalg.norm(res.joints[k, :m] - ref, axis=-1))
        # nearest searches a larger pool (fofly.ik.solver.NEAREST_POOL) from the reference:
        # its closest solution is at least as close, and the S it keeps are closer overall
        assert dist[0] <= plain[0] and dist.sum() < plain.sum()


def test_time_limit_is_honoured(solve, arm):
    # a reachable pose asked to 1e-300: no attempt converges (a target beyond the arm's
    # reach would be given up after one attempt, tests/ik/test_budgets.py)
    hard = arm.pose(np.full(7, 0.2))
    solve(arm, arm.pose(np.zeros(7)), **TOL)  # the engine loaded (numba: or compiled) first
    t0 = time.perf_counter()
    res = solve(
        arm, np.stack([hard] * 50), restarts=10_000, time_limit=0.2, pos_tol=1e-300,
        rot_tol=1e-300,
    )  # fmt: skip
    assert time.perf_counter() - t0 < 2.0 and res.timed_out and not res.success.any()
    assert _inside(arm, res.joints)


def test_eq25_target_reaches_the_paper_fitness_floor(solve, arm):
    problem = fofly.make("YuMiIK")
    for seed in range(3):
        res = solve(arm, IK_TARGET, pos_tol=1e-3, rot_tol=1e-6, seed=seed)
        assert res.success[0]
        q = fofly.ik.refine_paper_fitness(arm, res.joints[0, 0], IK_TARGET)
        assert np.all((q >= arm.lower) & (q <= arm.upper))
        f = float(problem.evaluate(q))
        assert f <= 1.5e-10, (seed, f)
        assert f <= float(problem.evaluate(res.joints[0, 0]))


def test_torch_targets_run_in_torch_and_give_torch_joints(arm, targets):
    T = targets[:4]
    res = fofly.ik.solve(arm, torch.from_numpy(T), seed=0, **TOL)
    assert isinstance(res.joints, torch.Tensor) and res.joints.device.type == "cpu"
    assert isinstance(res.position_error, torch.Tensor)
    J = res.joints.numpy()
    assert res.success.all() and _inside(arm, J)
    pos, rot = arm.pose_error(J[:, 0], T)
    assert np.all(pos <= 1e-2) and np.all(rot <= 1e-5)
    again = fofly.ik.solve(arm, torch.from_numpy(T), seed=0, **TOL)
    np.testing.assert_array_equal(again.joints.numpy(), J)
    batch = fofly.ik.solve(arm, torch.from_numpy(T), seed=[5, 6, 7, 8], **TOL)
    for k in range(4):
        alone = fofly.ik.solve(arm, torch.from_numpy(T[k]), seed=5 + k, **TOL)
        np.testing.assert_array_equal(alone.joints.numpy()[0], batch.joints.numpy()[k])


def test_robot_by_name_and_bad_input(arm):
    res = fofly.ik.solve("yumi-left", IK_TARGET, seed=0, **TOL)
    assert res.success[0]
    with pytest.raises(UnknownNameError, match="no-such-arm"):
        fofly.ik.solve("no-such-arm", IK_TARGET)
    bad = np.array(IK_TARGET, dtype=float)
    bad[0, 0] = 3.0
    with pytest.raises(ArgumentValueError, match="targets is not a rigid transform"):
        fofly.ik.solve(arm, bad)
    nan = np.array(IK_TARGET, dtype=float)
    nan[1, 3] = np.nan
    with pytest.raises(ArgumentValueError, match=r"targets\[1\] must be finite"):
        fofly.ik.solve(arm, np.stack([np.eye(4), nan]))
    with pytest.raises(ArgumentValueError, match="targets must have shape"):
        fofly.ik.solve(arm, np.eye(3))
    with pytest.raises(ArgumentValueError, match="num_solutions"):
        fofly.ik.solve(arm, IK_TARGET, num_solutions=0)
    for name in ("pos_tol", "rot_tol"):
        with pytest.raises(ArgumentValueError, match=name):
            fofly.ik.solve(arm, IK_TARGET, **{name: 0.0})
        with pytest.raises(ArgumentValueError, match=name):
            fofly.ik.solve(arm, IK_TARGET, **{name: -1e-3})
    with pytest.raises(ArgumentValueError, match="x0 must have shape"):
        fofly.ik.solve(arm, IK_TARGET, x0=np.zeros(6))
    with pytest.raises(ArgumentTypeError, match="max_iter"):
        fofly.ik.solve(arm, IK_TARGET, max_iter=2.5)
    with pytest.raises(ArgumentValueError, match="seed as a sequence"):
        fofly.ik.solve(arm, np.stack([np.eye(4)] * 2), seed=[1, 2, 3])


def test_global_stage_seeds_the_local_solver(solve, arm, targets):
    res = solve(
        arm, targets[:2], global_stage="hmfoa", global_options=dict(pop_size=10, max_iter=5),
        seed=0, **TOL,
    )  # fmt: skip
    assert res.success.all() and res.settings["global_fk_evaluations"] > 0
    with pytest.raises(ArgumentTypeError, match="global_stage"):
        solve(arm, IK_TARGET, global_stage=3)


GLOBAL = dict(
    global_stage="hmfoa", global_options={"pop_size": 10, "max_iter": 5}, restarts=0, max_iter=3
)


def test_global_stage_with_a_seed_list_repeats_and_is_batch_invariant(solve, arm, targets):
    # the global stage seeds target k from the target's own stream, not from fresh entropy
    T = targets[:3]
    a = solve(arm, T, seed=[1, 2, 3], **GLOBAL)
    b = solve(arm, T, seed=[1, 2, 3], **GLOBAL)
    np.testing.assert_array_equal(a.joints, b.joints)
    for k in range(3):
        alone = solve(arm, T[k], seed=[1 + k], **GLOBAL)
        np.testing.assert_array_equal(alone.joints[0], a.joints[k])
        np.testing.assert_array_equal(solve(arm, T[k], seed=1 + k, **GLOBAL).joints, alone.joints)
    # the global stage's point is attempt 0 here (restarts=0): it depends on the seed
    assert not np.array_equal(solve(arm, T, seed=[4, 2, 3], **GLOBAL).joints[0], a.joints[0])


def test_global_stage_with_one_seed_is_a_prefix_and_repeats(solve, arm, targets):
    T = targets[:3]
    for seed in (5, np.random.SeedSequence(5)):
        a = solve(arm, T, seed=seed, **GLOBAL)
        np.testing.assert_array_equal(solve(arm, T, seed=seed, **GLOBAL).joints, a.joints)
        np.testing.assert_array_equal(solve(arm, T[:2], seed=seed, **GLOBAL).joints, a.joints[:2])
    # a seed of None is drawn once and recorded: the recorded entropy gives the same result
    c = solve(arm, T, seed=None, **GLOBAL)
    again = solve(arm, T, seed=c.settings["seed_entropy"], **GLOBAL)
    np.testing.assert_array_equal(again.joints, c.joints)


def test_a_generator_seed_is_accepted_and_gives_new_numbers_per_call(solve, arm, targets):
    T = targets[:2]
    g = np.random.default_rng(9)
    a = solve(arm, T, seed=g, restarts=2, max_iter=3)
    b = solve(arm, T, seed=g, restarts=2, max_iter=3)
    assert not np.array_equal(a.joints, b.joints)
    # a Generator stands for the SeedSequence it spawns: fresh generators repeat
    c = solve(arm, T, seed=np.random.default_rng(9), restarts=2, max_iter=3)
    np.testing.assert_array_equal(c.joints, a.joints)
    with pytest.raises(ArgumentTypeError, match=r"seed\[1\] must be"):
        solve(arm, T, seed=[1, 2.5])
    with pytest.raises(ArgumentValueError, match="seed must be non-negative"):
        solve(arm, T, seed=-3)


def test_a_urdf_arm_in_metres_with_a_prismatic_joint(solve):
    slider = robots.from_urdf(SLIDER_URDF, "tool")  # 3 joints: the joint-space (n < 6) system
    q = slider.random_joints(np.random.default_rng(4), 20)
    res = solve(slider, slider.pose(q), seed=0)  # default tolerances: 1e-5 m
    assert res.success.all() and _inside(slider, res.joints)
    assert np.all(res.position_error <= 1e-5) and np.all(res.orientation_error <= 1e-5)
