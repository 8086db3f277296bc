"""The Franka Emika Panda arm (7 DOF), from Franka's published modified DH table, in metres.

Source: Franka Control Interface documentation, "Robot and interface specifications"
(https://frankaemika.github.io/docs/control_parameters.html): the modified (Craig) DH
parameters of joints 1-7 and the flange, and the joint position limits ``q_min`` / ``q_max``
of the Panda.  The end link ``flange`` is the flange frame of that table (no hand).
"""

from __future__ import annotations

import math

from .mdh import from_mdh
from .robot import Robot

__all__ = ["FRANKA_PANDA_FLANGE", "FRANKA_PANDA_MDH", "franka_panda"]

_H = math.pi / 2
#: Rows ``(a_{i-1}, alpha_{i-1}, d_i, theta_offset_i, q_min_i, q_max_i)``: metres, radians.
FRANKA_PANDA_MDH = (
    (0.0, 0.0, 0.333, 0.0, -2.8973, 2.8973),
    (0.0, -_H, 0.0, 0.0, -1.7628, 1.7628),
    (0.0, _H, 0.316, 0.0, -2.8973, 2.8973),
    (0.0825, _H, 0.0, 0.0, -3.0718, -0.0698),
    (-0.0825, -_H, 0.384, 0.0, -2.8973, 2.8973),
    (0.0, _H, 0.0, 0.0, -0.0175, 3.7525),
    (0.088, _H, 0.0, 0.0, -2.8973, 2.8973),
)
#: The flange row ``(a, alpha, d, theta)`` of the same table.
FRANKA_PANDA_FLANGE = (0.0, 0.0, 0.107, 0.0)


def franka_panda() -> Robot:
    """The Franka Emika Panda, base to flange (entry point ``franka-panda``)."""
    return from_mdh(
        FRANKA_PANDA_MDH, tool=FRANKA_PANDA_FLANGE, name="franka-panda", length_unit="m"
    )
