"""Checking desired end poses: one rule shared by :func:`fofly.ik.solve` and the IK env."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, ArgumentValueError

__all__ = ["ORTHONORMAL_TOL", "check_target"]

#: Tolerance on ``|R^T R - I|`` and ``|det R - 1|`` when a target is checked (the paper's
#: eq. 25 is printed to 10 decimals).
ORTHONORMAL_TOL = 1e-6


def check_target(T: Any, *, tol: float = ORTHONORMAL_TOL, name: str = "target") -> np.ndarray:
    """``T`` as a float64 rigid transform of shape (4, 4) or (K, 4, 4).

    Checked, all targets at once: finite, last row ``0 0 0 1``, rotation orthonormal with
    determinant +1 within ``tol``.  A torch tensor is read on the CPU.  Raises
    :class:`~fofly.errors.ArgumentTypeError` for non-numeric input and
    :class:`~fofly.errors.ArgumentValueError` (naming ``name`` and the first bad index)
    for a wrong shape or a pose that is not rigid.
    """
    if hasattr(T, "detach") and hasattr(T, "cpu"):
        T = T.detach().cpu().numpy()
    try:
        A = np.array(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"{name} must be a numeric 4x4 array, got {T!r}: {exc}") from None
    if np.iscomplexobj(np.asarray(T)):
        raise ArgumentTypeError(f"{name} must be real, got a complex array")
    if A.ndim not in (2, 3) or A.shape[-2:] != (4, 4) or (A.ndim == 3 and A.shape[0] == 0):
        raise ArgumentValueError(f"{name} must have shape (4, 4) or (K, 4, 4), got {A.shape}")
    S = A.reshape(-1, 4, 4)
    R = S[:, :3, :3]
    finite = np.isfinite(S).all((1, 2))
    last = np.abs(S[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(1) <= tol
    with np.errstate(invalid="ignore"):
        ortho = np.abs(R.transpose(0, 2, 1) @ R - np.eye(3)).max((1, 2))
        det = np.linalg.det(np.where(finite[:, None, None], R, 0.0))
    good = finite & last & (ortho <= tol) & (np.abs(det - 1.0) <= tol)
    for k in np.flatnonzero(~good)[:1]:
        where = name if A.ndim == 2 else f"{name}[{k}]"
        if not finite[k]:
            raise ArgumentValueError(f"{where} must be finite, got {S[k].tolist()}")
        if not last[k]:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: last row {S[k, 3].tolist()} != [0, 0, 0, 1]"
            )
        if not ortho[k] <= tol:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: its rotation is not orthonormal "
                f"(max |R^T R - I| = {ortho[k]:.3g} > {tol:g})"
            )
        if not abs(det[k] - 1.0) <= tol:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: det(R) = {det[k]:.6g}, expected +1 "
                "(a reflection?)"
            )
    return A
