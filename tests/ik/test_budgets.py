"""Budgets of fofly.ik.solve (issue 18 part 6, issue 19's solver cases): a per-target timeout
beside the batch time_limit, no attempt past either, targets beyond reach given up, the global
stage inside the limit, bounded memory, Ctrl-C within a second, clear argument errors, a
robot name built once."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers.arms import CONTINUOUS_SLIDER_URDF, SLIDER_URDF

import fofly.ik
import fofly.ik.solver as solver_mod
import fofly.robots as robots
from fofly.errors import ArgumentTypeError, ArgumentValueError
from fofly.ik.solver import reach_ball

TOL = dict(pos_tol=1e-2, rot_tol=1e-5)  # yumi-left is in mm
TIGHT = dict(pos_tol=1e-300, rot_tol=1e-300)  # a reachable pose asked to 1e-300: all fail
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def arm():
    arm = robots.make("yumi-left")
    for engine in ("numba", "array"):  # each engine loaded (numba: or compiled) first
        fofly.ik.solve(arm, arm.pose(np.zeros(7)), engine=engine, **TOL)
    return arm


def _inside(arm, J):
    ok = ~np.isnan(J[..., 0])
    return bool(np.all((J[ok] >= arm.lower) & (J[ok] <= arm.upper)))


def _beyond(arm, T, factor=1.2):
    """``T`` moved away from the reach ball's centre, along its own direction from there, to
    ``factor`` times the ball's radius."""
    centre, radius = reach_ball(arm)
    out = T.copy()
    d = out[..., :3, 3] - centre
    out[..., :3, 3] = centre + d / np.linalg.norm(d, axis=-1, keepdims=True) * factor * radius
    return out


def test_the_reach_bound_holds_on_every_built_in_arm_and_is_not_loose():
    arms = [robots.make(name) for name in ("yumi-left", "franka-panda", "kuka-iiwa14")]
    arms += [
        robots.from_urdf(SLIDER_URDF, "tool"),
        robots.from_urdf(CONTINUOUS_SLIDER_URDF, "tool"),
    ]
    for arm in arms:
        q = arm.random_joints(np.random.default_rng(0), 5_000)
        centre, radius = reach_ball(arm)
        P = arm.pose(q)[:, :3, 3]
        far = float(np.linalg.norm(P - centre, axis=1).max())
        assert far <= radius < 1.25 * far, (arm.name, far, radius)


def test_the_ball_is_about_the_first_joint_so_a_point_below_a_raised_shoulder_is_out(solve):
    kuka = robots.make("kuka-iiwa14")  # its shoulder (joint 2) 0.36 m above the base
    centre, radius = reach_ball(kuka)
    np.testing.assert_allclose(centre, [0.0, 0.0, 0.36], atol=1e-12)
    T = kuka.pose(np.zeros(7))
    T[:3, 3] = [0.0, 0.0, -0.9]  # 0.9 m from the base, 1.26 m from the shoulder
    # inside the ball about the base of the same sum, outside the ball about the shoulder
    assert np.linalg.norm(T[:3, 3]) < radius + 0.36 and np.linalg.norm(T[:3, 3] - centre) > radius
    res = solve(kuka, T, seed=0, **TOL)
    assert not res.success.any() and res.attempts.tolist() == [1]


def test_targets_beyond_reach_get_one_attempt_and_a_tenth_of_them_costs_little(solve, arm):
    T = arm.pose(arm.random_joints(np.random.default_rng(3), 60))
    mixed = T.copy()
    mixed[::10] = _beyond(arm, T[::10])  # 10 % beyond the arm's reach
    base = solve(arm, T, seed=0, **TOL)
    res = solve(arm, mixed, seed=0, **TOL)
    far = np.zeros(60, bool)
    far[::10] = True
    assert base.success.all() and res.success[~far].all() and not res.success[far].any()
    assert np.all(res.attempts[far] == 1) and np.isfinite(res.joints[far, 0]).all()
    assert _inside(arm, res.joints) and np.all(res.position_error[far, 0] > 10.0)
    np.testing.assert_array_equal(res.joints[~far], base.joints[~far])  # batch-invariant
    # the work of the mixed batch (deterministic, unlike its time) is within 1.5x the
    # reachable one's (a far target used to take all 512 restarts: 60x)
    assert res.fk_evaluations.sum() <= 1.5 * base.fk_evaluations.sum()


def test_no_attempt_starts_once_the_time_limit_is_spent(solve, arm):
    T = np.stack([arm.pose(np.full(7, 0.2))] * 3)
    res = solve(arm, T, restarts=10, time_limit=1e-9, **TIGHT)
    assert res.timed_out and np.all(res.attempts == 0) and np.isnan(res.joints).all()
    assert not res.success.any() and np.all(res.n_solutions == 0)
    # with a warm start the target comes back with it (inside the limits), unsolved
    x0 = np.full(7, 10.0)
    res = solve(arm, T, x0=x0, restarts=10, time_limit=1e-9, **TIGHT)
    assert np.all(res.attempts == 0) and not res.success.any()
    np.testing.assert_array_equal(res.joints[:, 0], np.broadcast_to(arm.upper, (3, 7)))


def test_a_per_target_timeout_bounds_each_target(solve, arm):
    hard = arm.pose(np.full(7, 0.2))
    K, timeout = 6, 0.03
    t0 = time.perf_counter()
    res = solve(arm, np.stack([hard] * K), restarts=100_000, timeout=timeout, **TIGHT)
    wall = time.perf_counter() - t0
    assert res.timed_out and not res.success.any() and np.all(res.attempts >= 1)
    assert np.all(res.attempts < 100_000) and _inside(arm, res.joints)
    assert wall < K * timeout * 3 + 0.5, wall
    assert res.settings["timeout"] == timeout
    # an easy target beside them is solved as alone (its timeout is its own)
    easy = arm.pose(np.full(7, 0.3))
    mixed = solve(arm, np.stack([easy, hard, hard]), timeout=timeout, seed=[1, 2, 3], **TOL)
    alone = solve(arm, easy, timeout=timeout, seed=1, **TOL)
    assert mixed.success[0] and alone.success[0]
    np.testing.assert_array_equal(mixed.joints[0], alone.joints[0])


def test_both_limits_bound_the_global_stage(solve, arm):
    T = arm.pose(arm.random_joints(np.random.default_rng(5), 20))
    slow = dict(global_stage="hmfoa", global_options={"pop_size": 20, "max_iter": 100_000})
    t0 = time.perf_counter()
    res = solve(arm, T, time_limit=0.3, seed=0, **slow, **TOL)
    assert time.perf_counter() - t0 < 1.3 and res.settings["global_fk_evaluations"] > 0
    assert _inside(arm, res.joints)
    t0 = time.perf_counter()
    res = solve(arm, T[:4], timeout=0.05, seed=0, **slow, **TOL)
    assert time.perf_counter() - t0 < 4 * 0.05 + 1.0


def test_the_array_engine_in_chunks_gives_the_same_solutions(arm, monkeypatch):
    T = arm.pose(arm.random_joints(np.random.default_rng(6), 9))
    whole = fofly.ik.solve(arm, T, seed=0, engine="array", num_solutions=2, **TOL)
    monkeypatch.setattr(solver_mod, "CHUNK_BYTES", 1)  # one target per chunk
    parts = fofly.ik.solve(arm, T, seed=0, engine="array", num_solutions=2, **TOL)
    np.testing.assert_array_equal(parts.joints, whole.joints)
    np.testing.assert_array_equal(parts.attempts, whole.attempts)


def test_budget_and_size_arguments_are_clear_errors(arm):
    T = arm.pose(np.zeros(7))
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ArgumentValueError, match="timeout"):
            fofly.ik.solve(arm, T, timeout=bad)
    with pytest.raises(ArgumentTypeError, match="timeout"):
        fofly.ik.solve(arm, T, timeout="1s")
    with pytest.raises(ArgumentValueError, match="max_iter must be <="):
        fofly.ik.solve(arm, T, max_iter=10**21)
    with pytest.raises(ArgumentValueError, match="num_solutions must be <="):
        fofly.ik.solve(arm, T, num_solutions=10**9)
    with pytest.raises(ArgumentValueError, match="restarts must be <="):
        fofly.ik.solve(arm, T, restarts=10**7)
    with pytest.raises(ArgumentValueError, match="'meta' device"):
        fofly.ik.solve(arm, torch.empty(4, 4, dtype=torch.float64, device="meta"))
    # no limit at all is allowed
    res = fofly.ik.solve(arm, T, time_limit=float("inf"), timeout=float("inf"), **TOL)
    assert res.success[0] and not res.timed_out


def test_a_robot_name_is_built_once_and_rebuilt_after_a_new_registration():
    builds = []

    def factory():
        builds.append(1)
        return robots.from_urdf(SLIDER_URDF, "tool", name="counted-slider")

    robots.register("counted-slider", factory)
    try:
        slider = factory()
        T = slider.pose(np.array([0.1, 0.2, 0.05]))
        builds.clear()
        for _ in range(3):
            assert fofly.ik.solve("counted-slider", T, seed=0).success[0]
        assert len(builds) == 1
        robots.register("counted-slider", lambda: factory(), replace=True)
        assert fofly.ik.solve("counted-slider", T, seed=0).success[0]
        assert len(builds) == 2
    finally:
        robots.unregister("counted-slider")


def _child(code: str, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]))
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)], env=env, cwd=ROOT, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw,
    )  # fmt: skip


@pytest.mark.slow
def test_100000_targets_with_a_time_limit_run_in_bounded_time_and_memory():
    code = """
    import resource, sys, time, numpy as np
    import fofly.ik, fofly.robots as robots
    arm = robots.make("yumi-left")
    T = arm.pose(arm.random_joints(np.random.default_rng(0), 100_000))
    for engine in ("array", "numba"):
        fofly.ik.solve(arm, T[:2], engine=engine, pos_tol=1e-2)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t0 = time.perf_counter()
        res = fofly.ik.solve(arm, T, engine=engine, time_limit=0.5, pos_tol=1e-2, seed=0)
        wall = time.perf_counter() - t0
        grew = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 2**20  # GiB
        print(engine, wall, grew, int(res.success.sum()), flush=True)
    """
    proc = _child(code)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    rows = [line.split() for line in out.strip().splitlines()]
    assert [r[0] for r in rows] == ["array", "numba"]
    for engine, wall, grew, solved in rows:
        assert float(wall) < 0.5 + 1.0, (engine, wall)  # checks and results: ~2 us a target
        assert float(grew) < 1.5, (engine, grew)  # it was +3.5 GB (array engine)
        assert int(solved) > 0, engine  # it solved 0 (array engine)


@pytest.mark.slow
def test_ctrl_c_stops_a_long_solve_within_a_second_in_both_engines():
    code = """
    import faulthandler, os, signal, time, numpy as np, fofly.ik, fofly.robots as robots
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # the test's dump on a timeout
    # Ctrl-C as at a terminal: a shell's background job (`cmd &`, nohup) starts with SIGINT
    # ignored, and so does every process it starts, this one included
    signal.signal(signal.SIGINT, signal.default_int_handler)
    arm = robots.make("yumi-left")
    T = np.stack([arm.pose(np.full(7, 0.2))] * 2000)
    for engine in ("numba", "array"):
        fofly.ik.solve(arm, arm.pose(np.zeros(7)), engine=engine, pos_tol=1e-2)
        ahead = fofly.ik.compiled.monotonic() - time.monotonic()  # the kernel's clock
        print("go", ahead, flush=True)
        try:
            fofly.ik.solve(
                arm, T, engine=engine, restarts=100_000, pos_tol=1e-300, rot_tol=1e-300
            )
            print("finished; SIGINT handler:", signal.getsignal(signal.SIGINT), flush=True)
        except KeyboardInterrupt:
            print("interrupted", time.time(), flush=True)
    os._exit(3)
    """
    proc = _child(code)
    lines: queue.Queue[str] = queue.Queue()  # the child's lines, read without blocking the test
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()

    def line() -> str:
        try:
            return lines.get(timeout=120)
        except queue.Empty:
            proc.send_signal(signal.SIGUSR1)  # where it is stuck, on its stderr
            time.sleep(2.0)
            proc.kill()
            pytest.fail(f"no line from the child in 120 s; stderr: {proc.stderr.read()[-4000:]}")

    try:
        for engine in ("numba", "array"):
            go = line().split()
            assert go[0] == "go" and abs(float(go[1])) < 0.1, go  # the kernel reads the clock
            time.sleep(0.5)  # well inside the solve (it would take minutes)
            sent = time.time()
            proc.send_signal(signal.SIGINT)
            got = line().split()
            assert got[0] == "interrupted", (engine, got)
            assert float(got[1]) - sent < 1.0, (engine, float(got[1]) - sent)
        proc.wait(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 3
