"""The position probe (fofly.ik.probe): targets inside the reach bound whose position is out of
the workspace are given up early; reachable ones keep their answers (issue 18)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.arms import TWO_PI_URDF

import fofly.ik
import fofly.robots as robots
from fofly.errors import ArgumentTypeError, ArgumentValueError
from fofly.ik.mask import parse_mask, parse_tolerances
from fofly.ik.probe import PROBE_AFTER, PROBE_ATTEMPTS, probe_mask, probe_tol
from fofly.ik.solver import reach_ball

TOL = dict(pos_tol=1e-6, rot_tol=1e-6)


@pytest.fixture(scope="module")
def ur():
    return robots.from_urdf(TWO_PI_URDF, "tool0")


@pytest.fixture(scope="module")
def holes(ur):
    """Poses whose positions lie inside the reach bound, below the base, where the arm (1.0 m
    from its shoulder at most) cannot reach: 2,000 position-only restarts fail on each."""
    T = ur.pose(ur.random_joints(np.random.default_rng(3), 4))
    T[:, :3, 3] = [[0.0, 0.0, -1.1], [0.2, -0.1, -1.05], [-0.3, 0.3, -1.0], [0.0, 0.5, -1.0]]
    centre, radius = reach_ball(ur)
    assert np.all(np.linalg.norm(T[:, :3, 3] - centre, axis=1) < radius)
    check = fofly.ik.solve(ur, T, mask="position", restarts=2000, seed=4, position_probe=False)
    assert not check.success.any()
    return T


def test_a_position_out_of_the_workspace_is_given_up_early(solve, ur, holes):
    res = solve(ur, holes, restarts=64, seed=0, **TOL)
    assert not res.success.any()
    np.testing.assert_array_equal(res.attempts, PROBE_AFTER)
    assert np.all(res.fk_evaluations <= (PROBE_AFTER + PROBE_ATTEMPTS) * 51)
    assert np.all(np.isfinite(res.joints[:, 0])) and np.isfinite(res.position_error[:, 0]).all()
    J = res.joints[:, 0]
    assert np.all((J >= ur.lower) & (J <= ur.upper))  # its best attempt, within the limits
    full = solve(ur, holes, restarts=64, seed=0, position_probe=False, **TOL)
    np.testing.assert_array_equal(full.attempts, 64)  # without the probe: every restart
    one = fofly.ik.solve(ur, holes[0], restarts=64, seed=0, **TOL)  # the single-target path
    assert not one.success[0] and one.attempts[0] == PROBE_AFTER


def test_reachable_targets_keep_their_answers(solve):
    arm = robots.make("yumi-left")  # the arm whose hard targets need the most attempts
    rng = np.random.default_rng(5)
    lo, hi = arm.lower, arm.upper
    u = rng.random((30, 7))
    Q = np.where(rng.random((30, 7)) < 0.5, lo + 0.05 * u * (hi - lo), hi - 0.05 * u * (hi - lo))
    T = arm.pose(Q)  # every joint within 5 % of a limit
    on = solve(arm, T, pos_tol=1e-2, seed=1)
    off = solve(arm, T, pos_tol=1e-2, seed=1, position_probe=False)
    np.testing.assert_array_equal(on.success, off.success)
    np.testing.assert_array_equal(on.joints, off.joints)
    if on.settings["engine"] == "numba":  # (the array engine counts the attempts it launched)
        np.testing.assert_array_equal(on.attempts, off.attempts)
    probed = on.fk_evaluations != off.fk_evaluations  # its position probe ran, and passed
    assert probed.any() and np.all(off.attempts[probed] > PROBE_AFTER)


def test_an_orientation_out_of_reach_keeps_its_budget(solve):
    planar = robots.from_dh([(0, 0, 0.3, 0, -2.6, 2.6), (0, 0, 0.25, 0, -2.8, 2.8)])
    T = planar.pose(np.array([[0.4, 0.9], [-0.3, 1.2]]))
    tilt = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # about x: out of the plane
    T[:, :3, :3] = T[:, :3, :3] @ tilt
    res = solve(planar, T, restarts=20, seed=0)
    assert not res.success.any()
    np.testing.assert_array_equal(res.attempts, 20)  # the position is reachable: no give-up


def test_the_probe_is_seeded_batch_invariant_and_engine_independent(ur, holes):
    rng = np.random.default_rng(6)
    T = np.concatenate([ur.pose(ur.random_joints(rng, 6)), holes])[[0, 6, 1, 2, 7, 3, 8, 4, 9, 5]]
    a = fofly.ik.solve(ur, T, seed=2, engine="numba", **TOL)
    b = fofly.ik.solve(ur, T, seed=2, engine="array", **TOL)
    c = fofly.ik.solve(ur, T[3:6], seed=[2, 2, 2], engine="numba", **TOL)
    d = fofly.ik.solve(ur, T[:5], seed=2, engine="numba", **TOL)
    np.testing.assert_array_equal(a.success, b.success)
    gone = ~a.success  # given up: the same attempts and evaluations in both engines
    np.testing.assert_array_equal(a.attempts[gone], b.attempts[gone])
    np.testing.assert_array_equal(a.fk_evaluations[gone], b.fk_evaluations[gone])
    np.testing.assert_allclose(a.joints, b.joints, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.joints[:5], d.joints)
    e = fofly.ik.solve(ur, T[4], seed=2, **TOL)  # seed[k]: target 0 of a call of its own
    np.testing.assert_array_equal(c.joints[1], e.joints[0])
    assert a.success.sum() == 6 and not c.success[1]
    many = fofly.ik.solve(ur, T, seed=2, num_solutions=4, engine="numba", **TOL)
    many_a = fofly.ik.solve(ur, T, seed=2, num_solutions=4, engine="array", **TOL)
    np.testing.assert_array_equal(many.n_solutions, many_a.n_solutions)
    np.testing.assert_array_equal(many.attempts[~many.success], PROBE_AFTER)


def test_which_masks_probe_and_the_argument():
    assert probe_mask(None).describe() == "position"
    assert probe_mask(parse_mask("xyz+z-axis")) is not None
    assert probe_mask(parse_mask((1, 1, 1, 1, 1, 0))) is not None
    assert probe_mask(parse_mask("position")) is None  # its own probe
    assert probe_mask(parse_mask((1, 0, 1, 1, 1, 1))) is None  # a position axis free
    assert probe_mask(parse_tolerances((1e-3,) * 6, parse_mask(None))) is None
    arm = robots.make("kuka-iiwa14")
    with pytest.raises(ArgumentTypeError, match="position_probe must be a bool"):
        fofly.ik.solve(arm, arm.pose(np.zeros(7)), position_probe="yes")
    with pytest.raises(ArgumentTypeError, match="position_probe must be a bool"):
        fofly.ik.solve(arm, arm.pose(np.zeros((2, 7))), position_probe=1.5)
    with pytest.raises(ArgumentValueError, match="position_probe must be an integer >= 0"):
        fofly.ik.solve(arm, arm.pose(np.zeros(7)), position_probe=-1)


def test_the_probe_takes_a_number_of_attempts(solve, ur, holes):
    short = solve(ur, holes, restarts=64, seed=0, position_probe=4, **TOL)
    full = solve(ur, holes, restarts=64, seed=0, **TOL)
    assert not short.success.any() and np.all(short.attempts == PROBE_AFTER)
    assert np.all(short.fk_evaluations < full.fk_evaluations)  # 4 probe attempts, not 20
    assert short.settings["position_probe"] == 4
    assert full.settings["position_probe"] == PROBE_ATTEMPTS
    none = solve(ur, holes[:1], restarts=8, seed=0, position_probe=0, **TOL)
    assert none.attempts[0] == 8 and none.settings["position_probe"] == 0


def test_a_tolerance_below_what_float64_resolves_gives_no_reachable_position_up(solve, ur):
    """pos_tol=1e-300: no attempt converges, but the probe's tolerance has a floor
    (PROBE_TOL_FLOOR of the arm's size): the positions pass it and keep their restarts."""
    T = ur.pose(ur.random_joints(np.random.default_rng(7), 3))
    res = solve(ur, T, pos_tol=1e-300, rot_tol=1e-300, restarts=12, seed=0)
    assert not res.success.any()
    np.testing.assert_array_equal(res.attempts, 12)
    assert probe_tol(ur, 1e-300) > 1e-12 and probe_tol(ur, 1e-5) == 1e-5
