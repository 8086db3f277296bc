"""The compiled IK engine (fofly.ik.compiled): the array engine's arithmetic, one row at a time."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import torch
from helpers.arms import all_arms

import fofly.ik
import fofly.robots as robots
from fofly.errors import ArgumentTypeError, ArgumentValueError, MissingDependencyError
from fofly.ik import compiled, engine
from fofly.ik.sampling import START_GROWTH, START_WIDTH, start_points, streams

TOL = dict(pos_tol=1e-2, rot_tol=1e-5)


@pytest.mark.parametrize("arm", all_arms(), ids=lambda a: a.name)
def test_pose_and_jacobian_have_the_fk_kernels_bits(arm):
    """From the public factors, in the FK kernel's order: the same bits as Robot's."""
    fa = arm.factors
    assert fa.dof == arm.dof and fa.bases.shape == (arm.dof, 3, 3, 4)
    assert not fa.bases.flags.writeable
    q = arm.random_joints(np.random.default_rng(1), 25)
    M_ref, J_ref = arm.pose_and_jacobian(np.ascontiguousarray(q.T), batch_last=True)
    n = arm.dof
    frames, M, J = np.empty((n, 3, 4)), np.empty((3, 4)), np.empty((6, n))
    for b in range(len(q)):
        compiled.pose_jacobian(
            np.array(fa.bases), np.array(fa.base), np.array(fa.axes), np.array(fa.prismatic),
            q[b].copy(), frames, M, J,
        )  # fmt: skip
        np.testing.assert_array_equal(M, M_ref[:, :, b].T)
        np.testing.assert_array_equal(J, J_ref[:, :, b])


def test_starts_are_the_sampling_modules_starts():
    arm = robots.make("kuka-iiwa14")
    st = streams([7, 8, 9], 3)
    a = np.arange(40)
    q = np.empty(arm.dof)
    for k in range(3):
        ref = start_points(st, np.full(a.size, k), a, arm.lower, arm.upper)
        key = np.uint64(compiled.stream_key(np.array(st.keys[k]), st.index[k]))
        for r in a:
            compiled.start_point(
                key, r, np.array(arm.lower), np.array(arm.upper),
                (START_WIDTH, float(START_GROWTH)), q,
            )  # fmt: skip
            np.testing.assert_array_equal(q, ref[r])
    # the start box grows from the central START_WIDTH to the whole box over START_GROWTH
    mid, half = (arm.lower + arm.upper) / 2, (arm.upper - arm.lower) / 2
    spread = np.abs(ref - mid) / half
    assert spread[0].max() <= START_WIDTH and spread[START_GROWTH:].max() > 0.9


@pytest.mark.parametrize("name", ["yumi-left", "franka-panda"])
def test_the_two_engines_choose_the_same_attempts(name):
    """Same starts, same iteration, same selection: the same solutions, to the last bits that
    numpy's and the C library's arctan2 leave (they may differ in the last bit)."""
    arm = robots.make(name)
    tol = 1e-2 if arm.length_unit == "mm" else 1e-5
    T = arm.pose(arm.random_joints(np.random.default_rng(3), 40))
    a = fofly.ik.solve(arm, T, pos_tol=tol, seed=5, num_solutions=2, engine="numba")
    b = fofly.ik.solve(arm, T, pos_tol=tol, seed=5, num_solutions=2, engine="array")
    assert a.settings["engine"] == "numba" and b.settings["engine"] == "array"
    np.testing.assert_array_equal(a.n_solutions, b.n_solutions)
    assert a.success.all()
    np.testing.assert_allclose(a.joints, b.joints, rtol=0, atol=1e-9)
    # the compiled engine stops at the answer; the array engine runs attempts side by side
    assert np.all(a.attempts <= b.attempts)


def test_one_compiled_specialisation_serves_every_call():
    """Single targets, batches, per-target seeds, x0: one signature (no recompiling)."""
    arm = robots.make("yumi-left")
    T = arm.pose(arm.random_joints(np.random.default_rng(0), 4))
    fofly.ik.solve(arm, T[0], seed=1, **TOL)
    fofly.ik.solve(arm, T, seed=[1, 2, 3, 4], x0=np.zeros(7), num_solutions=2, **TOL)
    fofly.ik.solve(arm, T, seed=np.random.SeedSequence(3), time_limit=5.0, **TOL)
    assert len(compiled.run_targets.signatures) == 1


def test_engine_choice_and_errors(monkeypatch):
    arm = robots.make("yumi-left")
    T = arm.pose(np.zeros(7))
    assert fofly.ik.solve(arm, T, seed=0, **TOL).settings["engine"] == "numba"
    res = fofly.ik.solve(arm, torch.from_numpy(T), seed=0, **TOL)
    assert res.settings["engine"] == "array" and isinstance(res.joints, torch.Tensor)
    with pytest.raises(ArgumentValueError, match="engine must be one of"):
        fofly.ik.solve(arm, T, engine="fast")
    with pytest.raises(ArgumentTypeError, match="engine must be a str"):
        fofly.ik.solve(arm, T, engine=1)
    with pytest.raises(ArgumentValueError, match="torch targets run on engine='array'"):
        fofly.ik.solve(arm, torch.from_numpy(T), engine="numba")
    # without numba: "auto" falls back to the array engine, "numba" names the extra
    monkeypatch.setattr(engine, "have_numba", lambda: False)
    monkeypatch.setitem(sys.modules, "numba", None)
    assert fofly.ik.solve(arm, T, seed=0, **TOL).settings["engine"] == "array"
    with pytest.raises(MissingDependencyError, match=r"fofly\[fast\]"):
        fofly.ik.solve(arm, T, engine="numba")


def test_time_limit_stops_the_compiled_engine_between_attempts():
    arm = robots.make("yumi-left")
    fofly.ik.solve(arm, arm.pose(np.zeros(7)), **TOL)  # the engine loaded (or compiled) first
    hard = arm.pose(np.full(7, 0.2))  # asked to 1e-300 below: every attempt fails
    tight = dict(pos_tol=1e-300, rot_tol=1e-300)
    res = fofly.ik.solve(arm, np.stack([hard] * 200), restarts=100_000, time_limit=0.1, **tight)
    assert res.timed_out and not res.success.any()
    assert res.wall_time < 1.0 and np.all(res.attempts < 100_000)
    assert np.all(res.attempts[:1] >= 1) and np.isfinite(res.joints[:1, 0]).all()
    # a limit spent before the search starts: no attempt starts (issue 18.6), NaN joints
    res = fofly.ik.solve(arm, np.stack([hard] * 3), restarts=10, time_limit=1e-9, **tight)
    assert res.timed_out and np.all(res.attempts == 0) and np.isnan(res.joints).all()


def test_the_one_target_path_gives_the_batch_paths_answer():
    """One numpy target with one solution takes a short path (fofly.ik.solver._solve_one):
    the batch path's answer, bit for bit, errors and counters too, for every option it takes."""
    arm = robots.make("kuka-iiwa14")  # metres
    T = arm.pose(arm.random_joints(np.random.default_rng(2), 3))
    far = T[2].copy()
    far[:3, 3] *= 3.0  # beyond the reach bound
    cases = [
        (T[0], {}),
        (T[1], dict(mask="position")),
        (T[1], dict(mask="xyz+z-axis")),
        (T[1], dict(mask=(1, 1, 1, 1, 0, 1))),
        (T[2], dict(timeout=10.0, time_limit=10.0)),
        (T[2], dict(pos_tol=1e-300, rot_tol=1e-300, restarts=3)),  # unsolved: its best attempt
        (far, {}),
    ]
    fields = ("joints", "success", "n_solutions", "position_error", "orientation_error")
    for target, kw in cases:
        one = fofly.ik.solve(arm, target, seed=7, **kw)
        two = fofly.ik.solve(arm, np.stack([target, target]), seed=[7, 7], **kw)
        for f in (*fields, "iterations", "fk_evaluations", "attempts"):
            a, b = getattr(one, f), getattr(two, f)[:1]
            assert a.dtype == b.dtype and a.shape == b.shape, (kw, f)
            np.testing.assert_array_equal(a, b, err_msg=f"{kw} {f}")
        assert one.timed_out == two.timed_out
        s1, s2 = dict(one.settings), dict(two.settings)
        assert s1.pop("seed_entropy") == 7 and s1 == {
            k: v for k, v in s2.items() if k != "seed_entropy"
        }
    assert fofly.ik.solve(arm, far, seed=7).attempts[0] == 1


def test_one_target_takes_well_under_a_millisecond_of_cpu_time():
    import time

    arm = robots.make("kuka-iiwa14")
    T = arm.pose(arm.random_joints(np.random.default_rng(3), 60))
    fofly.ik.solve(arm, T[0], seed=1)  # loaded
    cpu = []
    for k in range(len(T)):
        c = time.thread_time()
        fofly.ik.solve(arm, T[k], seed=1)
        cpu.append(time.thread_time() - c)
    assert np.median(cpu) < 0.5e-3  # about 0.05 ms on a 2-core machine
