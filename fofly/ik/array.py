"""The array engine: many targets' attempts side by side as the rows of numpy or torch arrays.

Each iteration of :class:`fofly.ik.lm.Solver` steps every open row at once; finished rows
leave, new attempts join ("lanes", below).  Torch targets run here on the tensor's device;
numpy targets run here with ``engine="array"`` (or when numba is not installed).
"""

from __future__ import annotations

import time

import numpy as np

from ._backend import Backend
from .engine import Job, Outcome
from .lm import MU_MAX, LMState, Solver, clip_bounds, stalled, wrap_turn
from .sampling import (
    branch_flips,
    flip_start,
    lattice_points,
    start_box,
    start_points,
)
from .selection import CONVERGED, FAILED, PENDING, full_turn_joints, select

__all__ = ["run_array"]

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


def run_array(job: Job, bk: Backend) -> Outcome:
    """Solve ``job`` with the rows of ``bk``'s arrays (numpy or torch)."""
    robot, T = job.robot, job.targets
    K, n, A, S = job.num_targets, robot.dof, job.attempts, job.num_solutions
    F = job.fixed.shape[1]
    if job.deadline is not None and time.perf_counter() > job.deadline:
        z = np.zeros(K, np.int64)  # spent before it starts: nothing to allocate
        none = np.full((K, S, n), np.nan)
        return Outcome(none, z, none[:, 0].copy(), z, z.copy(), z.copy(), True, np.zeros(K, bool))
    # several solutions: lattice restarts, full-turn joints drawn over their box and wrapping
    # (the probe's attempts wrap them too)
    turns = full_turn_joints(robot) if S > 1 or job.wrap else None
    full = turns if S > 1 else None
    if job.lattice:  # the probe's restarts: the lattice over the whole box
        full = np.ones(n, bool)
    # flipped starts of the solutions found (6-joint arms): a target's attempts then run one
    # after another, each start chosen from the attempts before it (as the numba engine's)
    flips = branch_flips(n, S, job.mask is None or job.mask.full)
    used = np.zeros(K, np.int64)  # flipped starts run, per target
    T34 = np.ascontiguousarray(T[:, :3, :].transpose(2, 1, 0))
    solver = Solver(robot, T34, bk, job.mask, wrap=turns)
    status = np.zeros((K, A), np.int8)
    res_q = np.zeros((K, A, n))
    res_E = np.full((K, A), np.inf)
    next_a = np.zeros(K, np.int64)
    running = np.zeros(K, np.int64)
    settled = np.zeros(K, bool)
    iters = np.zeros(K, np.int64)
    evals = np.zeros(K, np.int64)
    state: LMState | None = None
    timed_out = False
    cont = np.asarray(robot.continuous, dtype=bool)
    joints = cont if job.circular is None else np.asarray(job.circular, dtype=bool)
    circ = joints if joints.any() else None
    lo_s, hi_s = start_box(robot, job.circular, S)
    clo, chi = clip_bounds(robot)
    caps = job.caps()
    status[np.arange(A) >= caps[:, None]] = FAILED  # past a target's cap: never run
    spent = job.spent_before()
    expired = np.zeros(K, bool)
    if job.timeout is not None:
        expired[:] = spent >= job.timeout
    settled |= (caps == 0) | expired

    def past_deadline() -> bool:
        return job.deadline is not None and time.perf_counter() > job.deadline

    def launch() -> None:
        nonlocal state
        if past_deadline():  # no attempt starts past the deadline
            return
        n_open = max(1, int(np.count_nonzero(~settled)))
        cap = max(1, min(MAX_LANES, ROW_BUDGET // n_open))
        lanes = np.maximum(S, np.minimum(cap, np.maximum(FIRST_LANES, next_a)))
        if flips:
            lanes = np.ones(K, np.int64)
        want = np.where(settled, 0, np.minimum(lanes - running, caps - next_a))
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
            q[isfix] = job.fixed[tg[isfix], at[isfix]]
        rnd = ~isfix
        if rnd.any() and flips:  # one attempt per target: a flip of a solution, else lattice
            rows = np.flatnonzero(rnd)
            ch, cnt, _ = select(status[tg[rows]], res_q[tg[rows]], S, job.min_distance, circ)
            c = used[tg[rows]]
            flip = c < cnt * flips
            for i in np.flatnonzero(flip):
                src = res_q[tg[rows[i]], ch[i, c[i] // flips]]
                q[rows[i]] = flip_start(src, int(c[i] % flips), clo, chi)
            used[tg[rows[flip]]] += 1
            lat = rows[~flip]
            if lat.size:
                assert full is not None  # flips only with several solutions
                r = at[lat] - F - c[~flip]
                q[lat] = lattice_points(job.streams, tg[lat], r, lo_s, hi_s, full)
        elif rnd.any():
            if full is None:
                q[rnd] = start_points(job.streams, tg[rnd], at[rnd] - F, lo_s, hi_s)
            else:
                q[rnd] = lattice_points(job.streams, tg[rnd], at[rnd] - F, lo_s, hi_s, full)
        evals[:] += np.bincount(tg, minlength=K)
        new = solver.start(np.ascontiguousarray(q.T), tg, at)
        state = new if state is None or state.size == 0 else LMState.concat(state, new)

    def record(idx: np.ndarray) -> None:
        """Rows ``idx`` of the state stop unconverged (a deadline or a target's timeout)."""
        assert state is not None
        tg, at = state.target[idx], state.attempt[idx]
        status[tg, at] = FAILED
        res_q[tg, at] = wrap_turn(bk.to_numpy(state.q[:, bk.index(idx)]).T, cont)
        res_E[tg, at] = bk.to_numpy(state.E[bk.index(idx)])

    launch()
    t_last = time.perf_counter()
    while state is not None and state.size:
        conv = bk.to_numpy((state.pos <= job.pos_tol) & (state.rot <= job.rot_tol))
        runaway = bk.to_numpy(state.mu >= MU_MAX)
        fail = ~conv & ((state.it >= job.max_iter) | runaway | stalled(state))
        dead = settled[state.target]
        done = conv | fail | dead
        if done.any():
            idx = np.flatnonzero(done & ~dead)
            tg, at = state.target[idx], state.attempt[idx]
            status[tg, at] = np.where(conv[idx], CONVERGED, FAILED)
            res_q[tg, at] = wrap_turn(bk.to_numpy(state.q[:, bk.index(idx)]).T, cont)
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
                    settled[touched] = select(
                        status[touched], res_q[touched], S, job.min_distance, circ
                    )[2]
            launch()
            if state is None or not state.size:
                break
        if past_deadline():
            timed_out = True
            break
        tg = state.target
        state = solver.step(state)
        np.add.at(iters, tg, 1)
        np.add.at(evals, tg, 1)
        if job.timeout is not None:  # a target's time: its share of each step's rows
            now = time.perf_counter()
            spent += (now - t_last) * np.bincount(tg, minlength=K) / tg.size
            t_last = now
            out = (spent >= job.timeout) & ~settled
            if out.any():
                gone = out[state.target]
                record(np.flatnonzero(gone))
                np.subtract.at(running, state.target[gone], 1)
                state = state.take(np.flatnonzero(~gone))
                sub = status[out]
                sub[sub == PENDING] = FAILED  # never run: not counted, not chosen
                status[out] = sub
                settled[out] = expired[out] = True
    if not timed_out and not settled.all() and past_deadline():
        timed_out = True  # stopped before a launch
    if timed_out and state is not None and state.size:
        record(np.arange(state.size))
    if timed_out or expired.any():
        status[status == PENDING] = FAILED  # never run: not counted, not chosen
    chosen, count, _ = select(status, res_q, S, job.min_distance, circ)
    solutions = np.full((K, S, n), np.nan)
    kk, ss = np.nonzero(chosen >= 0)
    solutions[kk, ss] = res_q[kk, chosen[kk, ss]]
    best = np.full((K, n), np.nan)
    b = np.argmin(res_E, 1)
    tried = np.isfinite(res_E[np.arange(K), b])
    best[tried] = res_q[np.flatnonzero(tried), b[tried]]
    return Outcome(
        solutions, count, best, iters, evals, np.minimum(next_a, A),
        timed_out or bool(expired.any()), expired=expired,
    )  # fmt: skip
