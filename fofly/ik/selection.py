"""Which attempts become a target's solutions: the first ones, in attempt order, that converged
and lie at least ``min_distance`` (L-infinity, joint units) from every solution kept before;
a joint whose values lie on a circle (a continuous joint, or one whose range spans more than
2 pi: :func:`circular_joints`) has its difference measured on the circle
(``r = |d| mod 2 pi``, ``min(r, 2 pi - r)``), so 2 pi twins are one solution.

The rule reads only the attempts' own outcomes, in their order, so the solutions are the same
whether the attempts ran one after another or side by side (and whatever else was in the
batch); a target is *settled* once that rule cannot change any more.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "CONVERGED",
    "FAILED",
    "PENDING",
    "circular_joints",
    "full_turn_joints",
    "joint_distance",
    "order_by_distance",
    "select",
    "turn_nearest",
]

PENDING, CONVERGED, FAILED = 0, 1, 2
TWO_PI = 2.0 * math.pi
#: With ``num > 1``, a target that holds at least one solution stops looking once the last
#: ``max(PATIENCE, last + 1)`` attempts in a row (``last`` the index of the attempt that gave
#: its latest solution) added none: an arm with fewer branches than asked for (a UR target with
#: 4 real solutions of 8) does not spend its whole budget on them.
PATIENCE = 32


def circular_joints(robot: Any) -> np.ndarray:
    """(n,) bool: the joints measured on the circle, continuous ones and revolute ones whose
    range spans more than 2 pi (a ±2 pi UR joint: ``q`` and ``q + 2 pi`` are the same pose)."""
    cont = np.asarray(robot.continuous, dtype=bool)
    span = np.asarray(robot.upper, np.float64) - np.asarray(robot.lower, np.float64)
    prism = np.asarray(robot.prismatic, dtype=bool)
    return cont | ((span > TWO_PI) & ~prism)


#: A revolute joint whose range falls short of a whole turn by at most this (rad) is a full-turn
#: joint (:func:`full_turn_joints`): a URDF's ``3.14159`` stands for pi.
FULL_TURN_SLACK = 1e-4


def full_turn_joints(robot: Any) -> np.ndarray:
    """(n,) bool: the bounded revolute joints whose range spans a whole turn or more (within
    :data:`FULL_TURN_SLACK`): a ±pi or ±2 pi UR joint.  With ``num_solutions > 1`` their
    restarts are drawn over the whole start box from the first one
    (:func:`fofly.ik.sampling.lattice_points`), and a step that leaves the range through
    one end re-enters it a turn away (:class:`fofly.ik.lm.Solver`'s ``wrap``): the same
    pose, so a branch across the seam at ±pi is reached instead of stalling at a limit."""
    span = np.asarray(robot.upper, np.float64) - np.asarray(robot.lower, np.float64)
    cont = np.asarray(robot.continuous, dtype=bool)
    prism = np.asarray(robot.prismatic, dtype=bool)
    return (span >= TWO_PI - FULL_TURN_SLACK) & ~cont & ~prism


def _circle(diff: np.ndarray) -> np.ndarray:
    """``|d|`` (>= 0) measured on the circle: ``min(r, 2 pi - r)``, ``r = |d| mod 2 pi``."""
    r = np.fmod(diff, TWO_PI)  # exact; r == diff below 2 pi
    return np.minimum(r, TWO_PI - r)


def joint_distance(a: np.ndarray, b: np.ndarray, circular: np.ndarray | None = None) -> np.ndarray:
    """Per-joint ``|a - b|`` (broadcast), on the circle for the ``circular`` joints."""
    diff = np.abs(a - b)
    if circular is not None and circular.any():
        diff[..., circular] = _circle(diff[..., circular])
    return diff


def turn_nearest(
    q: np.ndarray, ref: np.ndarray, lower: np.ndarray, upper: np.ndarray, circular: np.ndarray
) -> np.ndarray:
    """``q`` (..., n) with each circular joint moved by whole turns to the value nearest
    ``ref`` that stays within ``[lower, upper]`` (the same pose; NaN stays NaN)."""
    if not circular.any():
        return q
    q = q.copy()
    x, r = q[..., circular], np.broadcast_to(ref, q.shape)[..., circular]
    lo, hi = lower[circular], upper[circular]
    k = np.round((r - x) / TWO_PI)
    best = x
    for dk in (0.0, -1.0, 1.0):  # the rounded turn, else a neighbour inside the limits
        y = x + (k + dk) * TWO_PI
        ok = (y >= lo) & (y <= hi) & (np.abs(y - r) < np.abs(best - r))
        best = np.where(ok, y, best)
    q[..., circular] = best
    return q


def select(
    status: np.ndarray,
    joints: np.ndarray,
    num: int,
    min_distance: float,
    circular: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(chosen attempt indices (K, num) -1 padded, count (K,), settled (K,)).

    ``status`` (K, A) holds PENDING / CONVERGED / FAILED per attempt, ``joints`` (K, A, n)
    the attempts' final joints (continuous joints wrapped to ``(-pi, pi]``), ``circular``
    ``(n,)`` bool the continuous joints (or None).  Only the resolved prefix of each target's
    attempts counts.
    """
    K, A = status.shape
    unresolved = status == PENDING
    prefix = np.where(unresolved.any(1), unresolved.argmax(1), A)
    chosen = np.full((K, num), -1, dtype=np.int64)
    count = np.zeros(K, dtype=np.int64)
    if num == 1:  # the first converged attempt of the resolved prefix (the loop's answer)
        cand = (status == CONVERGED) & (np.arange(A) < prefix[:, None])
        has = cand.any(1)
        chosen[has, 0] = cand.argmax(1)[has]
        count[has] = 1
        return chosen, count, (count >= num) | (prefix >= A)
    rows = np.arange(K)
    last = np.full(K, -1, dtype=np.int64)  # the attempt of the latest solution
    stopped = np.zeros(K, dtype=bool)  # out of patience (PATIENCE)
    for a in range(int(prefix.max(initial=0))):  # only resolved attempts can be chosen
        live = (a < prefix) & ~stopped
        cand = (status[:, a] == CONVERGED) & live & (count < num)
        far = cand.copy()
        for s in range(min(num, a) if cand.any() else 0):
            c = chosen[:, s]
            has = c >= 0
            if not has.any():
                break
            d = joint_distance(joints[rows, a], joints[rows, np.maximum(c, 0)], circular).max(-1)
            far &= ~has | (d >= min_distance)
        idx = np.flatnonzero(far)
        chosen[idx, count[idx]] = a
        count[idx] += 1
        last[idx] = a
        gap = a - last
        stopped |= live & (count >= 1) & (count < num) & (gap >= np.maximum(PATIENCE, last + 1))
    settled = (count >= num) | (prefix >= A) | stopped
    return chosen, count, settled


def order_by_distance(
    solutions: np.ndarray, count: np.ndarray, ref: np.ndarray, circular: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``solutions`` (K, S, n) reordered by Euclidean distance to ``ref`` ((n,) or (K, n)),
    the ``circular`` joints measured on the circle, nearest first; the NaN slots (beyond
    ``count``) stay last (a stable sort: ties keep attempt order)."""
    diff = joint_distance(solutions, np.asarray(ref)[..., None, :], circular)
    d = np.sqrt((diff**2).sum(-1))
    d = np.where(np.arange(solutions.shape[1]) < count[:, None], d, np.inf)
    order = np.argsort(d, axis=1, kind="stable")
    return np.take_along_axis(solutions, order[..., None], 1), order
