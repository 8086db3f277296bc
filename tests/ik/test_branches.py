"""num_solutions > 1 looks for a target's branches: lattice restarts, full-turn joints that
wrap across the ends of their ranges, and the cost of 8 solutions against one (issue 18)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.arms import PI_URDF, TWO_PI_URDF

import fofly.ik
import fofly.robots as robots
from fofly.ik import compiled
from fofly.ik.lm import Solver
from fofly.ik.sampling import (
    branch_flips,
    flip_start,
    lattice_points,
    lattice_steps,
    start_box,
    streams,
)
from fofly.ik.selection import circular_joints, full_turn_joints, joint_distance

TOL = dict(pos_tol=1e-6, rot_tol=1e-6)


@pytest.fixture(scope="module")
def ur2pi():
    return robots.from_urdf(TWO_PI_URDF, "tool0")


@pytest.fixture(scope="module")
def urpi():
    return robots.from_urdf(PI_URDF, "tool0")


def test_full_turn_joints(ur2pi, urpi):
    assert full_turn_joints(ur2pi).all() and full_turn_joints(urpi).all()
    assert not circular_joints(urpi).any()  # a range of exactly one turn: no 2 pi twins
    assert not full_turn_joints(robots.make("franka-panda")).any()
    yumi = robots.make("yumi-left")  # joints 4 and 6 span more than a turn
    np.testing.assert_array_equal(np.flatnonzero(full_turn_joints(yumi)), [3, 5])


def test_lattice_restarts_are_the_compiled_ones_and_spread_evenly(ur2pi):
    """The kernel's lattice_point is sampling.lattice_points, bit for bit; the first 8
    restarts of a full-turn arm fall in both halves of every joint's turn."""
    arm = robots.make("yumi-left")  # 2 full-turn joints, 5 in the growing box
    st = streams([4, 5], 2)
    r = np.arange(40)
    full = full_turn_joints(arm)
    lo, hi = start_box(arm, circular_joints(arm), 8)
    q = np.empty(arm.dof)
    box = (compiled.START_WIDTH, float(compiled.START_GROWTH))
    for k in range(2):
        ref = lattice_points(st, np.full(r.size, k), r, lo, hi, full)
        key = np.uint64(compiled.stream_key(np.array(st.keys[k]), st.index[k]))
        for i in r:
            compiled.lattice_point(key, i, lo, hi, box, lattice_steps(arm.dof), full, q)
            np.testing.assert_array_equal(q, ref[i])
        assert np.all((ref >= lo) & (ref <= hi))
    alpha = lattice_steps(6)
    assert np.all((alpha > 0) & (alpha < 1)) and np.unique(alpha).size == 6
    lo, hi = start_box(ur2pi, circular_joints(ur2pi), 8)
    u = (lattice_points(streams(0, 50), np.repeat(np.arange(50), 8), np.tile(r[:8], 50), lo, hi,
                        full_turn_joints(ur2pi)) - lo) / (hi - lo)  # fmt: skip
    halves = (u.reshape(50, 8, 6) > 0.5).sum(1)  # per target and joint: restarts in the top half
    assert halves.min() >= 2 and halves.max() <= 6  # iid draws: 0 or 8 in about 1 % of cases


def test_a_step_out_through_one_end_comes_back_a_turn_away(urpi):
    """Solver(wrap=): the step's value less or plus 2 pi where that is within the limits."""
    n = urpi.dof
    q = np.zeros((n, 1))
    q[0] = math.pi - 0.05  # joint 1 just below its upper limit
    T = urpi.pose(np.r_[-math.pi + 0.1, np.zeros(n - 1)])  # across the end, 0.15 rad away
    T34 = np.ascontiguousarray(T[None, :3, :].transpose(2, 1, 0))
    plain, wrap = Solver(urpi, T34), Solver(urpi, T34, wrap=full_turn_joints(urpi))
    tg, at = np.zeros(1, np.int64), np.zeros(1, np.int64)
    s0, s1 = plain.start(q.copy(), tg, at), wrap.start(q.copy(), tg, at)
    for _ in range(8):
        s0, s1 = plain.step(s0), wrap.step(s1)
    assert abs(s1.q[0, 0] - (-math.pi + 0.1)) < 1e-6 and s1.pos[0] < 1e-6  # reached
    assert s0.q[0, 0] <= math.pi and s0.pos[0] > 1e-3  # the plain projection: stuck at the end
    assert np.all((s1.q >= urpi.lower[:, None]) & (s1.q <= urpi.upper[:, None]))


def _branches(arm, T, seeds, circ):
    """Distinct solutions (modulo 2 pi on circ) per target over the calls of several seeds."""
    known = [[] for _ in T]
    for s in seeds:
        r = fofly.ik.solve(arm, T, num_solutions=8, seed=s, **TOL)
        for k in range(len(T)):
            for q in r.joints[k, : r.n_solutions[k]]:
                if all(joint_distance(q, p, circ).max() >= 0.1 for p in known[k]):
                    known[k].append(q)
    return np.array([len(x) for x in known])


@pytest.mark.parametrize("name", ["ur2pi", "urpi"])
def test_eight_solutions_find_the_branches_in_at_most_20x_one(name, ur2pi, urpi):
    arm = ur2pi if name == "ur2pi" else urpi
    T = arm.pose(arm.random_joints(np.random.default_rng(21), 60))
    one = fofly.ik.solve(arm, T, seed=1, **TOL)
    many = fofly.ik.solve(arm, T, seed=1, num_solutions=8, **TOL)
    assert many.success.all() and one.success.all()
    assert many.fk_evaluations.sum() <= 20 * one.fk_evaluations.sum()
    circ = circular_joints(arm) | full_turn_joints(arm)
    ref = _branches(arm, T, [1, 2, 3, 4], circ)  # seed 1's solutions and those of 3 others
    assert many.n_solutions.sum() >= 0.97 * ref.sum()
    J = many.joints
    ok = ~np.isnan(J[..., 0])
    assert np.all((J[ok] >= arm.lower) & (J[ok] <= arm.upper))


def test_branch_search_is_seeded_batch_invariant_and_engine_independent(urpi):
    T = urpi.pose(urpi.random_joints(np.random.default_rng(22), 5))
    a = fofly.ik.solve(urpi, T, num_solutions=8, seed=7, engine="numba", **TOL)
    b = fofly.ik.solve(urpi, T, num_solutions=8, seed=7, engine="array", **TOL)
    c = fofly.ik.solve(urpi, T[2:4], num_solutions=8, seed=[7, 7], engine="numba", **TOL)
    d = fofly.ik.solve(urpi, T[:3], num_solutions=8, seed=7, engine="numba", **TOL)
    np.testing.assert_array_equal(a.n_solutions, b.n_solutions)
    np.testing.assert_allclose(a.joints, b.joints, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.joints[:3], d.joints)
    e = fofly.ik.solve(urpi, T[3], num_solutions=8, seed=7, engine="numba", **TOL)
    np.testing.assert_array_equal(c.joints[1], e.joints[0])  # seed[k]: target 0 of its own call
    assert a.success.all() and a.n_solutions.min() >= 2


def test_a_flipped_start_is_the_kernels_and_a_spherical_wrist_flip_is_exact():
    """flip_start (numpy) and the kernel's _flip give the same bits; on a Puma-like arm
    (a spherical wrist) the flip about joint 5 is another solution of the same pose."""
    h, t = math.pi / 2, 2 * math.pi
    rows = [(0.67, 0, 0, h), (0, 0, 0.4318, 0), (0.15, 0, 0.0203, -h), (0.4318, 0, 0, h),
            (0, 0, 0, -h), (0.056, 0, 0, 0)]  # fmt: skip
    puma = robots.from_dh([(*r, -t, t) for r in rows])
    Q = puma.random_joints(np.random.default_rng(23), 20) / 2  # within ±pi
    lo, hi = np.array(puma.lower), np.array(puma.upper)
    x = np.empty(6)
    for q in Q:
        for c in range(4):
            ref = flip_start(q, c, lo, hi)
            compiled._flip(q.copy(), c, lo, hi, x)
            np.testing.assert_array_equal(x, ref)
            assert np.all((ref >= lo) & (ref <= hi))
        w = flip_start(q, 3, lo, hi)  # joints 4, 5, 6: (q4 + pi, -q5, q6 + pi), turned to fit
        np.testing.assert_allclose(puma.pose(w), puma.pose(q), atol=1e-12)
    assert branch_flips(6, 8, True) == 4
    assert branch_flips(6, 1, True) == branch_flips(7, 8, True) == branch_flips(6, 8, False) == 0
