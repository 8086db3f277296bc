"""Restart sampling: joint vectors within the limits, keyed by seed, target and attempt.

Restart ``r`` is uniform in a box around the middle of the limits that grows with ``r`` to
all of them (``START_WIDTH``, ``START_GROWTH`` below).

Every target ``k`` has its own stream, keyed by ``numpy.random.SeedSequence(seed)`` and the
target's index (or by ``SeedSequence(seed[k])`` when ``seed`` is a sequence of one seed per
target; the rule is :func:`fofly._seeding.target_seeds`); attempt ``a`` of target ``k``
draws its start from ``(key, k, a)`` alone.  So the same
seed gives the same starts, a target gets the same starts whichever batch it is in, and starts
can be drawn for any set of (target, attempt) pairs at once.

The draws are a counter-based hash (SplitMix64's finaliser, applied three times over the key,
the stream index and the attempt/joint counter), vectorised in numpy: one
``numpy.random.Generator`` per target costs about 15 us to build (0.15 s for 10,000 targets,
more than the solve itself), and a Generator cannot draw "attempt a of stream k" without
drawing everything before it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._seeding import target_seeds
from .lm import turn_into_range

__all__ = [
    "START_GROWTH",
    "START_WIDTH",
    "Streams",
    "branch_flips",
    "flip_start",
    "lattice_points",
    "lattice_steps",
    "start_box",
    "start_points",
    "streams",
]

_GOLD = np.uint64(0x9E3779B97F4A7C15)
_C1 = np.uint64(0xBF58476D1CE4E5B9)
_C2 = np.uint64(0x94D049BB133111EB)


def _mix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * _C1
    z = (z ^ (z >> np.uint64(27))) * _C2
    return z ^ (z >> np.uint64(31))


class Streams:
    """Per-target random streams: ``uniform(targets, attempts, n)`` in ``[0, 1)``."""

    def __init__(self, keys: np.ndarray, index: np.ndarray, entropy: Any) -> None:
        self.keys = keys  # (K, 2) uint64
        self.index = index  # (K,) uint64
        self.entropy = entropy

    def uniform(self, targets: np.ndarray, attempts: np.ndarray, n: int) -> np.ndarray:
        """``(M, n)`` uniforms for the (target, attempt) pairs ``targets[m], attempts[m]``."""
        k = self.keys[targets]
        with np.errstate(over="ignore"):
            s = _mix(k[:, 0] ^ _mix(self.index[targets] * _GOLD + k[:, 1]))
            c = attempts.astype(np.uint64)[:, None] * np.uint64(n) + np.arange(n, dtype=np.uint64)
            z = _mix(s[:, None] + (c + np.uint64(1)) * _GOLD)
        return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def streams(seed: Any, num_targets: int) -> Streams:
    """The streams of ``num_targets`` targets for ``seed`` (a :data:`fofly._seeding.Seed` or
    the :class:`fofly._seeding.TargetSeeds` made of it; see the module doc)."""
    ts = target_seeds(seed, num_targets)
    keys, index = ts.restart_keys()
    return Streams(keys, index, ts.entropy)


#: The start box grows with the attempts: random restart ``r`` of a target is drawn uniformly
#: from the central ``width(r) = min(1, START_WIDTH + (1 - START_WIDTH) r / START_GROWTH)``
#: of every joint's range, so the first starts lie near the middle of the box (73 % of the
#: attempts from its central 20 % converge on uniform YuMi targets, 42 % from anywhere in
#: it) and from restart ``START_GROWTH`` on they cover the whole box (targets near a limit).
#: Measured on 300 uniform targets per arm (compiled engine), against 4 starts from the
#: central 20 % and then the whole box: the same cost for one solution, and 8 solutions for
#: 20 % (yumi-left, kuka-iiwa14) to 1 % (franka-panda) fewer FK evaluations.
START_WIDTH = 0.2
START_GROWTH = 16


def start_points(
    st: Streams, targets: np.ndarray, restarts: np.ndarray, lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """``(M, n)`` start points: random restart ``restarts[m]`` of target ``targets[m]``, in
    the growing start box (:data:`START_WIDTH`, :data:`START_GROWTH`)."""
    lo, hi = np.asarray(lower, np.float64), np.asarray(upper, np.float64)
    u = st.uniform(targets, restarts, lo.shape[0])
    r = np.asarray(restarts, np.float64)
    width = np.minimum(1.0, START_WIDTH + (1.0 - START_WIDTH) * r / START_GROWTH)[:, None]
    u = (1.0 - width) / 2.0 + width * u
    return lo + (hi - lo) * u


def lattice_steps(n: int) -> np.ndarray:
    """``(n,)``: the additive recurrence of the ``R_n`` low-discrepancy sequence (Roberts'
    generalised golden ratio: ``alpha_j = g^-(j+1) mod 1``, ``g`` the root > 1 of
    ``x^(n+1) = x + 1``): the points ``frac(u_0 + r alpha)`` fill the unit cube evenly for
    every prefix of ``r = 0, 1, 2, ...``."""
    g = 2.0
    for _ in range(64):  # the fixed point of g = (1 + g)^(1 / (n + 1)), to the last bit
        g = (1.0 + g) ** (1.0 / (n + 1))
    return np.array([(1.0 / g) ** (j + 1) % 1.0 for j in range(n)], np.float64)


def lattice_points(
    st: Streams, targets: np.ndarray, restarts: np.ndarray, lower: np.ndarray,
    upper: np.ndarray, full: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """``(M, n)`` start points of a search for several solutions: restart ``r`` of target
    ``k`` is ``u = frac(u_0 + r alpha)`` (``u_0`` the target's uniform draw of restart 0,
    ``alpha`` = :func:`lattice_steps`) in the growing start box of :func:`start_points`,
    except that a joint of ``full`` (``(n,)`` bool: a range of a whole turn or more, where no
    middle is better than another) is drawn over all of its box from the first restart.

    A target's restarts spread over its joint space more evenly than independent draws, so
    its branches are met in fewer attempts (each restart is still a function of the
    target's stream and its index alone)."""
    lo, hi = np.asarray(lower, np.float64), np.asarray(upper, np.float64)
    n = lo.shape[0]
    r = np.asarray(restarts, np.float64)
    u0 = st.uniform(targets, np.zeros(r.shape[0], np.int64), n)
    x = u0 + r[:, None] * lattice_steps(n)
    u = x - np.floor(x)
    width = np.minimum(1.0, START_WIDTH + (1.0 - START_WIDTH) * r / START_GROWTH)[:, None]
    width = np.where(np.asarray(full, bool), 1.0, width)
    u = (1.0 - width) / 2.0 + width * u
    return lo + (hi - lo) * u


def branch_flips(n: int, num_solutions: int, full_pose: bool) -> int:
    """How many flipped starts each new solution queues (:func:`flip_start`): ``n - 2`` for a
    search of several solutions of the whole pose on a 6-joint arm, whose branches are
    isolated points (a redundant arm's, or a partial pose's, solutions form families that
    restarts meet anyway), else 0."""
    return n - 2 if num_solutions > 1 and n == 6 and full_pose else 0


def flip_start(q: np.ndarray, c: int, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Flipped start ``c`` (``0 .. n - 3``) of a solution ``q`` (n,): joint ``j = c + 1``
    negated and its two neighbours turned by pi, the identity ``R_a(x) R_b(y) R_a(z) =
    R_a(x + pi) R_b(-y) R_a(z + pi)`` of three axes in a row (exact for a spherical wrist's
    flip, a start next to another branch otherwise); each joint then moved by a whole turn
    into ``[lower, upper]`` where that fits (the attempt projects the rest).

    With several solutions asked for on a 6-joint arm, each new solution queues its ``n - 2``
    flips (:func:`branch_flips`), tried before the next lattice restart: a branch next to
    a found one is reached in a few iterations instead of waiting for a restart in its
    basin."""
    x = np.array(q, np.float64)
    j = c + 1
    x[j - 1] = x[j - 1] + np.pi
    x[j] = -x[j]
    x[j + 1] = x[j + 1] + np.pi
    lo, hi = np.asarray(lower, np.float64), np.asarray(upper, np.float64)
    return turn_into_range(x, lo, hi)


def start_box(robot: Any, circular: Any, num_solutions: int) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) the restarts are drawn from: the joint limits; with ``num_solutions > 1``
    a joint whose range spans more than 2 pi (``circular`` and not continuous) is drawn over
    one turn about its range's middle (its 2 pi twins are one solution,
    :mod:`fofly.ik.selection`: on a ±2 pi UR-like arm, 141 of 200 targets get 8 distinct
    solutions in 36 attempts each on average, against 130 in 37 from the whole range)."""
    lo = np.array(robot.lower, np.float64)
    hi = np.array(robot.upper, np.float64)
    if num_solutions > 1 and circular is not None:
        wide = np.asarray(circular, bool) & ~np.asarray(robot.continuous, bool)
        if wide.any():
            mid = (lo + hi) / 2.0
            lo = np.where(wide, mid - np.pi, lo)
            hi = np.where(wide, mid + np.pi, hi)
    return lo, hi
