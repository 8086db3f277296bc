"""Batched damped least squares (Levenberg-Marquardt) on joint vectors, limits by construction.

One iteration, for every active row at once, in the batch-last layout of
:meth:`fofly.robots.Robot.pose_and_jacobian` (every quantity a vector over the rows):

* residual ``e = (w (p* - p), log(R* R^T))`` (position weighted by ``w = 1 / reach`` so both
  parts are O(1); orientation the rotation vector of the error);
* active set: a joint at a limit whose descent direction ``(J^T e)_j`` points out of the box
  is frozen (its Jacobian column zeroed) for the step;
* step ``dq = J^T (J J^T + lambda I)^{-1} e`` (6 x 6 system for n >= 6 joints, else the n x n
  joint-space form), damping ``lambda = mu E + lambda_0`` with ``E = |e|^2 / 2`` and ``mu``
  adapted (halved after a step that lowers ``E``, times 4 after one that does not: the step
  is then rejected);
* the new point ``clip(q + dq, lower, upper)``: a projected step, so every iterate (hence
  every returned joint vector, converged or not) is inside the limits; a continuous joint is
  not projected (:func:`clip_bounds`), and an attempt's end point has it wrapped to
  ``(-pi, pi]`` (:func:`wrap_turn`);
* a row stops when it converges, runs ``max_iter`` iterations, lets its damping run away, or
  fails a progress check (:func:`stalled`).

The systems are solved by an elementwise Cholesky factorisation written out over the rows
(no LAPACK call per row, no BLAS call over the batch): every row's arithmetic is the same
whatever else is in the batch, so a target's solutions do not depend on its batch.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ._backend import Backend

__all__ = [
    "TWO_PI",
    "LMState",
    "Solver",
    "clip_bounds",
    "position_weight",
    "stalled",
    "turn_into_range",
    "wrap_turn",
]

MU_START = 0.3
MU_MIN = 1e-6
MU_MAX = 1e8  # a row whose damping grows past this is stuck: it fails
LAMBDA_0 = 1e-12
#: Every ``STALL_EVERY`` iterations a row must have cut its cost ``E`` to below
#: ``STALL_RATIO`` times the cost at the previous check, or it stops (a local minimum or a
#: limit it cannot leave: a fresh start is cheaper than waiting out ``max_iter``).
STALL_EVERY = 4
STALL_RATIO = 0.5
#: Rows of ``R* R^T`` flattened (3 i + j) whose difference is twice the rotation's axis part.
_SKEW_PLUS = [7, 2, 3]
_SKEW_MINUS = [5, 6, 1]


def _copy(x: Any) -> Any:
    return x.copy() if isinstance(x, np.ndarray) else x.clone()


def _cholesky_solve(A: Any, b: Any, sqrt: Any = None) -> Any:
    """Solve ``A x = b`` for SPD ``A`` (m, m, B) and ``b`` (m, B), row by row elementwise
    (numpy or torch; ``sqrt`` the backend's, else ``** 0.5``)."""
    m = A.shape[0]
    L = A * 0.0
    for j in range(m):
        s = _copy(A[j:, j])
        for k in range(j):
            s -= L[j:, k] * L[j, k]
        d = s[0] ** 0.5 if sqrt is None else sqrt(s[0])
        L[j, j] = d
        if j + 1 < m:
            L[j + 1 :, j] = s[1:] / d
    y = _copy(b)
    for k in range(m):
        y[k] /= L[k, k]
        if k + 1 < m:
            y[k + 1 :] -= L[k + 1 :, k] * y[k]
    for k in range(m - 1, -1, -1):
        y[k] /= L[k, k]
        if k:
            y[:k] -= L[k, :k] * y[k]
    return y


@dataclass(slots=True, eq=False)
class LMState:
    """The rows being iterated, batch axis last: joints, pose, Jacobian, residual, damping,
    counters.

    The numbers (:data:`NUMBERS`) are arrays of the backend (numpy or torch); the bookkeeping
    (:data:`BOOK`: which target and attempt a row is, its iteration count) is numpy.
    """

    bk: Backend
    q: Any  # (n, B) joints
    M: Any  # (4, 3, B) pose columns
    J: Any  # (6, n, B) weighted Jacobian
    e: Any  # (6, B) residual
    E: Any  # (B,) cost |e|^2 / 2
    pos: Any  # (B,) position error
    rot: Any  # (B,) orientation error
    mu: Any  # (B,) damping factor
    Ec: Any  # (B,) cost at the last progress check
    target: np.ndarray  # (B,) target index
    attempt: np.ndarray  # (B,) attempt index
    it: np.ndarray  # (B,) iterations run

    NUMBERS: ClassVar[tuple[str, ...]] = ("E", "Ec", "J", "M", "e", "mu", "pos", "q", "rot")
    BOOK: ClassVar[tuple[str, ...]] = ("attempt", "it", "target")

    def take(self, idx: np.ndarray) -> LMState:
        """The rows ``idx`` (batch axis last everywhere)."""
        ti = self.bk.index(idx)
        kw = {k: getattr(self, k)[..., ti] for k in self.NUMBERS}
        kw.update({k: getattr(self, k)[idx] for k in self.BOOK})
        return LMState(self.bk, **kw)

    @staticmethod
    def concat(a: LMState, b: LMState) -> LMState:
        """The rows of ``a`` then those of ``b``."""
        kw = {k: a.bk.concat([getattr(a, k), getattr(b, k)]) for k in LMState.NUMBERS}
        kw.update({k: np.concatenate([getattr(a, k), getattr(b, k)]) for k in LMState.BOOK})
        return LMState(a.bk, **kw)

    @property
    def size(self) -> int:
        return int(self.q.shape[-1])


_WEIGHTS: weakref.WeakKeyDictionary[Any, float] = weakref.WeakKeyDictionary()


def position_weight(robot: Any) -> float:
    """``w = 1 / reach``: the residual's position weight (both parts O(1)); ``reach`` the
    longest lever arm of a revolute joint at the middle of the box (cached per robot)."""
    w = _WEIGHTS.get(robot)
    if w is None:
        w = _WEIGHTS[robot] = _position_weight(robot)
    return w


def _position_weight(robot: Any) -> float:
    mid = (np.asarray(robot.lower, np.float64) + np.asarray(robot.upper, np.float64)) / 2.0
    J = robot.pose_and_jacobian(mid[:, None].copy(), batch_last=True)[1][:, :, 0]
    arms = np.linalg.norm(J[:3], axis=0)[~robot.prismatic]
    return 1.0 / (float(arms.max()) if arms.size and arms.max() > 0 else 1.0)


def clip_bounds(robot: Any) -> tuple[np.ndarray, np.ndarray]:
    """The box the iteration projects onto: the limits, and ``-inf, inf`` for a continuous
    joint (never stopped; its solutions are wrapped afterwards, :func:`wrap_turn`)."""
    lower = np.array(robot.lower, dtype=np.float64)
    upper = np.array(robot.upper, dtype=np.float64)
    cont = np.asarray(robot.continuous, dtype=bool)
    lower[cont], upper[cont] = -np.inf, np.inf
    return lower, upper


TWO_PI = 2.0 * math.pi


def wrap_turn(q: np.ndarray, continuous: np.ndarray) -> np.ndarray:
    """``q`` (..., n) with its continuous joints wrapped to ``(-pi, pi]`` (in place; values
    already there keep their bits).  The compiled engine's ``_wrap`` does the same operations.
    """
    if not continuous.any():
        return q
    x = q[..., continuous]
    out = (x > math.pi) | (x <= -math.pi)
    if out.any():
        r = np.fmod(math.pi - x, TWO_PI)  # exact
        r = np.where(r < 0.0, r + TWO_PI, r)
        w = math.pi - r
        w = np.where(w <= -math.pi, w + TWO_PI, w)
        q[..., continuous] = np.where(out, w, x)
    return q


def turn_into_range(x: Any, lo: Any, hi: Any, joints: Any = None, xp: Any = np) -> Any:
    """``x`` with each value above ``hi`` (below ``lo``) moved down (up) a whole turn where
    that lands within ``[lo, hi]``, the others as they are (only the ``joints``, a bool mask,
    when given; ``xp`` the array module).  The compiled engine's ``_turn_into_range`` does
    the same operations."""
    down, up = x - TWO_PI, x + TWO_PI
    above, below = (x > hi) & (down >= lo), (x < lo) & (up <= hi)
    if joints is not None:
        above, below = joints & above, joints & below
    return xp.where(above, down, xp.where(below, up, x))


def stalled(s: LMState) -> np.ndarray:
    """Rows that failed their progress check this iteration (and advance the checkpoint)."""
    check = (s.it > 0) & (s.it % STALL_EVERY == 0)
    if not check.any():
        return check
    bad = check & s.bk.to_numpy(s.E > STALL_RATIO * s.Ec)
    s.Ec = s.bk.xp.where(s.bk.index(check), s.E, s.Ec)
    return bad


class Solver:
    """The per-robot constants and the batched iteration."""

    def __init__(
        self, robot: Any, targets34T: np.ndarray, bk: Backend | None = None, mask: Any = None,
        wrap: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """``wrap`` ``(n,)`` bool (or None): joints a step may carry out of the range through
        one end and back in a turn away (:func:`fofly.ik.selection.full_turn_joints`): the
        step's value less (or plus) 2 pi where that lies within the limits, then projected;
        those joints are never frozen at a limit."""
        self.robot = robot
        self.mask = None if mask is None or mask.full else mask  # a fofly.ik.mask.Mask
        self.bk = bk = bk or Backend()
        self.n = robot.dof
        lower, upper = clip_bounds(robot)
        self.lower, self.upper = bk.asarray(lower[:, None]), bk.asarray(upper[:, None])
        self.targets = bk.asarray(targets34T)  # (4, 3, K): columns of each target's top rows
        self.w = position_weight(robot)
        self.wrap = None
        if wrap is not None and np.asarray(wrap, bool).any():
            self.wrap = bk.asarray(np.asarray(wrap, bool)[:, None]) > 0.5  # bool, (n, 1)

    # -- evaluation ------------------------------------------------------------------------
    def evaluate(self, q: np.ndarray, target: np.ndarray) -> tuple[Any, ...]:
        """Pose columns, weighted Jacobian, residual, cost, position and rotation errors."""
        xp = self.bk.xp
        M, J = self.robot.pose_and_jacobian(q, batch_last=True)
        T = self.targets[..., self.bk.index(target)]
        dp = T[3] - M[3]
        d2 = dp * dp
        pos = self.bk.sqrt(d2[0] + d2[1] + d2[2])
        R = T[0][:, None] * M[0][None] + T[1][:, None] * M[1][None]
        R += T[2][:, None] * M[2][None]  # R* R^T (3, 3, B)
        Rf = R.reshape(9, -1)  # entry (i, j) at 3 i + j
        w = 0.5 * (Rf[_SKEW_PLUS] - Rf[_SKEW_MINUS])  # (R21 - R12, R02 - R20, R10 - R01) / 2
        c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
        w2 = w * w
        sn = self.bk.sqrt(w2[0] + w2[1] + w2[2])
        rot = self.bk.arctan2(sn, c)
        if self.mask is not None:
            return self._masked(M, J, T, dp, w, c, sn, rot)
        f = xp.where(sn > 1e-300, rot / self.bk.floor(sn, 1e-300), 1.0)
        e = self.bk.concat0([dp * self.w, w * f])
        J[:3] *= self.w
        E = _half_sq(e)
        return M, J, e, E, pos, rot

    def _masked(
        self, M: Any, J: Any, T: Any, dp: Any, w: Any, c: Any, sn: Any, rot: Any
    ) -> tuple[Any, ...]:
        """:meth:`evaluate` under a partial-pose mask (:mod:`fofly.ik.mask`; the compiled
        engine's ``_evaluate`` does the same operations)."""
        bk, xp, mk = self.bk, self.bk.xp, self.mask
        assert mk is not None
        if mk.bounds is not None:
            return self._tolerated(M, J, T, dp, w, sn, rot)
        sc = [float(x) for x in mk.scale]
        ct = [float(x) for x in mk.counted]
        d2 = dp * dp
        pos = bk.sqrt((d2[0] * ct[0] + d2[1] * ct[1]) + d2[2] * ct[2])
        ep = [dp[i] * (self.w * sc[i]) for i in range(3)]
        for i in range(3):
            J[i] *= self.w * sc[i]
        if mk.axis >= 0:  # the tool axis a onto the target's a*: theta (a x a*) / |a x a*|
            a, b = M[mk.axis], T[mk.axis]
            cr = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
            s2 = bk.sqrt((cr[0] * cr[0] + cr[1] * cr[1]) + cr[2] * cr[2])
            rot = bk.arctan2(s2, (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2])
            f = xp.where(s2 > 1e-300, rot / bk.floor(s2, 1e-300), 1.0)
            er = [cr[i] * f for i in range(3)]
            aJ = (a[0][None] * J[3] + a[1][None] * J[4]) + a[2][None] * J[5]  # (n, B)
            for i in range(3):
                J[3 + i] -= a[i][None] * aJ  # a spin about the axis changes nothing
        else:
            f = xp.where(sn > 1e-300, rot / bk.floor(sn, 1e-300), 1.0)
            v = [w[i] * f for i in range(3)]
            er = [v[i] * sc[3 + i] for i in range(3)]
            for i in range(3):
                J[3 + i] *= sc[3 + i]
            if not all(ct[3:]):
                rot = bk.sqrt((v[0] * v[0] * ct[3] + v[1] * v[1] * ct[4]) + v[2] * v[2] * ct[5])
        e = xp.stack(ep + er)
        return M, J, e, _half_sq(e), pos, rot

    def _tolerated(
        self, M: Any, J: Any, T: Any, dp: Any, w: Any, sn: Any, rot: Any
    ) -> tuple[Any, ...]:
        """:meth:`evaluate` under per-axis tolerances (:mod:`fofly.ik.mask`): the position
        difference and the rotation vector turned into the target frame, each component less
        its bound toward 0, the Jacobian's rows turned likewise, zeroed for an axis whose
        bound is infinite (the compiled engine's ``_tolerated``, operation for operation)."""
        bk, xp, mk = self.bk, self.bk.xp, self.mask
        assert mk is not None and mk.bounds is not None
        b = [float(x) for x in mk.bounds]
        f = xp.where(sn > 1e-300, rot / bk.floor(sn, 1e-300), 1.0)
        v = [w[i] * f for i in range(3)]

        def dead(x: Any, bound: float) -> Any:
            return xp.where(x > bound, x - bound, xp.where(x < -bound, x + bound, 0.0))

        pt, rt, Jn = [], [], []
        for i in range(3):
            a = T[i]  # column i of R*: the target's axis i, (3, B)
            pt.append(dead((a[0] * dp[0] + a[1] * dp[1]) + a[2] * dp[2], b[i]))
            rt.append(dead((a[0] * v[0] + a[1] * v[1]) + a[2] * v[2], b[3 + i]))
        for i in range(3):  # an axis with an infinite bound is free: its row zeroed
            a = T[i]
            fp = self.w if math.isfinite(b[i]) else 0.0
            Jn.append(((a[0][None] * J[0] + a[1][None] * J[1]) + a[2][None] * J[2]) * fp)
        for i in range(3):
            a = T[i]
            fr = 1.0 if math.isfinite(b[3 + i]) else 0.0
            Jn.append(((a[0][None] * J[3] + a[1][None] * J[4]) + a[2][None] * J[5]) * fr)
        e = xp.stack([pt[0] * self.w, pt[1] * self.w, pt[2] * self.w, rt[0], rt[1], rt[2]])
        pos = bk.sqrt((pt[0] * pt[0] + pt[1] * pt[1]) + pt[2] * pt[2])
        rot = bk.sqrt((rt[0] * rt[0] + rt[1] * rt[1]) + rt[2] * rt[2])
        return M, xp.stack(Jn), e, _half_sq(e), pos, rot

    def start(self, q: np.ndarray, target: np.ndarray, attempt: np.ndarray) -> LMState:
        """Rows from start points ``q`` (n, B) (projected into the box)."""
        q = self.bk.clip(self.bk.asarray(q), self.lower, self.upper)
        M, J, e, E, pos, rot = self.evaluate(q, target)
        b = q.shape[1]
        return LMState(
            self.bk, q=q, M=M, J=J, e=e, E=E, pos=pos, rot=rot, target=target,
            attempt=attempt, mu=self.bk.full(b, MU_START), it=np.zeros(b, np.int64),
            Ec=self.bk.copy(E),
        )  # fmt: skip

    # -- one iteration ---------------------------------------------------------------------
    def step(self, s: LMState) -> LMState:
        """One damped step for every row; rejected steps keep the row's point."""
        bk, xp = self.bk, self.bk.xp
        J, e, q = s.J, s.e, s.q
        g = _sum_rows(J * e[:, None])  # (n, B): J^T e, the descent direction
        at_lo = q <= self.lower
        at_hi = q >= self.upper
        free = ~((at_lo & (g < 0)) | (at_hi & (g > 0)))
        if self.wrap is not None:
            free = free | self.wrap
        Jm = J * free
        lam = s.mu * s.E + LAMBDA_0
        if self.n >= 6:
            A = Jm[:, None, 0] * Jm[None, :, 0]
            for i in range(1, self.n):
                A += Jm[:, None, i] * Jm[None, :, i]
            d = bk.arange(6)
            A[d, d] += lam
            y = _cholesky_solve(A, e, bk.sqrt)
            dq = _sum_rows(Jm * y[:, None])
        else:
            A = Jm[0][:, None] * Jm[0][None]
            for r in range(1, 6):
                A += Jm[r][:, None] * Jm[r][None]
            d = bk.arange(self.n)
            A[d, d] += lam
            dq = _cholesky_solve(A, g * free, bk.sqrt)
        x = q + dq
        if self.wrap is not None:  # out through one end, back in a turn away (same pose)
            x = turn_into_range(x, self.lower, self.upper, self.wrap, xp)
        qn = bk.clip(x, self.lower, self.upper)
        M, Jn, en, En, pos, rot = self.evaluate(qn, s.target)
        ok = En < s.E
        rej_np = np.flatnonzero(~bk.to_numpy(ok))
        if rej_np.size:  # a rejected step keeps the row's point (most steps are accepted)
            rej = bk.index(rej_np)
            qn[:, rej] = q[:, rej]
            M[..., rej] = s.M[..., rej]
            Jn[..., rej] = J[..., rej]
            en[:, rej] = e[:, rej]
            En[rej], pos[rej], rot[rej] = s.E[rej], s.pos[rej], s.rot[rej]
        return LMState(
            bk, q=qn, M=M, J=Jn, e=en, E=En, pos=pos, rot=rot,
            mu=xp.where(ok, bk.floor(s.mu * 0.5, MU_MIN), s.mu * 4.0),
            it=s.it + 1, Ec=s.Ec, target=s.target, attempt=s.attempt,
        )  # fmt: skip


def _half_sq(e: np.ndarray) -> np.ndarray:
    """``|e|^2 / 2`` per row, summed in a fixed order."""
    e2 = e * e
    E = e2[0] + e2[1]
    for r in range(2, e.shape[0]):
        E += e2[r]
    return 0.5 * E


def _sum_rows(P: Any) -> Any:
    """``P[0] + P[1] + ...`` over the first axis, in that order (a fresh array)."""
    out = P[0] + P[1]
    for r in range(2, P.shape[0]):
        out += P[r]
    return out
