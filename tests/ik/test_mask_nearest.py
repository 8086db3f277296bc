"""Partial-pose masks, nearest= (a pool searched from the reference, closest first, path
tracking without branch flips) and solutions modulo 2 pi, on both engines (issue 18)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.arms import TWO_PI_URDF

import fofly.ik
import fofly.robots as robots
from fofly.errors import ArgumentTypeError, ArgumentValueError
from fofly.ik.mask import parse_mask

TOL = dict(pos_tol=1e-6, rot_tol=1e-6)


@pytest.fixture(scope="module")
def panda():
    return robots.make("franka-panda")


@pytest.fixture(scope="module")
def ur():
    return robots.from_urdf(TWO_PI_URDF, "tool0")


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _inside(arm, J):
    ok = ~np.isnan(J[..., 0])
    return bool(np.all((J[ok] >= arm.lower) & (J[ok] <= arm.upper)))


def _wrong_orientation(arm, n, seed):
    """Reachable positions with orientations turned by 2.5 rad: most not reachable as poses."""
    rng = np.random.default_rng(seed)
    T = arm.pose(arm.random_joints(rng, n))
    for k in range(n):
        T[k, :3, :3] = _rot(rng.normal(size=3), 2.5) @ T[k, :3, :3]
    return T


def test_position_only_counts_only_the_position(solve, panda):
    T = _wrong_orientation(panda, 8, 1)
    full = solve(panda, T, restarts=32, seed=0, **TOL)
    res = solve(panda, T, mask="position", seed=0, **TOL)
    assert full.success.sum() < 8  # the whole poses are (mostly) out of reach
    assert res.success.all()
    assert np.all(res.position_error[:, 0] <= 1e-6)
    np.testing.assert_array_equal(res.orientation_error[:, 0], 0.0)
    p = panda.pose(res.joints[:, 0])[:, :3, 3]
    assert np.abs(p - T[:, :3, 3]).max() <= 1e-6
    assert _inside(panda, res.joints)
    assert res.settings["mask"] == "position"
    w = solve(panda, T, mask=[1, 1, 1, 0, 0, 0], seed=0, **TOL)  # rtb-style weights
    np.testing.assert_array_equal(w.joints, res.joints)


def test_free_axis_leaves_the_spin_about_the_tool_axis_free(solve, ur):
    rng = np.random.default_rng(2)
    T = ur.pose(ur.random_joints(rng, 4))
    res = solve(ur, T, mask="xyz+z-axis", num_solutions=4, min_distance=0.3, seed=0, **TOL)
    assert res.success.all() and _inside(ur, res.joints)
    spins = []
    for k in range(4):
        m = int(res.n_solutions[k])
        assert m >= 2
        M = ur.pose(res.joints[k, :m])
        assert np.abs(M[:, :3, 3] - T[k, :3, 3]).max() <= 1e-6
        cos_z = np.clip(M[:, :3, 2] @ T[k, :3, 2], -1, 1)
        assert np.all(np.arccos(cos_z) <= 2e-6)  # the tool axis is the target's
        x = M[:, :3, 0] @ T[k, :3, :2]  # tool x axis in the target's x-y plane
        spins.append(np.arctan2(x[:, 1], x[:, 0]))
    spread = [np.ptp(s) for s in spins]
    assert max(spread) > 0.1  # solutions differ in the angle about z, and all pass
    # a spun target is as good as the original under the axis mask
    Ts = T.copy()
    Ts[:, :3, :3] = T[:, :3, :3] @ _rot([0, 0, 1], 1.3)
    spun = solve(ur, Ts, mask="xyz+z-axis", seed=0, **TOL)
    assert spun.success.all()
    strict = solve(ur, Ts, seed=0, **TOL)
    assert np.all(strict.orientation_error[:, 0] <= 1e-6)  # (reachable as a pose too)


def test_masks_same_seed_same_solutions_and_batch_invariance(solve, panda):
    T = _wrong_orientation(panda, 6, 3)
    for mask in ("position", "xyz+z-axis", (1, 1, 1, 1, 1, 0)):
        a = solve(panda, T, mask=mask, num_solutions=2, seed=5, **TOL)
        b = solve(panda, T, mask=mask, num_solutions=2, seed=5, **TOL)
        c = solve(panda, T[2:4], mask=mask, num_solutions=2, seed=[5, 5], **TOL)
        np.testing.assert_array_equal(a.joints, b.joints)
        d = solve(panda, T[:3], mask=mask, num_solutions=2, seed=5, **TOL)
        np.testing.assert_array_equal(a.joints[:3], d.joints)
        assert _inside(panda, a.joints) and _inside(panda, c.joints)


def test_the_engines_agree_under_a_mask(panda):
    T = _wrong_orientation(panda, 6, 4)
    for mask in ("position", "xyz+z-axis", (1, 1, 1, 0.5, 0.5, 0)):
        a = fofly.ik.solve(panda, T, mask=mask, seed=1, engine="numba", **TOL)
        b = fofly.ik.solve(panda, T, mask=mask, seed=1, engine="array", **TOL)
        same = a.success & b.success
        assert same.sum() >= 4
        np.testing.assert_allclose(a.joints[same], b.joints[same], atol=1e-9)


def test_weighted_mask_frees_a_base_rotation_axis(solve, panda):
    rng = np.random.default_rng(6)
    T = panda.pose(panda.random_joints(rng, 4))
    Tz = T.copy()
    Tz[:, :3, :3] = _rot([0, 0, 1], 0.7) @ T[:, :3, :3]  # turned about the base z axis
    res = solve(panda, Tz, mask=(1, 1, 1, 1, 1, 0), seed=0, **TOL)
    assert res.success.all() and np.all(res.orientation_error[:, 0] <= 1e-6)


def test_bad_masks_are_refused():
    with pytest.raises(ArgumentValueError, match="mask"):
        parse_mask("orientation")
    with pytest.raises(ArgumentValueError, match="mask"):
        parse_mask([1, 1, 1])
    with pytest.raises(ArgumentValueError, match="mask"):
        parse_mask([1, 1, 1, -1, 0, 0])
    with pytest.raises(ArgumentTypeError, match="mask"):
        parse_mask(object())
    assert parse_mask(None).full and not parse_mask("position").full


# -- nearest --------------------------------------------------------------------------------


def test_nearest_starts_from_the_reference(solve, panda):
    q = panda.random_joints(np.random.default_rng(8), 1)[0]
    res = solve(panda, panda.pose(q), nearest=q, seed=0, **TOL)
    assert res.success[0]
    assert np.abs(res.joints[0, 0] - q).max() < 1e-6  # its first attempt: q itself


def test_nearest_moves_wide_joints_by_turns_toward_the_reference(solve, ur):
    q = np.array([-3.0, -1.0, 1.2, 2.5, 0.8, 0.2])
    ref = q + np.array([2 * math.pi, 0, 0, -2 * math.pi, 0, 0])
    res = solve(ur, ur.pose(q), nearest=ref, seed=0, **TOL)
    assert res.success[0]
    np.testing.assert_allclose(res.joints[0, 0], ref, atol=1e-6)
    assert _inside(ur, res.joints)


def _path(arm, q0, n):
    """A smooth closed Cartesian path through FK(q0): a tilted circle of 8 cm, the tool
    turning by up to 0.2 rad."""
    T0 = arm.pose(q0)
    out = []
    for i in range(n):
        t = 2 * math.pi * i / n
        T = T0.copy()
        T[:3, 3] += 0.08 * np.array([math.cos(t) - 1, math.sin(t), 0.3 * math.sin(2 * t)])
        T[:3, :3] = _rot([math.sin(t), 1 - math.cos(t) + 1e-9, 0], 0.2 * abs(math.sin(t / 2)))
        T[:3, :3] = T[:3, :3] @ T0[:3, :3]
        out.append(T)
    return np.array(out)


def _track(arm, path, q0, engine, nearest=True):
    prev, flips, sols = q0, 0, []
    for T in path:
        kw = dict(nearest=prev) if nearest else {}
        r = fofly.ik.solve(arm, T, seed=0, engine=engine, **kw, **TOL)
        assert r.success[0]
        q = r.joints[0, 0]
        flips += int(np.abs(q - prev).max() > 0.5)  # a branch flip: a joint jumps > 0.5 rad
        prev = q
        sols.append(q)
    assert _inside(arm, np.array(sols))
    return flips


@pytest.mark.parametrize("name", ["ur-2pi", "franka-panda"])
def test_tracking_a_path_with_nearest_gives_no_branch_flips(name, ur, panda):
    arm = ur if name == "ur-2pi" else panda
    rng = np.random.default_rng(2 if name == "ur-2pi" else 0)
    q0 = 0.7 * arm.random_joints(rng, 1)[0] + 0.3 * (arm.lower + arm.upper) / 2
    path = _path(arm, q0, 60)  # before nearest= searched from the reference: 11 flips on each
    assert _track(arm, path, q0, "numba") == 0
    assert _track(arm, path[:8], q0, "array") == 0  # the array engine, on a stretch


# -- modulo 2 pi ----------------------------------------------------------------------------


def test_solutions_on_a_2pi_arm_are_distinct_modulo_2pi(solve, ur):
    rng = np.random.default_rng(9)
    T = ur.pose(ur.random_joints(rng, 6))
    res = solve(ur, T, num_solutions=8, seed=0, **TOL)
    assert res.success.all() and _inside(ur, res.joints)
    for k in range(6):
        m = int(res.n_solutions[k])
        assert m >= 2
        J = res.joints[k, :m]
        d = np.abs(J[:, None] - J[None])
        d = np.fmod(d, 2 * math.pi)
        d = np.minimum(d, 2 * math.pi - d).max(-1) + np.eye(m) * 1e9
        assert d.min() >= 0.1  # no two are twins (equal modulo 2 pi)
    assert (res.n_solutions == 8).any()


def test_nearest_is_batch_invariant_and_seeded(solve, ur):
    rng = np.random.default_rng(10)
    T = ur.pose(ur.random_joints(rng, 5))
    ref = ur.random_joints(rng, 5)
    a = solve(ur, T, nearest=ref, num_solutions=2, seed=3, **TOL)
    b = solve(ur, T[1:4], nearest=ref[1:4], num_solutions=2, seed=[3, 3, 3], **TOL)
    c = solve(ur, T[:3], nearest=ref[:3], num_solutions=2, seed=3, **TOL)
    np.testing.assert_array_equal(a.joints[:3], c.joints)
    d = solve(ur, T, nearest=ref, num_solutions=2, seed=3, **TOL)
    np.testing.assert_array_equal(a.joints, d.joints)
    assert a.success.all() and b.success.all() and _inside(ur, a.joints)
    for k in range(5):  # closest first
        dist = np.linalg.norm(a.joints[k, : a.n_solutions[k]] - ref[k], axis=-1)
        assert np.all(np.diff(dist) >= 0)


def test_the_engines_agree_on_2pi_solutions_and_nearest(ur):
    rng = np.random.default_rng(11)
    T = ur.pose(ur.random_joints(rng, 4))
    for kw in (dict(num_solutions=8), dict(nearest=np.zeros(6), num_solutions=3)):
        a = fofly.ik.solve(ur, T, seed=2, engine="numba", **kw, **TOL)
        b = fofly.ik.solve(ur, T, seed=2, engine="array", **kw, **TOL)
        np.testing.assert_array_equal(a.n_solutions, b.n_solutions)
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-9)


# -- per-axis tolerances (TRAC-IK's bounds) ---------------------------------------------------
@pytest.fixture(scope="module")
def planar():
    """Two links in the x-y plane: a target off the plane is unreachable as a pose."""
    return robots.from_dh([(0, 0, 0.3, 0, -2.6, 2.6), (0, 0, 0.25, 0, -2.8, 2.8)])


def _off_plane(arm, Q, dz=0.05):
    T = arm.pose(np.asarray(Q, float))
    T[..., 2, 3] += dz  # along the target's own z axis (the base z: the arm is planar)
    return T


def test_a_loose_bound_on_one_axis_counts_as_met(solve, planar):
    T = _off_plane(planar, [[0.4, 0.9], [-0.3, 1.2], [1.0, -0.5]])
    plain = solve(planar, T, restarts=8, seed=0)
    assert not plain.success.any()  # 5 cm off the plane: unreachable with the defaults
    loose = solve(planar, T, tolerances=(0, 0, 0.06, 0, 0, 0), seed=0)
    assert loose.success.all() and loose.settings["mask"].startswith("tolerances")
    assert np.all(loose.position_error[:, 0] <= 1e-5) and np.all(loose.orientation_error <= 1e-5)
    M = planar.pose(loose.joints[:, 0])
    np.testing.assert_allclose(T[:, 2, 3] - M[:, 2, 3], 0.05, atol=1e-12)  # the z offset kept
    np.testing.assert_allclose(M[:, :2, 3], T[:, :2, 3], atol=1e-5)  # x, y reached
    tight = solve(planar, T, tolerances=(0, 0, 0.04, 0, 0, 0), restarts=8, seed=0)
    assert not tight.success.any()  # beyond the bound: the excess is the error
    np.testing.assert_allclose(tight.position_error[:, 0], 0.01, atol=1e-4)


def test_tolerances_same_seed_same_solutions_and_batch_invariance(solve, panda):
    T = _wrong_orientation(panda, 4, 8)
    bounds = (1e-3, 1e-3, 1e-3, 0.05, 0.05, np.inf)
    a = solve(panda, T, tolerances=bounds, seed=[3, 4, 5, 6], **TOL)
    b = solve(panda, T, tolerances=bounds, seed=[3, 4, 5, 6], **TOL)
    np.testing.assert_array_equal(a.joints, b.joints)
    for k in (1, 3):
        one = solve(panda, T[k], tolerances=bounds, seed=3 + k, **TOL)
        np.testing.assert_array_equal(one.joints[0], a.joints[k])
        np.testing.assert_array_equal(one.position_error[0], a.position_error[k])
    assert _inside(panda, a.joints)


def test_the_engines_agree_under_tolerances(panda):
    T = panda.pose(panda.random_joints(np.random.default_rng(9), 6))
    bounds = (2e-3, 2e-3, 2e-3, 0.02, 0.02, 0.02)
    a = fofly.ik.solve(panda, T, tolerances=bounds, seed=1, engine="numba", **TOL)
    b = fofly.ik.solve(panda, T, tolerances=bounds, seed=1, engine="array", **TOL)
    assert a.success.all() and b.success.all()
    np.testing.assert_allclose(a.joints, b.joints, atol=1e-9)


def test_bad_tolerances_are_refused(panda):
    T = panda.pose(np.zeros(7))
    for bad, match in [
        ((1, 2, 3), "6 values"),
        ((0, 0, 0, 0, 0, -1), ">= 0"),
        ((0, 0, 0, 0, np.nan, 0), ">= 0"),
    ]:
        with pytest.raises(ArgumentValueError, match=match):
            fofly.ik.solve(panda, T, tolerances=bad)
    with pytest.raises(ArgumentTypeError, match="tolerances must be 6 numbers"):
        fofly.ik.solve(panda, T, tolerances="loose")
    with pytest.raises(ArgumentValueError, match="cannot be combined"):
        fofly.ik.solve(panda, T, tolerances=(0,) * 6, mask="position")


# -- posture= (a redundant arm pulled toward a joint vector in the null space) ---------------
def test_posture_pulls_solutions_toward_it_and_keeps_the_tolerances(solve, panda):
    T = panda.pose(panda.random_joints(np.random.default_rng(11), 8))
    mid = (panda.lower + panda.upper) / 2
    free = solve(panda, T, seed=[1, 2, 3, 4, 5, 6, 7, 8], **TOL)
    pulled = solve(panda, T, seed=[1, 2, 3, 4, 5, 6, 7, 8], posture=mid, **TOL)
    assert free.success.all() and pulled.success.all() and _inside(panda, pulled.joints)
    assert np.all(pulled.position_error <= 1e-6) and np.all(pulled.orientation_error <= 1e-6)
    d_free = np.linalg.norm(free.joints[:, 0] - mid, axis=1)
    d_pulled = np.linalg.norm(pulled.joints[:, 0] - mid, axis=1)
    assert np.all(d_pulled <= d_free) and d_pulled.mean() < d_free.mean() - 0.05
    # batch-invariant and seeded: target 5 alone with its seed, twice
    for _ in range(2):
        one = solve(panda, T[5], seed=6, posture=mid, **TOL)
        np.testing.assert_array_equal(one.joints[0], pulled.joints[5])
