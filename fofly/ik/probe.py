"""The position probe: a target inside the reach ball whose position the arm cannot reach
is given up early instead of spending its whole restart budget.

After a target's first :data:`PROBE_AFTER` attempts have all failed, it runs up to
:data:`PROBE_ATTEMPTS` position-only attempts (mask ``"position"``: 3 constraints on 6-7
joints, a much easier problem than the whole pose) from lattice restarts over all of its
limits (restart ``p`` of the target's own stream, :func:`fofly.ik.sampling.lattice_points`
with every joint drawn over its whole range), its full-turn joints wrapping across their
ends (:func:`fofly.ik.selection.full_turn_joints`).  The first that meets ``pos_tol`` (at
least :data:`PROBE_TOL_FLOOR` of the arm's size: :func:`probe_tol`) ends the probe and the
target goes on exactly as without it; if none does, the position is taken to be out of the
workspace (inside the arm's body, or beyond what the joint ranges reach) and the target is
reported unsolved with its best attempt.  A target whose orientation alone is out of reach
passes the probe and keeps its budget (``timeout=`` caps it).

Measured on 6,000 near-limit (every joint within 5 % of a limit) and 3,000 uniform
reachable targets per arm (Panda, KUKA iiwa 14, YuMi, UR5-like arms with ±2π and ±π
joints): with 20 probe attempts no target is given up, nor with 14; with 10, 3 YuMi
targets are (``benchmarks/bench_ik_solvers.py``' "probe margin" rows).  Positions of the reach
ball that 3,000 position-only restarts do not reach fail all of them.
``solve(..., position_probe=False)`` turns the probe off, ``position_probe=P`` sets its
attempts (fewer: cheaper unreachable targets, at the risk of giving up a reachable one).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .engine import Job, Outcome
from .lm import position_weight
from .mask import parse_mask
from .sampling import Streams

__all__ = [
    "PROBE_AFTER",
    "PROBE_ATTEMPTS",
    "PROBE_TOL_FLOOR",
    "probe_mask",
    "probe_tol",
    "run_probed",
]

#: Full-pose attempts that must all fail before the probe runs (2 cost more and saved no
#: reachable target).
PROBE_AFTER = 1
#: Position-only attempts of the probe (with 14 no reachable target was given up: above).
PROBE_ATTEMPTS = 20
#: The probe's position tolerance is at least this times the arm's length scale (``1 / w``,
#: :func:`fofly.ik.lm.position_weight`): a ``pos_tol`` below what float64 resolves (1e-300)
#: does not make a reachable position look out of the workspace.
PROBE_TOL_FLOOR = 1e-9


def probe_tol(robot: Any, pos_tol: float) -> float:
    """The probe's position tolerance: ``pos_tol``, at least :data:`PROBE_TOL_FLOOR` of the
    arm's length scale."""
    return max(pos_tol, PROBE_TOL_FLOOR / position_weight(robot))


_POSITION = parse_mask("position")


def probe_mask(mask: Any) -> Any:
    """The probe's mask for a call's ``mask`` (a :class:`fofly.ik.mask.Mask`, None the whole
    pose): ``"position"`` when the call counts every position axis without per-axis
    tolerances and some of the orientation, else None (no probe: a position-only call is its
    own probe; one that frees a position axis or bounds it has no position to test)."""
    mk = parse_mask(None) if mask is None else mask
    if mk.bounds is not None:
        return None
    counted = mk.counted
    if not (counted[0] and counted[1] and counted[2]) or (not counted[3:].any() and mk.axis < 0):
        return None
    return _POSITION


def _subset(job: Job, idx: np.ndarray, **changes: Any) -> Job:
    """The targets ``idx`` of ``job`` (their own streams: the same attempts as in the whole)."""
    st = job.streams
    fields: dict[str, Any] = dict(
        targets=job.targets[idx], fixed=job.fixed[idx],
        streams=Streams(st.keys[idx], st.index[idx], st.entropy),
        cap=None if job.cap is None else np.asarray(job.cap)[idx],
    )  # fmt: skip
    fields.update(changes)
    return dataclasses.replace(job, **fields)


def run_probed(job: Job, run: Callable[[Job], Outcome]) -> Outcome:
    """``run(job)`` with the probe's decisions taken as the numba kernel takes them, for an
    engine that runs a target's attempts side by side (the array engine): every target runs
    its first :data:`PROBE_AFTER` attempts; those with no solution then and more attempts
    allowed run the probe (a position-only job of ``job.probe`` lattice
    restarts over the whole box); those that pass, and those whose search is not over,
    run again from their first attempt (the same attempts: the same answer as a run that
    went on), the others keep what they have.  The counters add up the three runs, and
    the run again starts with each target's share of the first two counted against its
    ``timeout`` (the largest share: no target gets more than its budget)."""
    pm = probe_mask(job.mask) if job.probe else None
    caps = job.caps()
    if pm is None or not (caps > PROBE_AFTER).any():
        return run(job)
    K, S = job.num_targets, job.num_solutions
    t0 = time.perf_counter()
    first = run(dataclasses.replace(job, cap=np.minimum(caps, PROBE_AFTER), probe=0))
    share = (time.perf_counter() - t0) / K  # each target's seconds so far (timeout=)
    exp1 = np.zeros(K, bool) if first.expired is None else first.expired
    late = job.deadline is not None and time.perf_counter() > job.deadline
    if late:
        return first
    open_ = ~exp1 & (caps > PROBE_AFTER)
    undecided = open_ & (first.count == 0)
    iters, evals = first.iterations.copy(), first.fk_evaluations.copy()
    gave = np.zeros(K, bool)
    if undecided.any():
        u = np.flatnonzero(undecided)
        n = job.robot.dof
        pj = _subset(
            job, u, fixed=np.zeros((u.size, 0, n)), restarts=job.probe, num_solutions=1,
            mask=pm, cap=None, timeout=None, probe=0, lattice=True, wrap=True,
            pos_tol=probe_tol(job.robot, job.pos_tol),
        )  # fmt: skip
        t1 = time.perf_counter()
        po = run(pj)
        share += (time.perf_counter() - t1) / u.size  # counted for every target run again
        iters[u] += po.iterations
        evals[u] += po.fk_evaluations
        gave[u] = po.count == 0
    again = open_ & ~gave & ((first.count < S) if S > 1 else (first.count == 0))
    out = Outcome(
        first.solutions, first.count, first.best, iters, evals, first.attempts,
        first.timed_out, exp1.copy(), gave,
    )  # fmt: skip
    if again.any():
        a = np.flatnonzero(again)
        second = run(_subset(job, a, probe=0, spent=job.spent + share))
        out.solutions[a] = second.solutions
        out.count[a] = second.count
        out.best[a] = second.best
        out.attempts[a] = second.attempts
        iters[a] += second.iterations
        evals[a] += second.fk_evaluations
        assert out.expired is not None
        if second.expired is not None:
            out.expired[a] = second.expired
        out.timed_out = out.timed_out or second.timed_out
    return out
