"""The compiled IK engine: the iteration of :mod:`fofly.ik.lm`, one row at a time, in numba.

:func:`fofly.ik.solve` runs here for numpy input when numba is installed (``pip install
'fofly[fast]'``; ``engine="numba"`` asks for it, ``engine="array"`` for the numpy/torch
engine).  The algorithm is the array engine's, operation for operation:

* the pose and Jacobian from the robot's public factors (:attr:`fofly.robots.Robot.factors`),
  every product and sum in the order of the FK kernel (so the same bits as
  :meth:`~fofly.robots.Robot.pose_and_jacobian`);
* the residual, the active set, the damped 6 x 6 (or n x n) system solved by the same
  Cholesky sequence, the projected step, the damping rule and the stop tests of
  :class:`fofly.ik.lm.Solver` and :func:`fofly.ik.lm.stalled`;
* the starts of :mod:`fofly.ik.sampling` (the same hash, the same growing start box) and
  the selection rule of :mod:`fofly.ik.selection` (the first converged attempts in attempt
  order, pairwise ``min_distance`` apart).

A target's attempts run one after another and stop as soon as its solutions are settled:
no per-step array overhead (the array engine pays ~0.5 ms of numpy calls per iteration, so
one target takes 5-10 ms there) and no work on attempts past the answer.  The two engines
differ in one function: numpy's ``arctan2`` (vectorised) and the C library's (here) may
differ in the last bit, so an attempt decided by its last bits may end differently; each
engine on its own gives the same solutions for the same seed whatever the batch.

The first call in a fresh install compiles the kernel (13-15 s on a 2-core machine); numba
caches it beside this module, and later processes load it in well under a second.  Caching
is best-effort (:func:`fofly._jit.jit`): without a usable cache the kernel
compiles in memory, with one warning, and the solve goes on.
"""

from __future__ import annotations

import math
import sys
import time
import weakref
from typing import Any

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .._jit import call, jit
from ..robots.compiled import pose_jacobian, pose_rows
from .engine import Job, Outcome
from .lm import (
    LAMBDA_0,
    MU_MAX,
    MU_MIN,
    MU_START,
    STALL_EVERY,
    STALL_RATIO,
    TWO_PI,
    clip_bounds,
    position_weight,
)
from .mask import parse_mask
from .probe import PROBE_AFTER, PROBE_TOL_FLOOR, probe_mask
from .sampling import START_GROWTH, START_WIDTH, branch_flips, lattice_steps, start_box
from .selection import PATIENCE, full_turn_joints

__all__ = [
    "lattice_point",
    "monotonic",
    "run_compiled",
    "run_one",
    "run_targets",
    "start_point",
    "stream_key",
]

#: The kernel reads a monotonic clock before every attempt (:func:`monotonic`) and returns to
#: Python after at most ``YIELD_S`` seconds (plus the attempt under way), so a KeyboardInterrupt
#: is seen within about that long, and the next call goes on where the last one stopped.
YIELD_S = 0.05

_GOLD = np.uint64(0x9E3779B97F4A7C15)
_C1 = np.uint64(0xBF58476D1CE4E5B9)
_C2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_INV53 = 1.0 / 9007199254740992.0

CONVERGED, FAILED = 1, 2


#: ``CLOCK_MONOTONIC`` of ``clock_gettime`` (POSIX): Linux's, macOS's
_CLOCK_MONOTONIC = 6 if sys.platform == "darwin" else 1


@intrinsic
def _clock(typingctx):  # pragma: no cover - compiled
    """Seconds of ``clock_gettime(CLOCK_MONOTONIC)``, called from compiled code (the C
    library's symbol, so the kernels that read it are still cached)."""

    def codegen(context, builder, signature, args):
        i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        ts_t = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, ts_t.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, ts_t)
        builder.call(fn, [ir.Constant(i32, _CLOCK_MONOTONIC), ts])
        zero = ir.Constant(i32, 0)
        sec = builder.load(builder.gep(ts, [zero, zero]))
        ns = builder.load(builder.gep(ts, [zero, ir.Constant(i32, 1)]))
        frac = builder.fmul(builder.sitofp(ns, f64), ir.Constant(f64, 1e-9))
        return builder.fadd(builder.sitofp(sec, f64), frac)

    return types.float64(), codegen


@jit(nogil=True)
def monotonic():
    """Seconds on the monotonic clock the kernel reads (compiled; for the tests)."""
    return _clock()


@jit(nogil=True)
def _mix(z):
    z = (z ^ (z >> _S30)) * _C1
    z = (z ^ (z >> _S27)) * _C2
    return z ^ (z >> _S31)


@jit(nogil=True)
def stream_key(key, index):
    """The stream of a target: its key ``(2,)`` uint64 and index (:mod:`fofly.ik.sampling`)."""
    return _mix(key[0] ^ _mix(index * _GOLD + key[1]))


@jit(nogil=True)
def start_point(s_key, restart, lo, hi, box, q):
    """Random restart ``restart`` of stream ``s_key`` into ``q``: :func:`fofly.ik.sampling.
    start_points`, one row (``box`` = (START_WIDTH, START_GROWTH), the growing start box)."""
    width0, growth = box
    width = min(1.0, width0 + (1.0 - width0) * np.float64(restart) / growth)
    n = q.shape[0]
    for j in range(n):
        c = np.uint64(restart) * np.uint64(n) + np.uint64(j)
        z = _mix(s_key + (c + _ONE) * _GOLD)
        u = np.float64(z >> _S11) * _INV53
        u = (1.0 - width) / 2.0 + width * u
        q[j] = lo[j] + (hi[j] - lo[j]) * u


@jit(nogil=True)
def lattice_point(s_key, restart, lo, hi, box, alpha, full, q):
    """Restart ``restart`` of stream ``s_key`` into ``q`` for a search of several solutions:
    :func:`fofly.ik.sampling.lattice_points`, one row (``alpha`` the lattice's steps,
    ``full`` the joints drawn over all of the box from the first restart)."""
    width0, growth = box
    r = np.float64(restart)
    width = min(1.0, width0 + (1.0 - width0) * r / growth)
    n = q.shape[0]
    for j in range(n):
        z = _mix(s_key + (np.uint64(j) + _ONE) * _GOLD)  # restart 0's draw
        x = np.float64(z >> _S11) * _INV53 + r * alpha[j]
        u = x - math.floor(x)
        w = 1.0 if full[j] else width
        u = (1.0 - w) / 2.0 + w * u
        q[j] = lo[j] + (hi[j] - lo[j]) * u


@jit(nogil=True, inline="always")
def _turn_into_range(x, lo, hi):
    """``x`` moved down (up) a whole turn when above ``hi`` (below ``lo``) and that lands
    within ``[lo, hi]``: :func:`fofly.ik.lm.turn_into_range`, one value."""
    if x > hi and x - TWO_PI >= lo:
        return x - TWO_PI
    if x < lo and x + TWO_PI <= hi:
        return x + TWO_PI
    return x


@jit(nogil=True)
def _flip(src, c, lo, hi, q):
    """Flipped start ``c`` of the solution ``src`` into ``q``: :func:`fofly.ik.sampling.
    flip_start` (``lo`` / ``hi`` the projection box)."""
    n = q.shape[0]
    for i in range(n):
        q[i] = src[i]
    j = c + 1
    q[j - 1] = q[j - 1] + math.pi
    q[j] = -q[j]
    q[j + 1] = q[j + 1] + math.pi
    for i in range(n):
        q[i] = _turn_into_range(q[i], lo[i], hi[i])


@jit(nogil=True, inline="always")
def _rr(T, M, a, b):
    """Entry ``(a, b)`` of ``R* R^T``."""
    return (T[a, 0] * M[b, 0] + T[a, 1] * M[b, 1]) + T[a, 2] * M[b, 2]


@jit(nogil=True, inline="always")
def _dead(x, b):
    """``x`` less its bound ``b`` toward 0 (0 inside ``[-b, b]``): the part of an error
    component beyond its tolerance (:func:`fofly.ik.mask.tolerated_errors`)."""
    if x > b:
        return x - b
    if x < -b:
        return x + b
    return 0.0


@jit(nogil=True)
def _tolerated(T, J, e, dx, dy, dz, v0, v1, v2, b, w_pos):
    """The residual ``e`` and Jacobian ``J`` of per-axis tolerances (``b`` (6,) the bounds):
    the position difference ``(dx, dy, dz)`` and the rotation vector ``v`` of the error, both
    in the base frame, turned into the target frame (``R*^T``), each component less its bound
    toward 0; the Jacobian's rows turned likewise, those of an axis whose bound is infinite
    zeroed (free), the others kept (a step holds a component that lies within its bound);
    the position rows weighted by ``w_pos``.  Returns the (position,
    orientation) errors: the lengths of the parts beyond the bounds (the operations of
    :meth:`fofly.ik.lm.Solver._tolerated`)."""
    pt0 = _dead((T[0, 0] * dx + T[1, 0] * dy) + T[2, 0] * dz, b[0])
    pt1 = _dead((T[0, 1] * dx + T[1, 1] * dy) + T[2, 1] * dz, b[1])
    pt2 = _dead((T[0, 2] * dx + T[1, 2] * dy) + T[2, 2] * dz, b[2])
    rt0 = _dead((T[0, 0] * v0 + T[1, 0] * v1) + T[2, 0] * v2, b[3])
    rt1 = _dead((T[0, 1] * v0 + T[1, 1] * v1) + T[2, 1] * v2, b[4])
    rt2 = _dead((T[0, 2] * v0 + T[1, 2] * v1) + T[2, 2] * v2, b[5])
    e[0], e[1], e[2] = pt0 * w_pos, pt1 * w_pos, pt2 * w_pos
    e[3], e[4], e[5] = rt0, rt1, rt2
    f0 = w_pos if b[0] < math.inf else 0.0
    f1 = w_pos if b[1] < math.inf else 0.0
    f2 = w_pos if b[2] < math.inf else 0.0
    g0 = 1.0 if b[3] < math.inf else 0.0
    g1 = 1.0 if b[4] < math.inf else 0.0
    g2 = 1.0 if b[5] < math.inf else 0.0
    for j in range(J.shape[1]):
        x0, x1, x2 = J[0, j], J[1, j], J[2, j]
        y0, y1, y2 = J[3, j], J[4, j], J[5, j]
        J[0, j] = ((T[0, 0] * x0 + T[1, 0] * x1) + T[2, 0] * x2) * f0
        J[1, j] = ((T[0, 1] * x0 + T[1, 1] * x1) + T[2, 1] * x2) * f1
        J[2, j] = ((T[0, 2] * x0 + T[1, 2] * x1) + T[2, 2] * x2) * f2
        J[3, j] = ((T[0, 0] * y0 + T[1, 0] * y1) + T[2, 0] * y2) * g0
        J[4, j] = ((T[0, 1] * y0 + T[1, 1] * y1) + T[2, 1] * y2) * g1
        J[5, j] = ((T[0, 2] * y0 + T[1, 2] * y1) + T[2, 2] * y2) * g2
    pos = math.sqrt((pt0 * pt0 + pt1 * pt1) + pt2 * pt2)
    return pos, math.sqrt((rt0 * rt0 + rt1 * rt1) + rt2 * rt2)


@jit(nogil=True)
def _evaluate(bases, c0, axes, prism, w_pos, T, q, frames, M, J, e, mk):
    """Pose, weighted Jacobian and residual ``e`` of ``q``: returns (E, pos, rot).

    ``mk`` = (mode, scale (6,), counted (6,)) of the mask (:class:`fofly.ik.mask.Mask`; mode
    -1 the whole pose): the operations of :meth:`fofly.ik.lm.Solver._masked`."""
    mode, sc, ct = mk
    pose_jacobian(bases, c0, axes, prism, q, frames, M, J)
    dx, dy, dz = T[0, 3] - M[0, 3], T[1, 3] - M[1, 3], T[2, 3] - M[2, 3]
    w0 = 0.5 * (_rr(T, M, 2, 1) - _rr(T, M, 1, 2))
    w1 = 0.5 * (_rr(T, M, 0, 2) - _rr(T, M, 2, 0))
    w2 = 0.5 * (_rr(T, M, 1, 0) - _rr(T, M, 0, 1))
    c = 0.5 * (((_rr(T, M, 0, 0) + _rr(T, M, 1, 1)) + _rr(T, M, 2, 2)) - 1.0)
    sn = math.sqrt((w0 * w0 + w1 * w1) + w2 * w2)
    rot = math.atan2(sn, c)
    if mode == -1:
        pos = math.sqrt((dx * dx + dy * dy) + dz * dz)
        f = rot / sn if sn > 1e-300 else 1.0
        e[0], e[1], e[2] = dx * w_pos, dy * w_pos, dz * w_pos
        e[3], e[4], e[5] = w0 * f, w1 * f, w2 * f
        for i in range(J.shape[1]):
            J[0, i] *= w_pos
            J[1, i] *= w_pos
            J[2, i] *= w_pos
    elif mode == 4:  # per-axis tolerances in the target frame: ``sc`` holds the bounds
        f = rot / sn if sn > 1e-300 else 1.0
        pos, rot = _tolerated(T, J, e, dx, dy, dz, w0 * f, w1 * f, w2 * f, sc, w_pos)
    else:
        pos = math.sqrt(((dx * dx) * ct[0] + (dy * dy) * ct[1]) + (dz * dz) * ct[2])
        e[0], e[1], e[2] = dx * (w_pos * sc[0]), dy * (w_pos * sc[1]), dz * (w_pos * sc[2])
        for i in range(J.shape[1]):
            J[0, i] *= w_pos * sc[0]
            J[1, i] *= w_pos * sc[1]
            J[2, i] *= w_pos * sc[2]
        if mode < 3:  # the tool axis onto the target's
            a0, a1, a2 = M[0, mode], M[1, mode], M[2, mode]
            b0, b1, b2 = T[0, mode], T[1, mode], T[2, mode]
            c0_, c1_, c2_ = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            s2 = math.sqrt((c0_ * c0_ + c1_ * c1_) + c2_ * c2_)
            rot = math.atan2(s2, (a0 * b0 + a1 * b1) + a2 * b2)
            f = rot / s2 if s2 > 1e-300 else 1.0
            e[3], e[4], e[5] = c0_ * f, c1_ * f, c2_ * f
            for i in range(J.shape[1]):
                aj = (a0 * J[3, i] + a1 * J[4, i]) + a2 * J[5, i]
                J[3, i] -= a0 * aj
                J[4, i] -= a1 * aj
                J[5, i] -= a2 * aj
        else:
            f = rot / sn if sn > 1e-300 else 1.0
            v0, v1, v2 = w0 * f, w1 * f, w2 * f
            e[3], e[4], e[5] = v0 * sc[3], v1 * sc[4], v2 * sc[5]
            for i in range(J.shape[1]):
                J[3, i] *= sc[3]
                J[4, i] *= sc[4]
                J[5, i] *= sc[5]
            if ct[3] == 0.0 or ct[4] == 0.0 or ct[5] == 0.0:
                rot = math.sqrt(((v0 * v0) * ct[3] + (v1 * v1) * ct[4]) + (v2 * v2) * ct[5])
    E = e[0] * e[0] + e[1] * e[1]
    for r in range(2, 6):
        E += e[r] * e[r]
    return 0.5 * E, pos, rot


@jit(nogil=True)
def _cholesky_solve(A, b, y, L, s):
    """``y = A^-1 b`` for SPD ``A`` (m, m): the sequence of :func:`fofly.ik.lm._cholesky_solve`
    (``L`` (m, m) and ``s`` (m,) scratch: only the lower triangle of ``L`` is written and read)."""
    m = A.shape[0]
    for j in range(m):
        for i in range(m - j):
            s[i] = A[j + i, j]
        for k in range(j):
            for i in range(m - j):
                s[i] -= L[j + i, k] * L[j, k]
        d = math.sqrt(s[0])
        L[j, j] = d
        for i in range(1, m - j):
            L[j + i, j] = s[i] / d
    for i in range(m):
        y[i] = b[i]
    for k in range(m):
        y[k] /= L[k, k]
        for i in range(k + 1, m):
            y[i] -= L[i, k] * y[k]
    for k in range(m - 1, -1, -1):
        y[k] /= L[k, k]
        for i in range(k):
            y[i] -= L[k, i] * y[k]


@jit(nogil=True)
def _workspace(n):
    """Scratch arrays of one attempt (allocated once per kernel call)."""
    m = 6 if n >= 6 else n
    return (
        np.empty((n, 3, 4)), np.empty((3, 4)), np.empty((3, 4)), np.empty((6, n)),
        np.empty((6, n)), np.empty((6, n)), np.empty(6), np.empty(6), np.empty(6),
        np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty((m, m)), np.empty((m, m)),
        np.empty(m),
    )  # fmt: skip


@jit(nogil=True)
def _attempt(
    bases, c0, axes, prism, lo, hi, w_pos, T, q, pos_tol, rot_tol, max_iter, consts, ws, mk,
    wrap,
):  # fmt: skip
    """One attempt from ``q`` (projected into the box), to its end; ``q`` holds its last point.

    Returns (status, E, iterations).  ``consts`` = (mu_start, mu_min, mu_max, lambda_0,
    stall_every, stall_ratio); ``ws`` the :func:`_workspace`; ``wrap`` (n,) bool the joints
    a step carries out through one end of the range and back in a turn away (the ``wrap``
    of :class:`fofly.ik.lm.Solver`; all False: the plain projection).
    """
    mu_start, mu_min, mu_max, lam0, stall_every, stall_ratio = consts
    frames, M, Mn, J, Jn, Jm, e, en, y, g, dq, qn, rhs, A, L, sc = ws
    n = q.shape[0]
    for j in range(n):
        q[j] = min(max(q[j], lo[j]), hi[j])
    E, pos, rot = _evaluate(bases, c0, axes, prism, w_pos, T, q, frames, M, J, e, mk)
    mu, Ec, it = mu_start, E, 0
    while True:
        conv = pos <= pos_tol and rot <= rot_tol
        stall = False
        if it > 0 and it % stall_every == 0:
            stall = E > stall_ratio * Ec
            Ec = E
        if conv:
            return CONVERGED, E, it
        if it >= max_iter or mu >= mu_max or stall:
            return FAILED, E, it
        for j in range(n):
            s = J[0, j] * e[0] + J[1, j] * e[1]
            for r in range(2, 6):
                s += J[r, j] * e[r]
            g[j] = s
            free = wrap[j] or not ((q[j] <= lo[j] and s < 0.0) or (q[j] >= hi[j] and s > 0.0))
            fr = 1.0 if free else 0.0
            for r in range(6):
                Jm[r, j] = J[r, j] * fr
            rhs[j] = s * fr
        lam = mu * E + lam0
        if n >= 6:
            for a in range(6):
                for b in range(6):
                    s = Jm[a, 0] * Jm[b, 0]
                    for i in range(1, n):
                        s += Jm[a, i] * Jm[b, i]
                    A[a, b] = s
            for a in range(6):
                A[a, a] += lam
            _cholesky_solve(A, e, y, L, sc)
            for j in range(n):
                s = Jm[0, j] * y[0] + Jm[1, j] * y[1]
                for r in range(2, 6):
                    s += Jm[r, j] * y[r]
                dq[j] = s
        else:
            for a in range(n):
                for b in range(n):
                    s = Jm[0, a] * Jm[0, b]
                    for r in range(1, 6):
                        s += Jm[r, a] * Jm[r, b]
                    A[a, b] = s
            for a in range(n):
                A[a, a] += lam
            _cholesky_solve(A, rhs, dq, L, sc)
        for j in range(n):
            x = q[j] + dq[j]
            if wrap[j]:
                x = _turn_into_range(x, lo[j], hi[j])
            qn[j] = min(max(x, lo[j]), hi[j])
        En, pn, rn = _evaluate(bases, c0, axes, prism, w_pos, T, qn, frames, Mn, Jn, en, mk)
        if En < E:
            q[:] = qn
            M[:] = Mn
            J[:] = Jn
            e[:] = en
            E, pos, rot = En, pn, rn
            mu = max(mu * 0.5, mu_min)
        else:
            mu = mu * 4.0
        it += 1


@jit(nogil=True)
def _wrap(q, cont):
    """Continuous joints of ``q`` wrapped to ``(-pi, pi]``: :func:`fofly.ik.lm.wrap_turn`."""
    for j in range(q.shape[0]):
        x = q[j]
        if cont[j] and (x > math.pi or x <= -math.pi):
            r = np.fmod(math.pi - x, TWO_PI)  # exact, like numpy's
            if r < 0.0:
                r += TWO_PI
            w = math.pi - r
            if w <= -math.pi:
                w += TWO_PI
            q[j] = w


@jit(nogil=True)
def _probe(
    bases, c0, axes, prism, clo, chi, w_pos, T, q, pos_tol, rot_tol, max_iter, consts, ws,
    probe, s_key, k, iters, evals,
):  # fmt: skip
    """The position probe of target ``k`` (:mod:`fofly.ik.probe`): True at its first
    position-only attempt that converges, False when all ``probe[1]`` fail."""
    _, attempts, box, plo, phi, wrap, pmk, floor, alpha, full = probe
    tol = max(pos_tol, floor)  # fofly.ik.probe.probe_tol
    for p in range(attempts):
        lattice_point(s_key, p, plo, phi, box, alpha, full, q)
        status, _, it = _attempt(
            bases, c0, axes, prism, clo, chi, w_pos, T, q, tol, rot_tol, max_iter, consts,
            ws, pmk, wrap,
        )  # fmt: skip
        iters[k] += it
        evals[k] += it + 1
        if status == CONVERGED:
            return True
    return False


@jit(nogil=True)
def run_targets(
    bases, c0, axes, prism, lo, hi, clo, chi, cont, w_pos, targets, keys, index, fixed,
    restarts, num, min_distance, pos_tol, rot_tol, max_iter, box, consts,
    next_a, count, chosen, best_q, best_E, iters, evals, settled, k0, k1, cap, spent,
    timeout, expired, remaining, circ, mk, last_new, patience, alpha, full, wrap, flips, used,
    probe, gave_up,
):  # fmt: skip
    """Run targets ``k0 .. k1 - 1`` until they are settled or ``remaining`` seconds are spent
    (state in place; returns the first target not yet settled, ``k1`` when all are).

    ``lo`` / ``hi`` is the box the starts are drawn from, ``clo`` / ``chi`` the one the
    iteration projects onto (``-inf`` / ``inf`` for the continuous joints ``cont``, whose end
    points are wrapped to ``(-pi, pi]``); the ``circ`` joints are compared on the circle
    (:func:`fofly.ik.selection.circular_joints`); ``mk`` the mask (:func:`_evaluate`).
    With ``num > 1`` the restarts are :func:`lattice_point`'s (``alpha``, ``full``) and the
    ``wrap`` joints cross the ends of their ranges (:func:`_attempt`); with one solution
    the restarts are :func:`start_point`'s (``wrap`` all False).  With ``flips > 0`` each
    new solution queues that many flipped starts (:func:`_flip`), run before the next
    lattice restart; ``used[k]`` counts those target ``k`` has run (so its lattice restart
    index is its random attempts less ``used[k]``).

    ``probe`` = (after, attempts, box, lo, hi, wrap, mask, floor, alpha, full) of
    :mod:`fofly.ik.probe` (``after`` 0: none): once a target's first ``after`` attempts have
    all failed (and it may start more), it runs up to ``attempts`` position-only attempts
    (``mask``) from lattice restarts ``0, 1, ...`` of its stream over the whole box ``lo`` /
    ``hi`` (:func:`lattice_point` with every joint ``full``); if none converges it is
    settled unsolved (``gave_up[k]``).

    ``targets`` (K, 3, 4) top rows; ``keys`` (K, 2) / ``index`` (K,) the sampling streams;
    ``fixed`` (K, F, n) the fixed first attempts; ``box`` = (START_WIDTH, START_GROWTH) of
    the growing start box (:mod:`fofly.ik.sampling`).  Per target: ``next_a`` attempts
    started, ``count`` solutions in ``chosen`` (K, num, n), the lowest-cost attempt in
    ``best_q`` / ``best_E``, counters, and ``settled`` once the selection cannot change
    (``last_new`` the attempt of the latest solution, for the ``patience`` rule of
    :data:`fofly.ik.selection.PATIENCE`); the ``circ`` joints are compared on the circle
    (:func:`fofly.ik.selection.circular_joints`), ``mk`` is the mask (:func:`_evaluate`).

    Budgets: target ``k`` starts at most ``cap[k]`` attempts; ``spent[k]`` holds the seconds
    its attempts took, and it starts none once that reaches ``timeout`` (``expired[k]``);
    no attempt starts once ``remaining`` seconds of this call are spent (the clock is read
    before every attempt).
    """
    n = lo.shape[0]
    F = fixed.shape[1]
    q = np.empty(n)
    ws = _workspace(n)
    t_stop = _clock() + remaining
    for k in range(k0, k1):
        if settled[k]:
            continue
        s_key = stream_key(keys[k], index[k])
        t0 = _clock()
        now = t0
        while next_a[k] < cap[k]:
            now = _clock()
            if now >= t_stop:
                spent[k] += now - t0
                return k
            if spent[k] + (now - t0) >= timeout:
                expired[k] = True
                break
            a = next_a[k]
            next_a[k] += 1
            if a < F:
                q[:] = fixed[k, a]
            elif num > 1:
                c = used[k]
                if c < count[k] * flips:  # a flip of a solution found: fofly.ik.sampling
                    used[k] += 1
                    _flip(chosen[k, c // flips], c % flips, clo, chi, q)
                else:
                    lattice_point(s_key, a - F - c, lo, hi, box, alpha, full, q)
            else:
                start_point(s_key, a - F, lo, hi, box, q)
            status, E, it = _attempt(
                bases, c0, axes, prism, clo, chi, w_pos, targets[k], q, pos_tol, rot_tol,
                max_iter, consts, ws, mk, wrap,
            )  # fmt: skip
            _wrap(q, cont)
            iters[k] += it
            evals[k] += it + 1
            if E < best_E[k]:
                best_E[k] = E
                best_q[k] = q
            if status == CONVERGED:
                far = True
                for s in range(count[k]):
                    d = 0.0
                    for j in range(n):
                        dj = abs(q[j] - chosen[k, s, j])
                        if circ[j]:
                            dj = np.fmod(dj, TWO_PI)  # exact, like numpy's
                            dj = min(dj, TWO_PI - dj)
                        d = max(d, dj)
                    if d < min_distance:
                        far = False
                        break
                if far:
                    chosen[k, count[k]] = q
                    count[k] += 1
                    last_new[k] = a
                    if count[k] >= num:
                        break
            if num > 1 and count[k] >= 1 and a - last_new[k] >= max(patience, last_new[k] + 1):
                break  # no new solution for a while: fofly.ik.selection.PATIENCE
            if a == probe[0] - 1 and count[k] == 0 and cap[k] > probe[0]:
                passed = _probe(
                    bases, c0, axes, prism, clo, chi, w_pos, targets[k], q, pos_tol, rot_tol,
                    max_iter, consts, ws, probe, s_key, k, iters, evals,
                )  # fmt: skip
                if not passed:
                    gave_up[k] = True
                    break  # the position is out of reach: fofly.ik.probe
        spent[k] += _clock() - t0
        settled[k] = True
    return k1


_BOX = (START_WIDTH, float(START_GROWTH))
_CONSTS = (MU_START, MU_MIN, MU_MAX, LAMBDA_0, STALL_EVERY, STALL_RATIO)
_CHAINS: weakref.WeakKeyDictionary[Any, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def _chain_arrays(robot: Any) -> tuple[Any, ...]:
    """The kernel's per-robot arguments (built once per robot: the per-call path is short)."""
    chain = _CHAINS.get(robot)
    if chain is None:
        fa = robot.factors
        lo = np.array(robot.lower, np.float64, order="C")
        hi = np.array(robot.upper, np.float64, order="C")
        clo, chi = (np.array(b, np.float64, order="C") for b in clip_bounds(robot))
        cont = np.array(robot.continuous, np.bool_, order="C")
        bases, base, axes = (
            np.array(a, np.float64, order="C") for a in (fa.bases, fa.base, fa.axes)
        )
        prism = np.array(fa.prismatic, np.bool_, order="C")
        w_pos = position_weight(robot)
        chain = _CHAINS[robot] = (bases, base, axes, prism, lo, hi, clo, chi, cont, w_pos)
    return chain


_KERNEL_ARGS: weakref.WeakKeyDictionary[Any, dict[Any, tuple[Any, ...]]] = (
    weakref.WeakKeyDictionary()
)
_MASKS: dict[Any, tuple[Any, ...]] = {}  # a Mask -> its kernel arguments (mode, scale, counted)


def _kernel_chain(
    robot: Any, S: int, circular: Any
) -> tuple[tuple[Any, ...], np.ndarray, tuple[Any, ...]]:
    """(the chain's kernel arguments with the start box of ``S`` solutions, the joints compared
    on the circle, the search's ``(alpha, full, wrap)`` of :func:`run_targets`), built once
    per robot and kind of call."""
    per = _KERNEL_ARGS.get(robot)
    if per is None:
        per = _KERNEL_ARGS[robot] = {}
    key = (S > 1, None if circular is None else np.asarray(circular, np.bool_).tobytes())
    hit = per.get(key)
    if hit is None:
        chain = _chain_arrays(robot)
        lo, hi = (np.array(b, np.float64, order="C") for b in start_box(robot, circular, S))
        chain = (*chain[:4], lo, hi, *chain[6:])  # the start box depends on S and circular
        circ = np.array(chain[8] if circular is None else circular, np.bool_, order="C")
        n = robot.dof
        alpha = np.array(lattice_steps(n), np.float64, order="C")
        full = np.zeros(n, np.bool_)
        if S > 1:  # several solutions: the lattice restarts and the wrapping joints
            full = np.array(full_turn_joints(robot), np.bool_, order="C")
        hit = per[key] = (chain, circ, (alpha, full, full))  # the full-turn joints wrap
    return hit


_PROBES: weakref.WeakKeyDictionary[Any, dict[Any, tuple[Any, ...]]] = weakref.WeakKeyDictionary()


def _probe_args(robot: Any, circular: Any, mask: Any, attempts: int) -> tuple[Any, ...]:
    """The kernel's ``probe`` argument for a call's mask (None: no probe) and the probe's
    ``attempts``, built once per robot, circular joints, mask and attempts
    (:mod:`fofly.ik.probe`)."""
    per = _PROBES.get(robot)
    if per is None:
        per = _PROBES[robot] = {}
    ckey = None if circular is None else np.asarray(circular, np.bool_).tobytes()
    hit = per.get((ckey, mask, attempts))
    if hit is None:
        pm = None if mask is None else probe_mask(mask)
        lo, hi = (np.array(b, np.float64, order="C") for b in start_box(robot, circular, 1))
        n = robot.dof
        hit = (
            PROBE_AFTER if pm is not None and attempts > 0 else 0, attempts,
            (START_WIDTH, float(START_GROWTH)), lo, hi,
            np.array(full_turn_joints(robot), np.bool_, order="C"),
            _mask_args(probe_mask(None)), PROBE_TOL_FLOOR / position_weight(robot),
            np.array(lattice_steps(n), np.float64, order="C"), np.ones(n, np.bool_),
        )  # fmt: skip
        if len(per) >= 64:
            per.clear()
        per[(ckey, mask, attempts)] = hit
    return hit


def _mask_args(mask: Any) -> tuple[Any, ...]:
    """The kernel's ``mk`` argument for a :class:`fofly.ik.mask.Mask` (None: the whole pose)."""
    mask = parse_mask(None) if mask is None else mask
    mk = _MASKS.get(mask)
    if mk is None:
        if len(_MASKS) >= 256:
            _MASKS.clear()
        mk = _MASKS[mask] = (
            np.int64(mask.mode),
            np.array(mask.kernel_scale, np.float64, order="C"),
            np.array(mask.counted, np.float64, order="C"),
        )
    return mk


_BLOCKS: dict[tuple[int, int, int, float], tuple[np.ndarray, np.ndarray]] = {}


def _state(K: int, S: int, n: int, spent0: float) -> tuple[Any, ...]:
    """The kernel's per-target state, in three blocks: (next_a, count, iters, evals, last_new,
    cap, used) int64, (chosen (K, S, n) NaN, best_q (K, n) NaN, best_E inf, spent ``spent0``)
    float64, (settled, expired, gave_up) bool; ``cap`` is left for the caller to fill.  The
    first two blocks are copies of templates kept for small batches."""
    key = (K, S, n, spent0)
    m, nK = K * S * n, K * n
    hit = _BLOCKS.get(key)
    if hit is None:
        ints = np.zeros((7, K), np.int64)
        ints[4].fill(-1)  # last_new: the attempt of each target's latest solution
        floats = np.empty(m + nK + 2 * K)
        floats[: m + nK].fill(np.nan)
        floats[m + nK : m + nK + K].fill(np.inf)
        floats[m + nK + K :].fill(spent0)
        if K * S <= 8:
            if len(_BLOCKS) >= 64:
                _BLOCKS.clear()
            _BLOCKS[key] = (ints, floats)
        ints, floats = ints.copy(), floats.copy()
    else:
        ints, floats = hit[0].copy(), hit[1].copy()
    flags = np.zeros((3, K), np.bool_)
    return (
        ints[0], ints[1], ints[2], ints[3], ints[4], ints[5], ints[6],
        floats[:m].reshape(K, S, n),
        floats[m : m + nK].reshape(K, n), floats[m + nK : m + nK + K], floats[m + nK + K :],
        flags[0], flags[1], flags[2],
    )  # fmt: skip


def _drive(
    args: tuple[Any, ...], K: int, cap: Any, spent: Any, timeout: float, expired: Any,
    circ: Any, mk: Any, last_new: Any, deadline: float | None, tail: tuple[Any, ...],
) -> bool:  # fmt: skip
    """Call the kernel until every target is settled (True: the deadline stopped it first);
    ``tail`` its last arguments (from ``alpha`` on).

    The kernel returns to Python at least every :data:`YIELD_S` seconds (a KeyboardInterrupt
    is raised then) and is called again where it stopped; no attempt starts after the
    deadline."""
    k0 = 0
    while k0 < K:
        remaining = YIELD_S
        if deadline is not None:
            remaining = min(remaining, deadline - time.perf_counter())
            if remaining <= 0.0:
                return True
        k0 = call(
            run_targets, *args, k0, K, cap, spent, timeout, expired, remaining, circ, mk,
            last_new, PATIENCE, *tail,
        )  # fmt: skip
    return False


def run_compiled(job: Job) -> Outcome:
    """Solve ``job`` with the compiled kernel (numpy targets).

    The kernel returns to Python at least every :data:`YIELD_S` seconds (a KeyboardInterrupt
    is raised then) and is called again where it stopped, until every target is settled or
    the job's deadline has passed: no attempt starts after it.
    """
    robot = job.robot
    K, n, S = job.num_targets, robot.dof, job.num_solutions
    chain, circ, search = _kernel_chain(robot, S, job.circular)
    mk = _mask_args(job.mask)
    # fresh writable copies: numba compiles one specialisation per array flag set
    T = np.array(job.targets[:, :3, :], np.float64, order="C")
    st = job.streams
    keys = np.array(st.keys, np.uint64, order="C")
    index = np.array(st.index, np.uint64, order="C")
    fixed = np.array(job.fixed, np.float64, order="C")
    (next_a, count, iters, evals, last_new, cap, used, chosen, best_q, best_E, spent, settled,
     expired, gave_up) = _state(K, S, n, job.spent)  # fmt: skip
    if job.cap is None:
        cap.fill(job.attempts)
    else:
        cap[:] = job.caps()
    timeout = math.inf if job.timeout is None else float(job.timeout)
    args = (
        *chain, T, keys, index, fixed, job.restarts, S, job.min_distance, job.pos_tol,
        job.rot_tol, job.max_iter, _BOX, _CONSTS, next_a, count, chosen, best_q, best_E,
        iters, evals, settled,
    )  # fmt: skip
    mask = parse_mask(None) if job.mask is None else job.mask
    flips = branch_flips(n, S, mask.full)
    probe = _probe_args(robot, job.circular, mask if job.probe else None, job.probe)
    tail = (*search, flips, used, probe, gave_up)
    timed_out = _drive(
        args, K, cap, spent, timeout, expired, circ, mk, last_new, job.deadline, tail
    )
    return Outcome(
        chosen, count, best_q, iters, evals, next_a, timed_out or bool(expired.any()),
        expired=expired, given_up=gave_up,
    )  # fmt: skip


#: robot -> (the kernel's chain arguments for one solution, the circular joints, no fixed
#: attempt (1, 0, n)) of :func:`run_one`, keyed also by the circular joints asked for
_SINGLE: weakref.WeakKeyDictionary[Any, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def run_one(
    robot: Any, T: np.ndarray, keys: np.ndarray, index: np.ndarray, restarts: int,
    attempts: int, min_distance: float, pos_tol: float, rot_tol: float, max_iter: int,
    mask: Any, circular: Any, deadline: float | None, timeout: float | None, probe: int = 0,
) -> tuple[Outcome, np.ndarray]:  # fmt: skip
    """:func:`run_compiled` of one target (1, 4, 4) with one solution and no fixed attempt
    (the short path of :func:`fofly.ik.solve`), and the end pose (1, 4, 4) of its slot (the
    solution, else the best attempt; NaN when none started) from the FK kernel that
    :meth:`fofly.robots.Robot.pose` runs.  ``keys`` (1, 2) / ``index`` (1,) its stream
    (C-contiguous, writable, read only here), ``attempts`` the attempts it may start,
    ``probe`` the position probe's attempts (0: none, :mod:`fofly.ik.probe`)."""
    n = robot.dof
    hit = _SINGLE.get(robot)
    if hit is None or hit[0] is not circular:
        hit = _SINGLE[robot] = (circular, *_kernel_chain(robot, 1, circular), np.zeros((1, 0, n)))
    _, chain, circ, search, fixed = hit
    mk = _mask_args(mask)
    (next_a, count, iters, evals, last_new, cap, used, chosen, best_q, best_E, spent, settled,
     expired, gave_up) = _state(1, 1, n, 0.0)  # fmt: skip
    cap[0] = attempts
    args = (
        *chain, np.array(T[:, :3, :], np.float64, order="C"), keys, index, fixed, restarts,
        1, min_distance, pos_tol, rot_tol, max_iter, _BOX, _CONSTS, next_a, count, chosen,
        best_q, best_E, iters, evals, settled,
    )  # fmt: skip
    tmo = math.inf if timeout is None else timeout
    tail = (*search, 0, used, _probe_args(robot, circular, mask if probe else None, probe), gave_up)
    if deadline is None:  # _drive without a deadline
        k0 = 0
        while k0 < 1:
            k0 = call(
                run_targets, *args, 0, 1, cap, spent, tmo, expired, YIELD_S, circ, mk,
                last_new, PATIENCE, *tail,
            )  # fmt: skip
        timed_out = False
    else:
        timed_out = _drive(args, 1, cap, spent, tmo, expired, circ, mk, last_new, deadline, tail)
    if count[0] == 0:
        chosen[0, 0] = best_q[0]  # no solution: the best attempt, for a look
    M = np.empty((1, 4, 4))
    if not math.isnan(chosen.item(0)):
        call(pose_rows, chain[0], chain[3], chosen.reshape(1, n), M)
    out = Outcome(
        chosen, count, best_q, iters, evals, next_a, timed_out or bool(expired[0]),
        expired=expired, given_up=gave_up,
    )  # fmt: skip
    return out, M
