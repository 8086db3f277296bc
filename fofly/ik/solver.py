"""``fofly.ik.solve``: batched, limit-safe inverse kinematics with restarts."""

from __future__ import annotations

import dataclasses
import math
import os
import time
import weakref
from typing import Any

import numpy as np

from .._arrays import is_torch
from .._seeding import Seed, TargetSeeds, target_seeds
from ..errors import ArgumentTypeError, ArgumentValueError, check_int, check_real
from ..robots.robot import Robot, rigid_errors
from ..robots.targets import ORTHONORMAL_TOL, check_target
from . import engine as _engine
from ._backend import backend_for
from .engine import Job, Outcome, pick_engine
from .lm import clip_bounds, wrap_turn
from .mask import FULL_MASK, masked_errors, parse_mask, parse_tolerances
from .probe import PROBE_ATTEMPTS
from .result import IKResult
from .sampling import Streams, streams
from .selection import circular_joints, order_by_distance, turn_nearest

__all__ = ["NEAREST_POOL", "reach_ball", "solve"]

#: With ``nearest=``, each target searches until it holds ``max(num_solutions, NEAREST_POOL)``
#: distinct solutions (or its attempts run out) and returns the ``num_solutions`` of them
#: closest to the reference (TRAC-IK's "Distance" mode, within the attempt budget).
NEAREST_POOL = 8

#: Bounds on the budgets (larger ones are argument errors, not overflows): ``max_iter`` per
#: attempt (an attempt also stops when it stops making progress, so a few hundred iterations
#: is already "no limit"), ``restarts`` per target (the array engine keeps every attempt's
#: end point: 10**6 of a 7-joint arm are 72 MB per target).
MAX_ITER = 10**9
MAX_RESTARTS = 10**6
#: The array engine solves targets in chunks whose attempt records fit in about this many bytes
#: (K = 100,000 targets run in well under 1.5 GB).
CHUNK_BYTES = 64 * 2**20
#: The most bytes the result's arrays (K x num_solutions joint vectors, errors) may take.
MAX_RESULT_BYTES = 2 * 2**30
#: A target outside the chain's reach ball (:func:`reach_ball`) by more than ``pos_tol``
#: cannot be reached: it gets this many attempts (its best is still reported).
OUT_OF_REACH_ATTEMPTS = 1

_ROBOTS: dict[str, tuple[Any, Any]] = {}  # registered name -> (registry object, Robot built)


def _robot(robot: Any) -> Any:
    """A Robot from a Robot or a registered name; a name's robot is built once and reused
    while the registry hands out the same factory for it (a re-registration rebuilds it)."""
    if type(robot) is Robot:
        return robot
    if not isinstance(robot, str):
        from ..robots import resolve

        return resolve(robot)
    from ..robots import REGISTRY, make

    obj = REGISTRY.load(robot)
    key = robot.lower()
    hit = _ROBOTS.get(key)
    if hit is not None and hit[0] is obj:
        return hit[1]
    built = make(robot)
    _ROBOTS[key] = (obj, built)
    return built


def reach_ball(robot: Any) -> tuple[np.ndarray, float]:
    """A ball that holds the end point for every joint vector within the limits:
    ``(centre, radius)``, the centre ``(3,)`` in the root frame (the triangle inequality
    over the chain's factors, :attr:`fofly.robots.Robot.factors`).

    The end point is ``t_1(q_1) + R_1 t_2(q_2) + ... + R_1 ... R_{n-1} t_n(q_n)``, each
    ``R`` a rotation, so it lies within the sum of the longest translations ``|t_i|`` of
    factors 2 .. n from the first factor's translation; that one moves on a circle about
    its centre ``c`` (a revolute joint: ``t_0 + cos(q) t_1 + sin(q) t_2``, the centre
    ``t_0``) or along a segment (a prismatic one: ``t_0 + q t_1``, the centre its middle),
    so the ball is about ``c``, its radius that sum plus the circle's (segment's) radius.
    The first joint sits where the base puts it (for an arm whose shoulder is above its
    base, the ball is about the shoulder, not the base).  A revolute factor's longest
    translation is taken on 4096 angles plus the most it can grow between two of them, a
    prismatic one's at the ends of its range (the length is convex in ``q``).
    """
    fa = robot.factors
    t = np.asarray(fa.bases, np.float64)[:, :, :, 3]  # (n, 3 parts, 3)
    prism = np.asarray(fa.prismatic, bool)
    lo, hi = np.asarray(robot.lower, np.float64), np.asarray(robot.upper, np.float64)
    theta = np.linspace(-np.pi, np.pi, 4097)
    u, v = np.cos(theta), np.sin(theta)
    norms = np.linalg.norm(t, axis=-1)  # (n, 3)
    slack = (norms[:, 1] + norms[:, 2]) * (np.pi / 4096)  # |d t / dq| <= |t_1| + |t_2|
    moving = u[None, :, None] * t[:, 1, None] + v[None, :, None] * t[:, 2, None]
    rev = np.linalg.norm(t[:, 0, None] + moving, axis=-1).max(1) + slack
    # |t_0 + q t_1| is convex in q: its most over [lower, upper] is at an end
    lin = np.maximum(
        np.linalg.norm(t[:, 0] + lo[:, None] * t[:, 1], axis=-1),
        np.linalg.norm(t[:, 0] + hi[:, None] * t[:, 1], axis=-1),
    )
    longest = np.where(prism, lin, rev)
    if prism[0]:
        mid = 0.5 * (lo[0] + hi[0])
        centre = t[0, 0] + mid * t[0, 1]
        first = 0.5 * (hi[0] - lo[0]) * norms[0, 1]
    else:
        centre = t[0, 0].copy()
        first = float(np.linalg.norm(moving[0], axis=-1).max() + slack[0])
    return centre, float(first + np.sum(longest[1:]))


class _Consts:
    """Per-robot constants of the per-call path, built once per robot (a robot is immutable):
    the projection box (:func:`fofly.ik.lm.clip_bounds`), the continuous and circular joints,
    the reach ball (its radius with a relative margin of 1e-9), the limits."""

    __slots__ = (
        "centre",
        "circ",
        "clip",
        "clip_lists",
        "cont",
        "cont_any",
        "lower",
        "reach",
        "upper",
        "wide",
    )

    def __init__(self, robot: Any) -> None:
        self.clip = clip_bounds(robot)
        self.clip_lists = (self.clip[0].tolist(), self.clip[1].tolist())
        self.cont = np.asarray(robot.continuous, dtype=bool)
        self.cont_any = bool(self.cont.any())
        self.circ = circular_joints(robot)
        self.wide = self.circ & ~self.cont  # moved by whole turns toward ``nearest``
        centre, radius = reach_ball(robot)
        self.centre = (float(centre[0]), float(centre[1]), float(centre[2]))
        self.reach = radius * (1.0 + 1e-9)
        self.lower = np.asarray(robot.lower, np.float64)
        self.upper = np.asarray(robot.upper, np.float64)

    def out_of_reach(self, T: np.ndarray, reach: float) -> bool:
        """Whether the first pose of ``T``'s position lies farther than ``reach`` from the
        reach ball's centre (on Python floats: one target's short path)."""
        x, y, z = T[0, :3, 3].tolist()
        cx, cy, cz = self.centre
        x, y, z = x - cx, y - cy, z - cz
        return x * x + y * y + z * z > reach * reach


_CONSTS: weakref.WeakKeyDictionary[Any, _Consts] = weakref.WeakKeyDictionary()


def _consts(robot: Any) -> _Consts:
    c = _CONSTS.get(robot)
    if c is None:
        c = _CONSTS[robot] = _Consts(robot)
    return c


_MEMORY: list[int] = []  # the limit on the result's bytes, read once per process


def _max_solutions(K: int, n: int) -> int:
    """The largest ``num_solutions`` whose result arrays fit in :data:`MAX_RESULT_BYTES` (and
    in a quarter of the machine's memory where it can be read)."""
    if not _MEMORY:
        limit = MAX_RESULT_BYTES
        try:
            limit = min(limit, os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4)
        except (AttributeError, ValueError, OSError):
            pass
        _MEMORY.append(limit)
    return int(_MEMORY[0] // (4 * K * (n + 2) * 8))


def _check_targets(targets: Any) -> np.ndarray:
    """:func:`fofly.robots.check_target` with a short path for one float64 numpy pose, (4, 4)
    or (1, 4, 4) (the same tests on Python floats, the orthonormality within half the
    tolerance; any failure goes through the full check for its message)."""
    if (
        type(targets) is np.ndarray
        and targets.size == 16
        and targets.dtype == np.float64
        and targets.shape[-2:] == (4, 4)
    ):
        r0, r1, r2, last = targets.reshape(4, 4).tolist()
        tol = ORTHONORMAL_TOL
        h = tol * 0.5
        # NaN or inf anywhere makes the sum NaN or inf (so does an overflow: the full check)
        ok = math.isfinite(sum(r0) + sum(r1) + sum(r2) + sum(last))
        ok = ok and abs(last[0]) <= tol and abs(last[1]) <= tol and abs(last[2]) <= tol
        ok = ok and abs(last[3] - 1.0) <= tol
        if ok:
            a, b, c = r0[0], r1[0], r2[0]  # the rotation's columns
            d, e, f = r0[1], r1[1], r2[1]
            g, i, j = r0[2], r1[2], r2[2]
            ok = (
                abs((a * a + b * b + c * c) - 1.0) <= h
                and abs((d * d + e * e + f * f) - 1.0) <= h
                and abs((g * g + i * i + j * j) - 1.0) <= h
                and abs(a * d + b * e + c * f) <= h
                and abs(a * g + b * i + c * j) <= h
                and abs(d * g + e * i + f * j) <= h
            )
            det = a * (e * j - i * f) - d * (b * j - i * c) + g * (b * f - e * c)
            ok = ok and abs(det - 1.0) <= h  # within the full check's tolerance
        if ok:
            return targets.copy()
    return check_target(targets, name="targets")


#: int seed -> (restart key (2,), entropy, the streams of one target); the streams are shared
#: by the calls of one seed and read only
_KEYS: dict[int, tuple[np.ndarray, Any, Streams]] = {}


def _streams(seed: Any, K: int) -> Streams:
    """The restart streams of ``seed`` for K targets (:func:`fofly.ik.sampling.streams`), an
    int seed's key computed once per process (a SeedSequence of an int is a pure function)."""
    if type(seed) is int and seed >= 0:
        hit = _KEYS.get(seed)
        if hit is None:
            ss = np.random.SeedSequence(seed)
            key = ss.generate_state(2, np.uint64)
            one = Streams(key.reshape(1, 2), np.zeros(1, np.uint64), ss.entropy)  # K = 1
            hit = (key, ss.entropy, one)
            if len(_KEYS) >= 4096:
                _KEYS.clear()
            _KEYS[seed] = hit
        key, entropy, one = hit
        if K == 1:
            return one
        return Streams(np.broadcast_to(key, (K, 2)), np.arange(K, dtype=np.uint64), entropy)
    return streams(target_seeds(seed, K), K)


def _errors(
    robot: Any, joints: np.ndarray, T: np.ndarray, mk: Any
) -> tuple[np.ndarray, np.ndarray]:
    """(position, orientation) errors (K, S) of the filled slots of ``joints`` (K, S, n)
    against their targets ``T`` (K, 4, 4), NaN where a slot is empty; the filled slots'
    poses in one FK call over them, in slot order (so the same bits when every slot is filled,
    the common case, as when some are not)."""
    K, S, n = joints.shape
    if K * S == 1:  # one slot (the single-target call)
        if math.isnan(joints.item(0)):
            return np.full((1, 1), np.nan), np.full((1, 1), np.nan)
        M = robot.pose(joints.reshape(1, n))[:, :3]
        Tf = np.ascontiguousarray(T[:, :3])
        p, r = rigid_errors(M, Tf) if mk.full else masked_errors(M, Tf, mk)
        return p.reshape(1, 1), r.reshape(1, 1)
    filled = ~np.isnan(joints[..., 0])
    if filled.all():
        M = robot.pose(joints.reshape(K * S, n))[:, :3]
        Tf = np.ascontiguousarray(T[:, :3]) if S == 1 else np.repeat(T[:, :3], S, 0)
        p, r = rigid_errors(M, Tf) if mk.full else masked_errors(M, Tf, mk)
        return p.reshape(K, S), r.reshape(K, S)
    pos = np.full((K, S), np.nan)
    rot = np.full((K, S), np.nan)
    if filled.any():
        kf, sf = np.nonzero(filled)
        M = robot.pose(joints[kf, sf])[:, :3]
        p, r = rigid_errors(M, T[kf, :3]) if mk.full else masked_errors(M, T[kf, :3], mk)
        pos[kf, sf], rot[kf, sf] = p, r
    return pos, rot


def _settings(
    pos_tol: float, rot_tol: float, max_iter: int, restarts: int, S: int, min_distance: float,
    mk: Any, global_stage: Any, nfev_global: int, time_limit: Any, timeout: Any, st: Streams,
    engine_name: str, probe: int,
) -> dict[str, Any]:  # fmt: skip
    """:attr:`IKResult.settings` of a call."""
    return {
        "pos_tol": pos_tol,
        "rot_tol": rot_tol,
        "max_iter": max_iter,
        "restarts": restarts,
        "num_solutions": S,
        "min_distance": min_distance,
        "mask": mk.describe(),
        "global_stage": global_stage,
        "global_fk_evaluations": nfev_global,
        "time_limit": time_limit,
        "timeout": timeout,
        "position_probe": probe,
        "seed_entropy": st.entropy,
        "engine": engine_name,
    }


def _time_budgets(
    time_limit: Any, timeout: Any, t_start: float
) -> tuple[float | None, float | None, float | None]:
    """(time_limit, its deadline, timeout) checked; the deadline None where there is no
    limit or an infinite one, the timeout None where it is not given or infinite."""
    deadline = None
    if time_limit is not None:
        time_limit = check_real("time_limit", time_limit, positive=True, finite=False)
        deadline = t_start + time_limit if math.isfinite(time_limit) else None
    if timeout is not None:
        timeout = check_real("timeout", timeout, positive=True, finite=False)
        timeout = timeout if math.isfinite(timeout) else None
    return time_limit, deadline, timeout


def _pull(
    robot: Any, joints: np.ndarray, count: np.ndarray, T: np.ndarray, post: np.ndarray,
    mk: Any, pos_tol: float, rot_tol: float,
) -> None:  # fmt: skip
    """``posture=``: the chosen solutions in ``joints`` (K, P, n) pulled toward ``post``
    (K, n) in place (:func:`fofly.ik.posture.pull_toward`), each kept only where its reported
    errors still meet the tolerances."""
    from .posture import pull_toward

    kk, ss = np.nonzero(np.arange(joints.shape[1]) < count[:, None])
    if not kk.size:
        return
    q = pull_toward(robot, joints[kk, ss], T[kk], post[kk], mk, pos_tol, rot_tol)
    M = robot.pose(q)[:, :3]
    p, r = rigid_errors(M, T[kk, :3]) if mk.full else masked_errors(M, T[kk, :3], mk)
    keep = (p <= pos_tol) & (r <= rot_tol)
    joints[kk[keep], ss[keep]] = q[keep]


def _met(
    count: np.ndarray, pos: np.ndarray, rot: np.ndarray, pos_tol: float, rot_tol: float,
    c: _Consts, joints: np.ndarray,
) -> bool:  # fmt: skip
    """Whether one target's one slot is a solution: chosen, within the tolerances (NaN errors
    are not) and the limits; the tests of the batch path on Python floats."""
    if not (count.item() >= 1 and pos.item() <= pos_tol and rot.item() <= rot_tol):
        return False
    lo, hi = c.clip_lists
    return all(a <= v <= b for a, v, b in zip(lo, joints.flat, hi, strict=True))


_SQRT8 = math.sqrt(8.0)


def _rigid_errors_one(M: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`fofly.robots.robot.rigid_errors` of one pose ``M`` (1, 4, 4) against ``T``
    (1, 4, 4), each (1,): the same operations on the same arrays, the scalar steps on Python
    floats (IEEE: the same bits), the sum of squares and the arcsine numpy's."""
    D = T[:, :3] - M[:, :3]  # (1, 3, 4) C-contiguous, as rigid_errors' difference
    dx, dy, dz = D[0, :, 3].tolist()
    pos = math.sqrt(dx * dx + dy * dy + dz * dz)
    s = math.sqrt(np.add.reduce(D[..., :3] ** 2, axis=(-2, -1)).item()) / _SQRT8
    return np.array([pos]), 2.0 * np.arcsin(np.array([min(s, 1.0)]))


_RUN_ONE: list[Any] = []  # fofly.ik.compiled.run_one, once imported


def _solve_one(
    robot: Any, targets: np.ndarray, pos_tol: Any, rot_tol: Any, max_iter: Any, restarts: Any,
    min_distance: Any, mask: Any, tolerances: Any, time_limit: Any, timeout: Any, seed: Any,
    t_start: float, probe: int,
) -> IKResult:  # fmt: skip
    """:func:`solve` of one numpy target with one solution, no ``x0``, ``nearest`` or global
    stage, on the numba engine: the same checks in the same order, the same job and the same
    answer, with the short per-call path of :func:`fofly.ik.compiled.run_one`."""
    T = _check_targets(targets).reshape(1, 4, 4)
    # the checks of solve(); a plain float or int in range passes them unchanged
    if not (type(pos_tol) is float and 0.0 < pos_tol < math.inf):
        pos_tol = check_real("pos_tol", pos_tol, positive=True)
    if not (type(rot_tol) is float and 0.0 < rot_tol < math.inf):
        rot_tol = check_real("rot_tol", rot_tol, positive=True)
    if not (type(max_iter) is int and 1 <= max_iter <= MAX_ITER):
        max_iter = _bounded_int("max_iter", max_iter, 1, MAX_ITER)
    if not (type(min_distance) is float and 0.0 <= min_distance < math.inf):
        min_distance = check_real("min_distance", min_distance, minimum=0.0)
    time_limit, deadline, timeout = _time_budgets(time_limit, timeout, t_start)
    mk = FULL_MASK if mask is None else parse_mask(mask)
    if tolerances is not None:
        mk = parse_tolerances(tolerances, mk)
    c = _consts(robot)
    restarts = 512 if restarts is None else _bounded_int("restarts", restarts, 0, MAX_RESTARTS)
    if restarts == 0:
        raise ArgumentValueError("restarts must be >= 1 when there is no x0 or global stage")
    st = _streams(seed, 1)
    attempts = restarts
    if mk.counts_position:
        if c.out_of_reach(T, c.reach + pos_tol + mk.position_slack):
            attempts = OUT_OF_REACH_ATTEMPTS
    keys, index = st.keys, st.index
    if not (keys.flags.c_contiguous and keys.flags.writeable):  # a broadcast key
        keys, index = np.array(keys, np.uint64, order="C"), np.array(index, np.uint64)
    if not _RUN_ONE:  # imported on first use: numba loads with it
        from .compiled import run_one

        _RUN_ONE.append(run_one)
    out, M = _RUN_ONE[0](
        robot, T, keys, index, restarts, attempts, min_distance, pos_tol, rot_tol, max_iter,
        mk, c.circ, deadline, timeout, probe,
    )  # fmt: skip
    joints = out.solutions
    if math.isnan(joints.item(0)):  # no attempt started (a time budget spent first)
        pos, rot = np.full((1, 1), np.nan), np.full((1, 1), np.nan)
        ok = False
    else:
        if mk.full:
            p, r = _rigid_errors_one(M, T)
        else:
            p, r = masked_errors(M[:, :3], np.ascontiguousarray(T[:, :3]), mk)
        pos, rot = p.reshape(1, 1), r.reshape(1, 1)
        ok = _met(out.count, p, r, pos_tol, rot_tol, c, joints)
    n_sol = np.array([int(ok)], np.int_)
    settings = _settings(
        pos_tol, rot_tol, max_iter, restarts, 1, min_distance, mk, None, 0, time_limit, timeout,
        st, "numba", probe,
    )  # fmt: skip
    return IKResult._from_fields(
        dict(
            joints=joints, success=n_sol > 0, n_solutions=n_sol, position_error=pos,
            orientation_error=rot, iterations=out.iterations,
            fk_evaluations=out.fk_evaluations, attempts=out.attempts,
            wall_time=time.perf_counter() - t_start, timed_out=out.timed_out,
            settings=settings, robot=robot.name, length_unit=robot.length_unit,
            joint_names=robot.joint_names,
        )
    )  # fmt: skip


def _probe_flag(value: Any) -> int:
    """``position_probe`` checked: the probe's attempts (0: none)."""
    if value is True:
        return PROBE_ATTEMPTS
    if value is False:
        return 0
    if isinstance(value, (bool, np.bool_)):
        return PROBE_ATTEMPTS if value else 0
    if isinstance(value, (int, np.integer)):
        return _bounded_int("position_probe", value, 0, MAX_RESTARTS)
    raise ArgumentTypeError(f"position_probe must be a bool or a number of attempts, got {value!r}")


def _bounded_int(name: str, value: Any, minimum: int, maximum: int) -> int:
    v = check_int(name, value, minimum=minimum)
    if v > maximum:
        raise ArgumentValueError(f"{name} must be <= {maximum}, got {v!r}")
    return v


def _joints_arg(x: Any, name: str, K: int, n: int, single: bool) -> np.ndarray | None:
    """``x`` as (K, n) float64 (one vector broadcast to every target), or None."""
    if x is None:
        return None
    if is_torch(x):
        x = x.detach().cpu().numpy()
    try:
        a = np.array(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"{name} must be a numeric joint vector, got {x!r}") from None
    if a.shape == (n,):
        a = np.broadcast_to(a, (K, n))
    elif a.shape != (K, n) and not (single and a.shape == (1, n)):
        raise ArgumentValueError(f"{name} must have shape ({n},) or ({K}, {n}), got {a.shape}")
    if not np.isfinite(a).all():
        raise ArgumentValueError(f"{name} must be finite")
    return np.ascontiguousarray(a.reshape(K, n))


def _global_seeds(
    robot: Any,
    T: np.ndarray,
    method: str,
    options: Any,
    seeds: TargetSeeds,
    deadline: float | None,
) -> tuple[np.ndarray, int]:
    """(K, n): the best point of one run of ``method`` per target on the eq. 24 IK problem,
    target ``k``'s run seeded from its own stream (:meth:`TargetSeeds.global_stage`); the
    runs stop at the end of the iteration during which ``deadline`` passes."""
    from ..envs.kinematics import IKProblem
    from ..runner import minimize

    opts: dict[str, Any] = {"pop_size": 20, "max_iter": 50}
    opts.update(options or {})
    if deadline is not None:
        if "callback" in opts:
            raise ArgumentValueError("global_options cannot hold a callback with a time budget")
        opts["callback"] = lambda _res: time.perf_counter() > deadline
    K = T.shape[0]
    problem = IKProblem(robot, T if K > 1 else T[0])
    res = minimize(problem, method, runs=K, seed=seeds.global_stage(), **opts)
    x = np.asarray(res.x, dtype=np.float64).reshape(K, robot.dof)
    return x, int(np.sum(res.nfev))


def _run(job: Job, engine: str, torch_device: Any) -> Outcome:
    if engine == "numba":
        from .compiled import run_compiled

        return run_compiled(job)
    from .probe import run_probed

    bk = backend_for(torch_device)
    return run_probed(job, lambda j: _run_array(j, bk))


def _run_array(job: Job, bk: Any) -> Outcome:
    """The array engine on ``job``, in chunks of at most :data:`CHUNK_BYTES` of records."""
    from .array import run_array

    K, n = job.num_targets, job.robot.dof
    per_target = job.attempts * (n + 2) * 8  # the attempt records of one target
    chunk = max(1, min(K, CHUNK_BYTES // per_target))
    if chunk >= K:
        return run_array(job, bk)
    parts = [run_array(_part(job, slice(k, k + chunk)), bk) for k in range(0, K, chunk)]

    def cat(field: str) -> np.ndarray:
        return np.concatenate([getattr(o, field) for o in parts])

    return Outcome(
        cat("solutions"), cat("count"), cat("best"), cat("iterations"), cat("fk_evaluations"),
        cat("attempts"), any(o.timed_out for o in parts), cat("expired"),
    )  # fmt: skip


def _part(job: Job, sl: slice) -> Job:
    """The targets ``sl`` of ``job`` (their own streams: the same solutions as in the whole)."""
    st = job.streams
    return dataclasses.replace(
        job, targets=job.targets[sl], fixed=job.fixed[sl],
        streams=Streams(st.keys[sl], st.index[sl], st.entropy),
        cap=None if job.cap is None else job.cap[sl],
    )  # fmt: skip


def solve(
    robot: Any,
    targets: Any,
    *,
    x0: Any = None,
    pos_tol: float = 1e-5,
    rot_tol: float = 1e-5,
    max_iter: int = 50,
    restarts: int | None = None,
    num_solutions: int = 1,
    min_distance: float = 0.1,
    nearest: Any = None,
    posture: Any = None,
    mask: Any = None,
    tolerances: Any = None,
    global_stage: str | None = None,
    global_options: dict[str, Any] | None = None,
    time_limit: float | None = None,
    timeout: float | None = None,
    position_probe: bool | int = True,
    seed: Seed = None,
    engine: str = "auto",
) -> IKResult:
    """Joint vectors reaching ``targets``: batched Levenberg-Marquardt with random restarts.

    Parameters
    ----------
    robot:
        A :class:`fofly.robots.Robot` or a registered robot name (``"yumi-left"``).
    targets:
        One rigid 4x4 pose or a ``(K, 4, 4)`` stack (checked by
        :func:`fofly.robots.check_target`: finite, rigid), lengths in the robot's unit.
    x0:
        Warm start: one joint vector for every target or ``(K, n)``, projected into the box;
        it is each target's first attempt.  Continuous joints (``robot.continuous``: never
        projected, their starts drawn over one turn) come back wrapped to ``(-pi, pi]``, or to
        the turn nearest ``nearest`` (else ``x0``) when one is given.
    pos_tol, rot_tol:
        Success: position error ``<= pos_tol`` (robot's length unit: the default 1e-5 is
        1e-5 m for a URDF in metres, 1e-5 mm for ``yumi-left``; say 1e-2 there for 1e-5 m)
        and orientation error ``<= rot_tol`` rad, joints within the limits.
    max_iter:
        Iterations per attempt (a start); an attempt stops earlier when its damping runs
        away or when it fails to halve its cost over 4 iterations (:func:`fofly.ik.lm.stalled`).
    restarts:
        Random starts per target after ``x0`` and the global stage's seed (default 512, or
        ``256 + 32 S`` with ``num_solutions=S``; only hard targets use many), drawn uniformly
        within the limits from the target's stream (see :mod:`fofly.ik.sampling`), from a
        box that grows from the central 20 % of each range to all of it over the first 16.
    num_solutions:
        S: up to S solutions per target, pairwise at least ``min_distance`` apart (L-inf,
        rad or the prismatic unit; a joint whose range spans more than 2 pi, or a continuous
        one, measured on the circle, so ``q`` and its 2 pi twin are one solution): the first
        such attempts in attempt order.  The search for several looks for branches: its
        restarts follow a low-discrepancy lattice (:func:`fofly.ik.sampling.lattice_points`),
        a joint whose range spans a whole turn wraps across its ends
        (:func:`fofly.ik.selection.full_turn_joints`), and on a 6-joint arm each new
        solution's flips are tried next (:func:`fofly.ik.sampling.flip_start`); with one
        solution none of this applies.
    nearest:
        A reference configuration ``(n,)`` or ``(K, n)`` (e.g. the previous solution when
        tracking a path): each target's first attempt starts from it, the search goes on
        until it holds ``max(S, NEAREST_POOL)`` (8) distinct solutions or its attempts run
        out, and the S closest to the reference come back, nearest first: each circular
        joint (continuous, or spanning more than 2 pi) is first moved by whole turns, within
        its limits, to the value nearest the reference; then the Euclidean distance (the
        motion from the reference) orders them.
    posture:
        A preferred joint vector ``(n,)`` or ``(K, n)`` (e.g. the middle of the ranges) for a
        redundant arm: each solution found is pulled toward it within the pose's null space
        (:mod:`fofly.ik.posture`: steps that change the pose only to second order, each with
        a correction back onto the target, kept only while the pose still meets ``pos_tol``
        / ``rot_tol``), after the search; the search and which solutions it finds do not
        change.  With ``num_solutions > 1`` each solution is pulled on its own (two may end
        closer than ``min_distance``).
    mask:
        Which parts of the pose count (:mod:`fofly.ik.mask`): None or ``"full"`` (all),
        ``"position"`` (any orientation), ``"xyz+z-axis"`` (the position and the tool's z
        axis direction: the tool free to spin about it; also ``"xyz+x-axis"``,
        ``"xyz+y-axis"``), or six weights ``(x, y, z, rx, ry, rz) >= 0`` as roboticstoolbox's
        ``ik_LM`` mask (base frame; a zero frees that axis).  The iteration, the success
        test and the reported errors follow it.
    tolerances:
        Per-axis bounds (TRAC-IK's): six values ``(x, y, z, rx, ry, rz) >= 0`` in the
        *target* frame (lengths in the robot's unit, angles in rad; ``inf`` frees an axis):
        an error component within its bound counts as met, one beyond it counts by how far
        (:mod:`fofly.ik.mask`).  The iteration, the success test (what lies beyond the
        bounds within ``pos_tol`` / ``rot_tol``) and the reported errors (the lengths of
        the parts beyond the bounds) follow them.  Not with a ``mask``.
    global_stage, global_options:
        A registered fofly algorithm name (e.g. ``"hmfoa"``): one run per target on the
        eq. 24 problem (:class:`fofly.envs.kinematics.IKProblem`) with a small budget
        (``global_options``, default ``pop_size=20, max_iter=50``), whose best point is
        the target's first attempt after ``x0``.
    time_limit:
        Seconds for the whole call, global stage included: no attempt starts once it is
        spent (targets not yet settled come back with what they have, and then depend on
        the timing; a target that started no attempt has NaN joints).  The numba engine
        reads the clock before every attempt, the array engine between iterations (an
        attempt under way ends first: the overshoot is one attempt, or one iteration).
    timeout:
        Seconds one target may spend (TRAC-IK's and MoveIt's per-target budget): the
        target starts no attempt once its own time is spent and comes back with what it
        has.  A target's time is its share of the global stage (the stage's time over K)
        plus, in the numba engine, its own attempts' time, in the array engine its share
        of every iteration (its rows over all rows).  Both limits may be given.
        A target whose position lies beyond the chain's reach (outside :func:`reach_ball`
        by more than ``pos_tol``) gets one attempt whatever the budgets (it is reported
        unsolved, with that attempt's errors).
    position_probe:
        Give up early on a target whose position the arm cannot reach (default True;
        :mod:`fofly.ik.probe`): once its first attempt has failed it runs up to 20
        position-only attempts (an int: that many; False or 0: no probe), and if none
        reaches ``pos_tol`` it is reported unsolved with its best attempt instead of
        spending its restarts.  A reachable position
        passes (and the target's search goes on unchanged); a reachable position with an
        orientation out of reach is not caught (give it a ``timeout``).  Applies when every
        position axis counts (no ``tolerances``) and some of the orientation does.
    seed:
        None, an int, a ``SeedSequence`` or a ``Generator`` (target ``k`` draws from stream
        ``k`` of it), or a sequence of K of them (target ``k`` from ``seed[k]``, as target 0
        of a call of its own): the same seed gives the same solutions, and a target gets the
        same solutions in any batch (the arithmetic of every row is batch-invariant), with or
        without ``global_stage``, whose run on a target is seeded from the target's stream
        too (:func:`fofly._seeding.target_seeds`, ``docs/seeds.md``).
    engine:
        ``"auto"`` (default: ``"numba"`` for numpy targets when numba is installed, else
        ``"array"``), ``"numba"`` (:mod:`fofly.ik.compiled`: compiled, one attempt after
        another; ``pip install 'fofly[fast]'``) or ``"array"`` (:mod:`fofly.ik.array`: numpy
        or torch arrays of many attempts).  The same algorithm, starts and selection; the
        engines' ``arctan2`` may differ in the last bit, so where an attempt's fate hangs
        on its last bits their solutions may differ (each engine is batch-invariant).

    Returns
    -------
    IKResult
        joints ``(K, S, n)`` (NaN-padded), success, n_solutions, errors, counters.

    numpy in, numpy out; a torch ``targets`` tensor runs the same iteration in torch on the
    tensor's device and gives torch ``joints`` and errors there (tested on the CPU; the
    CUDA path is untested).  numpy and torch agree to rounding, not to the bit (their
    ``sin`` / ``cos`` differ), so their solutions may differ where an attempt's fate is
    decided by the last bits.  Unreachable targets come back
    with ``success=False`` and their best attempt; bad input raises
    :class:`~fofly.errors.ArgumentValueError` / :class:`~fofly.errors.ArgumentTypeError`
    (or :class:`~fofly.errors.UnknownNameError` for a robot name) naming the argument.
    """
    t_start = time.perf_counter()
    if (
        type(targets) is np.ndarray
        and targets.size == 16
        and type(robot) is Robot
        and x0 is None
        and nearest is None
        and posture is None
        and global_stage is None
        and type(num_solutions) is int
        and num_solutions == 1
        and type(engine) is str
        and (engine == "auto" or engine == "numba")
        and _engine.have_numba()
    ):  # one numpy target, one solution, compiled: the short path (the same answer)
        return _solve_one(
            robot, targets, pos_tol, rot_tol, max_iter, restarts, min_distance, mask,
            tolerances, time_limit, timeout, seed, t_start, _probe_flag(position_probe),
        )  # fmt: skip
    robot = _robot(robot)
    numpy_in = type(targets) is np.ndarray
    torch_device = targets.device if not numpy_in and is_torch(targets) else None
    if torch_device is not None and torch_device.type == "meta":
        raise ArgumentValueError(
            "targets is a torch tensor on the 'meta' device, which holds no values; "
            "give the poses on a real device (cpu, cuda, ...)"
        )
    if engine == "auto" and torch_device is None and _engine.have_numba():
        engine_name = "numba"  # pick_engine's answer, without its checks
    else:
        engine_name = pick_engine(engine, torch_device is not None)
    T = _check_targets(targets)
    single = T.ndim == 2
    T = T.reshape(-1, 4, 4)
    K, n = T.shape[0], robot.dof
    pos_tol = check_real("pos_tol", pos_tol, positive=True)
    rot_tol = check_real("rot_tol", rot_tol, positive=True)
    max_iter = _bounded_int("max_iter", max_iter, 1, MAX_ITER)
    # the result holds K x S joint vectors (and the engines a few copies): bounded by memory
    S = _bounded_int("num_solutions", num_solutions, 1, max(1, _max_solutions(K, n)))
    min_distance = check_real("min_distance", min_distance, minimum=0.0)
    time_limit, deadline, timeout = _time_budgets(time_limit, timeout, t_start)
    X0 = _joints_arg(x0, "x0", K, n, single)
    ref = _joints_arg(nearest, "nearest", K, n, single)
    post = _joints_arg(posture, "posture", K, n, single)
    mk = FULL_MASK if mask is None else parse_mask(mask)
    mk = parse_tolerances(tolerances, mk)
    c = _consts(robot)
    circ = c.circ
    P = S if ref is None else max(S, NEAREST_POOL)  # solutions the engine looks for
    if restarts is None:
        restarts = min(MAX_RESTARTS, 512 if P == 1 else 256 + 32 * P)
    restarts = _bounded_int("restarts", restarts, 0, MAX_RESTARTS)
    seeds = None if global_stage is None else target_seeds(seed, K)
    st = _streams(seed, K) if seeds is None else streams(seeds, K)

    fixed = [] if ref is None else [ref]  # nearest: the first attempt from the reference
    if X0 is not None:
        fixed.append(X0)
    nfev_global = 0
    spent = 0.0
    if global_stage is not None:
        if not isinstance(global_stage, str):
            raise ArgumentTypeError(f"global_stage must be an algorithm name, got {global_stage!r}")
        t_g = time.perf_counter()
        g_end = deadline
        if timeout is not None:  # the stage's time is shared by the K targets
            g_end = min(g_end or np.inf, t_g + timeout * K)
        assert seeds is not None
        xg, nfev_global = _global_seeds(robot, T, global_stage, global_options, seeds, g_end)
        fixed.append(xg)
        spent = (time.perf_counter() - t_g) / K
    F = len(fixed)
    A = F + restarts
    if A == 0:
        raise ArgumentValueError("restarts must be >= 1 when there is no x0 or global stage")
    fixed_q = np.stack(fixed, 1) if fixed else np.zeros((K, 0, n))
    cap = None
    if mk.counts_position:  # a mask without the position: no target is too far
        reach = c.reach + pos_tol + mk.position_slack
        if K == 1:  # the same sums on Python floats
            if c.out_of_reach(T, reach):
                cap = np.array([OUT_OF_REACH_ATTEMPTS])
        else:
            cx, cy, cz = c.centre
            dx, dy, dz = T[:, 0, 3] - cx, T[:, 1, 3] - cy, T[:, 2, 3] - cz
            far = dx * dx + dy * dy + dz * dz > reach * reach
            cap = np.where(far, OUT_OF_REACH_ATTEMPTS, A) if far.any() else None
    job = Job(
        robot=robot, targets=T, fixed=fixed_q, restarts=restarts, num_solutions=P,
        min_distance=min_distance, pos_tol=pos_tol, rot_tol=rot_tol, max_iter=max_iter,
        streams=st, deadline=deadline, timeout=timeout, spent=spent, cap=cap,
        mask=mk, circular=circ, probe=_probe_flag(position_probe),
    )  # fmt: skip
    out = _run(job, engine_name, torch_device)
    count = out.count
    joints = out.solutions  # the engine's own fresh array: finished in place
    if post is not None:
        _pull(robot, joints, count, T, post, mk, pos_tol, rot_tol)
    none = count == 0
    any_none = count.item() == 0 if K == 1 else bool(none.any())
    if any_none:
        joints[none, 0] = out.best[none]  # no solution: the best attempt, for a look
    lo, hi = c.clip
    cont = c.cont
    if F and any_none:  # no attempt started (a budget spent first): x0 / the global seed
        idle = none & np.isnan(joints[:, 0, 0])
        if idle.any():
            joints[idle, 0] = wrap_turn(np.clip(fixed_q[idle, 0], lo, hi), cont)
    turn = ref if ref is not None else X0
    if turn is not None and c.cont_any:  # continuous joints: the turn nearest nearest / x0
        D = wrap_turn(joints - turn[:, None, :], cont)
        joints[..., cont] = (turn[:, None, :] + D)[..., cont]
    if ref is not None:
        # whole turns toward the reference, within the limits
        joints = turn_nearest(joints, ref[:, None, :], c.lower, c.upper, c.wide)
        joints, _ = order_by_distance(joints, count, ref)  # the motion, after the turns
        joints = np.ascontiguousarray(joints[:, :S])
        count = np.minimum(count, S)
    pos, rot = _errors(robot, joints, T, mk)
    if K == 1 and S == 1:  # one target, one slot: the same tests on Python floats
        n_sol = np.array([int(_met(count, pos, rot, pos_tol, rot_tol, c, joints))], np.int_)
    else:
        good = (pos <= pos_tol) & (rot <= rot_tol)  # False where NaN: an empty slot
        good &= np.all((joints >= lo) & (joints <= hi), -1)
        good &= np.arange(S) < count[:, None]  # the chosen ones (0 where none was chosen)
        n_sol = good.sum(1)
    success = n_sol > 0
    settings = _settings(
        pos_tol, rot_tol, max_iter, restarts, S, min_distance, mk, global_stage, nfev_global,
        time_limit, timeout, st, engine_name, job.probe,
    )  # fmt: skip
    arrays: dict[str, Any] = dict(joints=joints, position_error=pos, orientation_error=rot)
    if torch_device is not None:
        import torch

        arrays = {k: torch.as_tensor(v, device=torch_device) for k, v in arrays.items()}
    return IKResult(
        success=success, n_solutions=n_sol, iterations=out.iterations,
        fk_evaluations=out.fk_evaluations, attempts=out.attempts,
        wall_time=time.perf_counter() - t_start, timed_out=out.timed_out, settings=settings,
        robot=robot.name, length_unit=robot.length_unit, joint_names=tuple(robot.joint_names),
        **arrays,
    )  # fmt: skip
