"""Partial-pose targets: which parts of a pose :func:`fofly.ik.solve` must reach (``mask=``).

A mask is one of

* six weights ``(x, y, z, rx, ry, rz) >= 0``, as roboticstoolbox's ``ik_LM`` mask: the cost is
  ``sum(m_i e_i^2) / 2`` over the residual ``e`` (position in the base frame, orientation the
  rotation vector of the error in the base frame), so a zero weight frees that axis;
* a name: ``"full"`` (the default, ``(1, 1, 1, 1, 1, 1)``), ``"position"`` (``(1, 1, 1, 0, 0,
  0)``: the tool may take any orientation), ``"xyz+z-axis"`` (the position and the direction
  of the tool's z axis: a tool free to spin about its own axis; ``"xyz+x-axis"`` and
  ``"xyz+y-axis"`` likewise).

An axis mask's orientation residual is the rotation vector taking the tool's axis onto the
target's, ``theta (a x a*) / |a x a*|``, and its Jacobian the rotation rows projected
perpendicular to the axis (a spin about it changes nothing).

The errors follow the mask: the position error is the length of the counted position axes'
difference, the orientation error the angle between the tool axes (axis masks), the full
rotation angle when the three rotation weights are all positive, the length of the counted
components of the error's rotation vector otherwise (0 when none is counted).

Per-axis tolerances (``tolerances=`` of :func:`fofly.ik.solve`, TRAC-IK's bounds) are six
bounds ``(x, y, z, rx, ry, rz) >= 0`` in the *target* frame (lengths in the robot's unit,
angles in rad; ``inf`` frees an axis): the position difference and the rotation vector of the
error are turned into the target frame, and each component counts only by how far it lies
beyond its bound (``x - b`` above ``b``, ``x + b`` below ``-b``, 0 between); an axis with an
infinite bound is free in the iteration (its Jacobian row zeroed; the others keep theirs, so
a step holds a component already within its bound).  The rotation vector's components are
not independent angles: to leave the tool free to spin about its own axis use the mask
``"xyz+z-axis"``; ``rz = inf`` frees the z component of the error's rotation vector.  The
errors are the
lengths of those parts beyond the bounds (:func:`tolerated_errors`), so a target met within
its bounds has errors 0 and ``pos_tol`` / ``rot_tol`` bound what lies beyond.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, ArgumentValueError

__all__ = [
    "FULL_MASK",
    "MASK_NAMES",
    "Mask",
    "masked_errors",
    "parse_mask",
    "parse_tolerances",
    "tolerated_errors",
]

_AXES = {"x": 0, "y": 1, "z": 2}
#: The mask names ``parse_mask`` knows.
MASK_NAMES = ("full", "position", "xyz+x-axis", "xyz+y-axis", "xyz+z-axis")


@dataclass(frozen=True)
class Mask:
    """A parsed mask: the six weights and, for an axis mask, the tool axis (0, 1 or 2)."""

    weights: tuple[float, ...]
    axis: int = -1  # -1: weights on the base-frame rotation vector
    name: str = ""
    bounds: tuple[float, ...] | None = None  # per-axis tolerances (target frame), or None

    @property
    def full(self) -> bool:
        """The whole pose, every weight 1 (the solver's unmasked path)."""
        return self.axis < 0 and self.bounds is None and all(w == 1.0 for w in self.weights)

    @property
    def mode(self) -> int:
        """-1: full pose; 0, 1, 2: position + that tool axis; 3: weighted residual; 4:
        per-axis tolerances."""
        if self.full:
            return -1
        if self.bounds is not None:
            return 4
        return self.axis if self.axis >= 0 else 3

    @property
    def scale(self) -> np.ndarray:
        """``sqrt(weights)`` (6,): the factor on each residual row and Jacobian row."""
        return np.sqrt(np.asarray(self.weights, np.float64))

    @property
    def counted(self) -> np.ndarray:
        """(6,) 1.0 where the weight is positive (the axis counts in the errors), else 0.0."""
        return (np.asarray(self.weights, np.float64) > 0).astype(np.float64)

    @property
    def counts_position(self) -> bool:
        """True when every position axis is bounded (a target farther than the reach ball
        plus :attr:`position_slack` is unreachable)."""
        if self.bounds is not None:
            return all(math.isfinite(b) for b in self.bounds[:3])
        w = self.weights
        return w[0] > 0 or w[1] > 0 or w[2] > 0

    @property
    def position_slack(self) -> float:
        """How far a met target's position may lie from the end point: the length of the
        position bounds (0 without tolerances)."""
        if self.bounds is None:
            return 0.0
        x, y, z = self.bounds[:3]
        return math.sqrt(x * x + y * y + z * z)

    @property
    def kernel_scale(self) -> np.ndarray:
        """(6,) the compiled kernel's per-row constants: the bounds (tolerances) or
        :attr:`scale`."""
        if self.bounds is not None:
            return np.asarray(self.bounds, np.float64)
        return self.scale

    def describe(self) -> str:
        if self.bounds is not None:
            return "tolerances (" + ", ".join(f"{b:g}" for b in self.bounds) + ")"
        return self.name or "(" + ", ".join(f"{w:g}" for w in self.weights) + ")"


#: The whole pose (``mask=None`` or ``"full"``).
FULL_MASK = Mask((1.0,) * 6, -1, "full")


def parse_mask(mask: Any) -> Mask:
    """``mask=`` of :func:`fofly.ik.solve` (None, a name or six weights), checked."""
    if mask is None:
        return FULL_MASK
    if isinstance(mask, Mask):
        return mask
    if isinstance(mask, str):
        key = mask.strip().lower()
        if key == "full":
            return FULL_MASK
        if key in ("position", "xyz"):
            return Mask((1.0, 1.0, 1.0, 0.0, 0.0, 0.0), -1, "position")
        if key.startswith("xyz+") and key.endswith("-axis") and key[4:-5] in _AXES:
            return Mask((1.0,) * 6, _AXES[key[4:-5]], key)
        raise ArgumentValueError(
            f"mask must be one of {', '.join(MASK_NAMES)} or 6 weights, got {mask!r}"
        )
    try:
        w = np.array(mask, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"mask must be a name or 6 weights, got {mask!r}") from None
    if w.shape != (6,):
        raise ArgumentValueError(
            f"mask must have 6 weights (x, y, z, rx, ry, rz), got shape {w.shape}"
        )
    if not (np.isfinite(w).all() and (w >= 0).all()) or not (w > 0).any():
        raise ArgumentValueError(f"mask weights must be finite, >= 0 and not all 0, got {mask!r}")
    return Mask(tuple(float(x) for x in w), -1, "")


def parse_tolerances(tolerances: Any, mask: Mask) -> Mask:
    """``tolerances=`` of :func:`fofly.ik.solve` (None, or six bounds ``(x, y, z, rx, ry, rz)
    >= 0``, ``inf`` allowed), checked, as a :class:`Mask` (``mask`` must be the whole pose)."""
    if tolerances is None:
        return mask
    try:
        b = np.array(tolerances, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"tolerances must be 6 numbers (x, y, z, rx, ry, rz), got {tolerances!r}"
        ) from None
    if b.shape != (6,):
        raise ArgumentValueError(
            f"tolerances must have 6 values (x, y, z, rx, ry, rz), got shape {b.shape}"
        )
    if np.isnan(b).any() or (b < 0).any():
        raise ArgumentValueError(f"tolerances must be >= 0 (inf frees an axis), got {b.tolist()}")
    if not mask.full:
        raise ArgumentValueError(
            "tolerances and mask cannot be combined: a tolerance of inf frees an axis"
        )
    return Mask((1.0,) * 6, -1, "tolerances", tuple(float(x) for x in b))


def _dead(x: np.ndarray, b: float) -> np.ndarray:
    """``x`` less ``b`` toward 0, 0 within ``[-b, b]`` (the compiled kernel's ``_dead``)."""
    return np.where(x > b, x - b, np.where(x < -b, x + b, 0.0))


def tolerated_errors(
    M: np.ndarray, T: np.ndarray, bounds: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """(position, orientation) errors of poses ``M`` against ``T`` (``(..., 3, 4)`` top rows)
    under per-axis tolerances (module doc): the lengths of the target-frame components'
    parts beyond their bounds."""
    dp = T[..., :, 3] - M[..., :, 3]
    w, sn, ang = _rotation(M, T)
    f = np.where(sn > 1e-300, ang / np.maximum(sn, 1e-300), 1.0)
    v = w * f[..., None]
    p2 = np.zeros(dp.shape[:-1])
    r2 = np.zeros(dp.shape[:-1])
    for i in range(3):
        a = T[..., :, i]  # the target's axis i in the base frame
        pt = _dead(
            (a[..., 0] * dp[..., 0] + a[..., 1] * dp[..., 1]) + a[..., 2] * dp[..., 2], bounds[i]
        )
        rt = _dead(
            (a[..., 0] * v[..., 0] + a[..., 1] * v[..., 1]) + a[..., 2] * v[..., 2], bounds[3 + i]
        )
        p2 = p2 + pt * pt
        r2 = r2 + rt * rt
    return np.sqrt(p2), np.sqrt(r2)


def _rotation(M: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, ...]:
    """The rotation from ``M`` to ``T`` (``(..., 3, 4)`` top rows): ``w`` (the skew part of
    R* R^T), the angle's sine (``|w|``) and the angle."""
    R = np.einsum("...ij,...kj->...ik", T[..., :3], M[..., :3])  # R* R^T
    w = 0.5 * np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1
    )
    cos = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    sn = np.linalg.norm(w, axis=-1)
    ang = np.arctan2(sn, cos)
    return w, sn, ang


def masked_errors(M: np.ndarray, T: np.ndarray, mask: Mask) -> tuple[np.ndarray, np.ndarray]:
    """(position, orientation) errors of poses ``M`` against ``T`` (both ``(..., 3, 4)`` top
    rows) as the mask counts them (module doc)."""
    if mask.bounds is not None:
        return tolerated_errors(M, T, mask.bounds)
    c = mask.counted
    dp = T[..., :, 3] - M[..., :, 3]
    pos = np.sqrt((dp * dp * c[:3]).sum(-1))
    if mask.axis >= 0:
        a, b = M[..., :, mask.axis], T[..., :, mask.axis]
        sn = np.linalg.norm(np.cross(a, b), axis=-1)
        return pos, np.arctan2(sn, (a * b).sum(-1))
    w, sn, ang = _rotation(M, T)
    if c[3:].all():
        return pos, ang
    f = np.where(sn > 1e-300, ang / np.maximum(sn, 1e-300), 1.0)
    v = w * f[..., None]
    return pos, np.sqrt((v * v * c[3:]).sum(-1))
