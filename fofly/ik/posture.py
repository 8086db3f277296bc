"""A preferred posture for redundant arms (``posture=`` of :func:`fofly.ik.solve`).

Each solution the search found is pulled toward the posture ``q_p`` (say the middle of the
joint ranges) within the pose's null space, after the search (the search and its choice of
solutions do not change).  One step from ``q`` (every row at once, batch axis last):

* ``g = POSTURE_GAIN (q_p - q)``, the pull; its null-space part ``g - J^T (J J^T + mu I)^-1
  J g`` (``J`` the solver's weighted Jacobian, masked or tolerated as the solve is,
  ``mu = POSTURE_DAMPING``) changes the pose only to second order;
* plus a Gauss-Newton correction ``J^T (J J^T + mu I)^-1 e`` of the residual ``e``, and
  ``POSTURE_CORRECTIONS`` more corrections from the new point, which bring the end pose back
  onto the target;
* the new point, projected into the limits, is kept only when it still meets ``pos_tol`` and
  ``rot_tol`` and lies closer to ``q_p`` (Euclidean); otherwise that row's gain is halved.

``POSTURE_STEPS`` steps; a row whose final point does not meet the tolerances by the
reported errors keeps its solution unchanged.  The arithmetic is elementwise over the rows
(:func:`fofly.ik.lm._cholesky_solve`), so a solution's pull does not depend on its batch.
On an arm without redundancy for the target (6 joints and the whole pose) the null space is
empty and the solutions barely move.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._backend import Backend
from .lm import Solver, _cholesky_solve, _sum_rows, clip_bounds, wrap_turn

__all__ = [
    "POSTURE_CORRECTIONS",
    "POSTURE_DAMPING",
    "POSTURE_GAIN",
    "POSTURE_STEPS",
    "pull_toward",
]

#: Steps of the pull, the fraction of the way to the posture one step asks for, the
#: Gauss-Newton corrections after each, and the damping of their 6 x 6 systems.
POSTURE_STEPS = 30
POSTURE_GAIN = 0.5
POSTURE_CORRECTIONS = 2
POSTURE_DAMPING = 1e-9


def _step(J: np.ndarray, e: np.ndarray, g: np.ndarray | None, bk: Backend) -> np.ndarray:
    """``g - J^T A^-1 (J g - e)`` (``A = J J^T + mu I``): the null-space part of the pull ``g``
    (n, B) plus the Gauss-Newton correction of the residual ``e``; without ``g`` the
    correction alone."""
    n = J.shape[1]
    A = J[:, None, 0] * J[None, :, 0]
    for i in range(1, n):
        A += J[:, None, i] * J[None, :, i]
    eye = np.arange(6)
    A[eye, eye] += POSTURE_DAMPING
    if g is None:
        return _sum_rows(J * _cholesky_solve(A, e, bk.sqrt)[:, None])
    Jg = J[:, 0] * g[0]  # (6, B): J g, summed over the joints in order
    for i in range(1, n):
        Jg += J[:, i] * g[i]
    y = _cholesky_solve(A, Jg - e, bk.sqrt)
    return g - _sum_rows(J * y[:, None])


def pull_toward(
    robot: Any,
    q: np.ndarray,
    T: np.ndarray,
    posture: np.ndarray,
    mask: Any,
    pos_tol: float,
    rot_tol: float,
) -> np.ndarray:
    """``q`` (B, n) solutions of targets ``T`` (B, 4, 4) pulled toward ``posture`` (B, n) in
    the null space (module doc); a new (B, n) array, every row inside the limits."""
    B = q.shape[0]
    if B == 0:
        return q.copy()
    bk = Backend()
    solver = Solver(robot, np.ascontiguousarray(T[:, :3, :].transpose(2, 1, 0)), bk, mask)
    lo, hi = clip_bounds(robot)
    lo, hi = lo[:, None], hi[:, None]
    rows = np.arange(B)
    x = np.ascontiguousarray(q.T)  # (n, B)
    P = np.ascontiguousarray(posture.T)
    gain = np.full(B, POSTURE_GAIN)
    _, J, e, _, _, _ = solver.evaluate(x, rows)
    d2 = _sum_rows((P - x) ** 2)
    for _ in range(POSTURE_STEPS):
        g = (P - x) * gain
        xn = np.clip(x + _step(J, e, g, bk), lo, hi)  # the pull's null-space part + correction
        _, Jn, en, _, pn, rn = solver.evaluate(xn, rows)
        for _ in range(POSTURE_CORRECTIONS):  # back onto the target
            xn = np.clip(xn + _step(Jn, en, None, bk), lo, hi)
            _, Jn, en, _, pn, rn = solver.evaluate(xn, rows)
        dn = _sum_rows((P - xn) ** 2)
        ok = (pn <= pos_tol) & (rn <= rot_tol) & (dn < d2)
        x = np.where(ok, xn, x)
        J = np.where(ok[None, None], Jn, J)
        e = np.where(ok[None], en, e)
        d2 = np.where(ok, dn, d2)
        gain = np.where(ok, gain, gain * 0.5)
    out = np.ascontiguousarray(x.T)
    return wrap_turn(out, np.asarray(robot.continuous, dtype=bool))
