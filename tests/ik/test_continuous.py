"""Continuous (unbounded revolute) joints in fofly.ik.solve, on both engines: starts over one
turn, steps not projected, solutions wrapped to (-pi, pi] (or the turn nearest ``nearest``),
the bounded joints within their limits, distinctness on the circle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.arms import CONTINUOUS_SLIDER_URDF, CONTINUOUS_URDF

import fofly.ik
import fofly.robots as robots
from fofly.ik import compiled
from fofly.ik.lm import wrap_turn
from fofly.ik.selection import CONVERGED, select

TOL = dict(pos_tol=1e-6, rot_tol=1e-6)


@pytest.fixture(scope="module", params=["ur-like", "slider"])
def arm(request):
    if request.param == "ur-like":
        return robots.from_urdf(CONTINUOUS_URDF, "tool0")
    return robots.from_urdf(CONTINUOUS_SLIDER_URDF, "tool", name="slider")


@pytest.fixture(scope="module")
def targets(arm):
    """Poses of joint vectors whose continuous joints lie several turns out."""
    rng = np.random.default_rng(7)
    q = arm.random_joints(rng, 8)
    q[:, arm.continuous] += 2 * math.pi * rng.integers(-3, 4, (8, int(arm.continuous.sum())))
    return arm.pose(q)


def _check_solutions(arm, res, nearest=None):
    ok = ~np.isnan(res.joints[..., 0])
    J = res.joints[ok]
    bounded = ~arm.continuous
    assert np.all((J[:, bounded] >= arm.lower[bounded]) & (J[:, bounded] <= arm.upper[bounded]))
    C = J[:, arm.continuous]
    if nearest is None:
        assert np.all((C > -math.pi) & (C <= math.pi))
    else:
        assert np.all(np.abs(C - nearest[arm.continuous]) <= math.pi)


def test_a_continuous_joint_loads_unbounded_and_its_limit_is_ignored():
    arm = robots.from_urdf(CONTINUOUS_URDF, "tool0")
    np.testing.assert_array_equal(arm.continuous, [True, False, False, True, False, True])
    # joint1 carries <limit lower="-1" upper="1">: URDF ignores it on a continuous joint
    np.testing.assert_array_equal(arm.lower[arm.continuous], -math.pi)
    np.testing.assert_array_equal(arm.upper[arm.continuous], math.pi)
    np.testing.assert_array_equal(arm.lower[~arm.continuous], [-2.5, -2.8, -2.5])
    q = arm.random_joints(np.random.default_rng(0), 50)
    np.testing.assert_allclose(arm.fk(q), arm.fk_reference(q).numpy(), rtol=0, atol=1e-12)
    shifted = q.copy()
    shifted[:, 0] += 4 * math.pi  # a turn is a turn
    np.testing.assert_allclose(arm.fk(shifted), arm.fk(q), rtol=0, atol=1e-12)
    again = robots.from_urdf(arm.to_urdf(), "tool0")  # written back as continuous
    assert 'type="continuous"' in arm.to_urdf()
    np.testing.assert_array_equal(again.fk(q), arm.fk(q))


def test_solutions_are_wrapped_and_bounded_joints_stay_within_limits(solve, arm, targets):
    res = solve(arm, targets, num_solutions=2, seed=3, **TOL)
    assert res.success.all()
    assert np.all(res.position_error[:, 0] <= 1e-6)
    _check_solutions(arm, res)
    # solutions distinct on the circle: no two of a target within min_distance modulo 2 pi
    for k in range(len(targets)):
        m = int(res.n_solutions[k])
        d = np.abs(res.joints[k, :m, None] - res.joints[k, None, :m])
        d[..., arm.continuous] = np.minimum(
            d[..., arm.continuous], 2 * math.pi - d[..., arm.continuous]
        )
        assert (d.max(-1) + np.eye(m) * 9).min() >= 0.1


def test_same_seed_same_solutions_and_batch_equals_alone(solve, arm, targets):
    T = targets[:4]
    a = solve(arm, T, seed=[5, 6, 7, 8], **TOL)
    b = solve(arm, T, seed=[5, 6, 7, 8], **TOL)
    np.testing.assert_array_equal(a.joints, b.joints)
    for k in range(4):
        alone = solve(arm, T[k], seed=5 + k, **TOL)
        np.testing.assert_array_equal(alone.joints[0], a.joints[k])


def test_nearest_puts_a_continuous_joint_on_the_nearest_turn(solve, arm, targets):
    ref = (arm.lower + arm.upper) / 2
    ref[arm.continuous] = [7.0, -9.0, 20.0][: int(arm.continuous.sum())]
    res = solve(arm, targets[:4], seed=1, nearest=ref, **TOL)
    assert res.success.all()
    _check_solutions(arm, res, nearest=ref)
    p, r = arm.pose_error(res.joints[:, 0], targets[:4])
    assert np.all(p <= 1e-6) and np.all(r <= 1e-6)
    # x0 does the same when no nearest is given
    res = solve(arm, targets[:4], seed=1, x0=ref, **TOL)
    _check_solutions(arm, res, nearest=ref)


def test_the_two_engines_agree_on_continuous_arms(arm, targets):
    a = fofly.ik.solve(arm, targets, seed=4, num_solutions=2, engine="numba", **TOL)
    b = fofly.ik.solve(arm, targets, seed=4, num_solutions=2, engine="array", **TOL)
    np.testing.assert_array_equal(a.n_solutions, b.n_solutions)
    np.testing.assert_allclose(a.joints, b.joints, rtol=0, atol=1e-9)


def test_the_wrap_is_the_same_in_both_engines_and_keeps_values_in_range():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-40, 40, 2000), [math.pi, -math.pi, 3 * math.pi, 0.0, -0.0]])
    cont = np.ones(1, bool)
    a = wrap_turn(x[:, None].copy(), cont)[:, 0]
    assert np.all((a > -math.pi) & (a <= math.pi))
    np.testing.assert_allclose(np.cos(a), np.cos(x), atol=1e-13)
    np.testing.assert_allclose(np.sin(a), np.sin(x), atol=1e-13)
    inside = (x > -math.pi) & (x <= math.pi)
    np.testing.assert_array_equal(a[inside], x[inside])  # values in range keep their bits
    assert a[-4] == math.pi  # -pi is pi
    b = x.copy()
    compiled._wrap(b, np.ones(b.size, np.bool_))
    np.testing.assert_array_equal(a, b)


def test_distinctness_of_a_continuous_joint_is_measured_on_the_circle():
    status = np.full((1, 2), CONVERGED, np.int8)
    joints = np.array([[[3.1, 0.0], [-3.1, 0.0]]])  # 0.083 rad apart across +-pi
    assert select(status, joints, 2, 0.1)[1][0] == 2
    assert select(status, joints, 2, 0.1, np.array([True, False]))[1][0] == 1
