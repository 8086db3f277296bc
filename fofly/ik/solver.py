"""``fofly.ik.solve``: batched, limit-safe inverse kinematics with restarts (issue 11)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .._arrays import is_torch
from ..errors import ArgumentTypeError, ArgumentValueError, check_int, check_real
from ..robots.targets import check_target
from ._backend import backend_for
from .lm import MU_MAX, LMState, Solver, stalled
from .result import IKResult
from .sampling import streams
from .selection import CONVERGED, FAILED, PENDING, order_by_distance, select

__all__ = ["solve"]

#: Attempts of one target run side by side in "lanes" when few targets are left open: at small
#: batches an iteration costs about the same for 1 row as for dozens, so the last, hardest
#: targets get up to ``MAX_LANES`` attempts at once (``FIRST_LANES`` first, more as a target
#: uses up attempts), within about ``ROW_BUDGET`` rows in all.
#: The solutions do not depend on the lanes (attempt-order selection, fofly.ik.selection).
ROW_BUDGET = 1024
MAX_LANES = 64
FIRST_LANES = 16  # a target's lanes then grow with the attempts it has used
#: A target's free lanes are refilled once no more than ``REFILL`` of them still run (one
#: start-up pass over the chain for several new attempts instead of one for each).
REFILL = 0.5

#: A target's first ``CENTRAL_ATTEMPTS`` random starts are drawn uniformly from the central
#: ``CENTRAL_WIDTH`` of every joint's range (the rest from the whole box): from near the
#: middle of the box 73 % of the attempts on uniform YuMi targets converge, against 42 %
#: from anywhere in it (fewer iterations per solved target); the later starts cover the box.
CENTRAL_ATTEMPTS = 4
CENTRAL_WIDTH = 0.2
CENTRAL_LOW = (1.0 - CENTRAL_WIDTH) / 2.0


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


def _global_seeds(robot, T, method, options, seed) -> np.ndarray:
    """(K, n): the best point of one run of ``method`` per target on the eq. 24 IK problem."""
    from ..envs.kinematics import IKProblem
    from ..runner import minimize

    opts = {"pop_size": 20, "max_iter": 50}
    opts.update(options or {})
    K = T.shape[0]
    problem = IKProblem(robot, T if K > 1 else T[0])
    ss = np.random.SeedSequence(seed if isinstance(seed, (int, np.integer)) else None)
    res = minimize(problem, method, runs=K, seed=int(ss.generate_state(1)[0]), **opts)
    x = np.asarray(res.x, dtype=np.float64).reshape(K, robot.dof)
    return x, int(np.sum(res.nfev))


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
    global_stage: str | None = None,
    global_options: dict[str, Any] | None = None,
    time_limit: float | None = None,
    seed: Any = None,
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
        it is each target's first attempt.
    pos_tol, rot_tol:
        Success: position error ``<= pos_tol`` (robot's length unit: the default 1e-5 is
        1e-5 m for a URDF in metres, 1e-5 mm for ``yumi-left``; say 1e-2 there for 1e-5 m)
        and orientation error ``<= rot_tol`` rad, joints within the limits.
    max_iter:
        Iterations per attempt (a start); an attempt whose damping runs away stops earlier.
    restarts:
        Random starts per target after ``x0`` and the global stage's seed (default 512, or
        ``256 + 32 S`` with ``num_solutions=S``; only hard targets use many), drawn uniformly
        within the limits from the target's stream (see :mod:`fofly.ik.sampling`); the
        first ``CENTRAL_ATTEMPTS`` from the central ``CENTRAL_WIDTH`` of each range.
    num_solutions:
        S: up to S solutions per target, pairwise at least ``min_distance`` apart (L-inf,
        rad or the prismatic unit): the first such attempts in attempt order.
    nearest:
        A reference configuration ``(n,)`` or ``(K, n)``: each target's solutions are
        ordered by Euclidean distance to it, nearest first.
    global_stage, global_options:
        A registered fofly algorithm name (e.g. ``"hmfoa"``): one run per target on the
        eq. 24 problem (:class:`fofly.envs.kinematics.IKProblem`) with a small budget
        (``global_options``, default ``pop_size=20, max_iter=50``), whose best point is
        the target's first attempt after ``x0``.
    time_limit:
        Seconds; the search stops when it is spent (targets not yet settled come back with
        what they have, and then depend on the timing).
    seed:
        None, an int or a ``SeedSequence`` (target ``k`` draws from stream ``k`` of it), or a
        sequence of K of them (target ``k`` from ``seed[k]``, as target 0 of a call of its
        own): the same seed gives the same solutions, and a target gets the same solutions
        in any batch (the arithmetic of every row is batch-invariant).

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
    from ..robots import resolve

    robot = resolve(robot)
    torch_device = targets.device if is_torch(targets) else None
    T = check_target(targets, name="targets")
    single = T.ndim == 2
    T = T.reshape(-1, 4, 4)
    K, n = T.shape[0], robot.dof
    pos_tol = check_real("pos_tol", pos_tol, positive=True)
    rot_tol = check_real("rot_tol", rot_tol, positive=True)
    max_iter = check_int("max_iter", max_iter, minimum=1)
    S = check_int("num_solutions", num_solutions, minimum=1)
    min_distance = check_real("min_distance", min_distance, minimum=0.0)
    if restarts is None:
        restarts = 512 if S == 1 else 256 + 32 * S
    restarts = check_int("restarts", restarts, minimum=0)
    if time_limit is not None:
        time_limit = check_real("time_limit", time_limit, positive=True, finite=False)
    X0 = _joints_arg(x0, "x0", K, n, single)
    ref = _joints_arg(nearest, "nearest", K, n, single)
    st = streams(seed, K)

    fixed = [] if X0 is None else [X0]
    nfev_global = 0
    if global_stage is not None:
        if not isinstance(global_stage, str):
            raise ArgumentTypeError(f"global_stage must be an algorithm name, got {global_stage!r}")
        xg, nfev_global = _global_seeds(robot, T, global_stage, global_options, seed)
        fixed.append(xg)
    F = len(fixed)
    A = F + restarts
    if A == 0:
        raise ArgumentValueError("restarts must be >= 1 when there is no x0 or global stage")
    fixed_q = np.stack(fixed, 1) if fixed else np.zeros((K, 0, n))

    bk = backend_for(torch_device)
    solver = Solver(robot, np.ascontiguousarray(T[:, :3, :].transpose(2, 1, 0)), bk)
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    status = np.zeros((K, A), np.int8)
    res_q = np.zeros((K, A, n))
    res_E = np.full((K, A), np.inf)
    next_a = np.zeros(K, np.int64)
    running = np.zeros(K, np.int64)
    settled = np.zeros(K, bool)
    iters = np.zeros(K, np.int64)
    evals = np.zeros(K, np.int64)
    state: LMState | None = None
    deadline = None if time_limit is None else t_start + time_limit
    timed_out = False

    def launch() -> None:
        nonlocal state
        n_open = max(1, int(np.count_nonzero(~settled)))
        cap = max(1, min(MAX_LANES, ROW_BUDGET // n_open))
        lanes = np.maximum(S, np.minimum(cap, np.maximum(FIRST_LANES, next_a)))
        want = np.where(settled, 0, np.minimum(lanes - running, A - next_a))
        want[running > REFILL * lanes] = 0  # refill a target's lanes in bulk
        want = np.maximum(want, 0)
        if not want.any():
            return
        tg = np.repeat(np.arange(K), want)
        offs = np.arange(tg.size) - np.repeat(np.cumsum(want) - want, want)
        at = next_a[tg] + offs
        next_a[:] += want
        running[:] += want
        q = np.empty((tg.size, n))
        isfix = at < F
        if isfix.any():
            q[isfix] = fixed_q[tg[isfix], at[isfix]]
        rnd = ~isfix
        if rnd.any():
            a_r = at[rnd] - F
            u = st.uniform(tg[rnd], a_r, n)
            inner = (a_r < CENTRAL_ATTEMPTS)[:, None]
            u = np.where(inner, CENTRAL_LOW + CENTRAL_WIDTH * u, u)
            q[rnd] = lo + (hi - lo) * u
        evals[:] += np.bincount(tg, minlength=K)
        new = solver.start(np.ascontiguousarray(q.T), tg, at)
        state = new if state is None or state.size == 0 else LMState.concat(state, new)

    launch()
    while state is not None and state.size:
        conv = bk.to_numpy((state.pos <= pos_tol) & (state.rot <= rot_tol))
        runaway = bk.to_numpy(state.mu >= MU_MAX)
        fail = ~conv & ((state.it >= max_iter) | runaway | stalled(state))
        dead = settled[state.target]
        done = conv | fail | dead
        if done.any():
            idx = np.flatnonzero(done & ~dead)
            tg, at = state.target[idx], state.attempt[idx]
            status[tg, at] = np.where(conv[idx], CONVERGED, FAILED)
            res_q[tg, at] = bk.to_numpy(state.q[:, bk.index(idx)]).T
            res_E[tg, at] = bk.to_numpy(state.E[bk.index(idx)])
            np.subtract.at(running, state.target[done], 1)
            state = state.take(np.flatnonzero(~done))
            touched = np.unique(tg)
            if touched.size:
                if S == 1:
                    s_sub = status[touched]
                    nf = s_sub != FAILED
                    first = np.where(nf.any(1), nf.argmax(1), A)
                    hit = np.zeros(touched.size, bool)
                    ok = first < A
                    hit[ok] = s_sub[ok, first[ok]] == CONVERGED
                    settled[touched] = hit | (first >= A)
                else:
                    settled[touched] = select(status[touched], res_q[touched], S, min_distance)[2]
            launch()
            if state is None or not state.size:
                break
        if deadline is not None and time.perf_counter() > deadline:
            timed_out = True
            break
        tg = state.target
        state = solver.step(state)
        np.add.at(iters, tg, 1)
        np.add.at(evals, tg, 1)
    if timed_out and state is not None and state.size:
        tg, at = state.target, state.attempt
        status[tg, at] = FAILED
        res_q[tg, at] = bk.to_numpy(state.q).T
        res_E[tg, at] = bk.to_numpy(state.E)
    if timed_out:
        status[status == PENDING] = FAILED  # never run: not counted, not chosen
    chosen, count, _ = select(status, res_q, S, min_distance)

    joints = np.full((K, S, n), np.nan)
    has = chosen >= 0
    kk, ss_ = np.nonzero(has)
    joints[kk, ss_] = res_q[kk, chosen[kk, ss_]]
    none = count == 0
    if none.any():  # the best attempt, for a look
        best = np.argmin(res_E[none], 1)
        tried = np.isfinite(res_E[none, best])
        rows = np.flatnonzero(none)[tried]
        joints[rows, 0] = res_q[rows, best[tried]]
    if ref is not None:
        joints, _ = order_by_distance(joints, count, ref)
    filled = ~np.isnan(joints[..., 0])
    pos = np.full((K, S), np.nan)
    rot = np.full((K, S), np.nan)
    if filled.any():
        kf, sf = np.nonzero(filled)
        p, r = robot.pose_error(joints[kf, sf], T[kf])
        pos[kf, sf], rot[kf, sf] = p, r
    inside = np.all((joints >= lo) & (joints <= hi), -1)
    good = filled & inside & (pos <= pos_tol) & (rot <= rot_tol)
    good &= np.arange(S) < np.where(none, 0, count)[:, None]
    n_sol = good.sum(1)
    success = n_sol > 0
    attempts = np.minimum(next_a, A)
    settings = {
        "pos_tol": pos_tol,
        "rot_tol": rot_tol,
        "max_iter": max_iter,
        "restarts": restarts,
        "num_solutions": S,
        "min_distance": min_distance,
        "global_stage": global_stage,
        "global_fk_evaluations": nfev_global,
        "seed_entropy": st.entropy,
    }
    out = dict(joints=joints, position_error=pos, orientation_error=rot)
    if torch_device is not None:
        import torch

        out = {k: torch.as_tensor(v, device=torch_device) for k, v in out.items()}
    return IKResult(
        success=success, n_solutions=n_sol, iterations=iters, fk_evaluations=evals,
        attempts=attempts, wall_time=time.perf_counter() - t_start, timed_out=timed_out,
        settings=settings, **out,
    )  # fmt: skip
