"""The KUKA LBR iiwa 14 R820 arm (7 DOF), from its standard DH parameters, in metres.

Kinematics: the standard DH table of the LBR iiwa 14 R820 (``d1 = 0.36``, ``d3 = 0.42``,
``d5 = 0.40``, ``d7 = 0.126`` m, every ``a = 0``, ``alpha = -90, 90, 90, -90, -90, 90, 0``
degrees), as given by Faria, Ferreira, Erlhagen, Monteiro & Bicho, "Position-based
kinematics for 7-DoF serial manipulators with global configuration control, joint limit and
singularity avoidance", Mechanism and Machine Theory 121 (2018) 317-334, which matches the
link lengths of KUKA's data sheet.  Joint limits: KUKA Roboter GmbH, "LBR iiwa 7 R800, LBR iiwa
14 R820 Specifications" (axis ranges A1-A7: ±170, ±120, ±170, ±120, ±170, ±120, ±175 degrees).
The end link ``tool`` is DH frame 7 (the flange).
"""

from __future__ import annotations

from .robot import Robot, from_dh

__all__ = ["KUKA_IIWA14_DH", "kuka_iiwa14"]

#: Rows ``(d, theta_offset, a, alpha, lower, upper)`` (see :data:`fofly.robots.dh.DH_COLUMNS`):
#: metres and degrees.
KUKA_IIWA14_DH = (
    (0.36, 0.0, 0.0, -90.0, -170.0, 170.0),
    (0.0, 0.0, 0.0, 90.0, -120.0, 120.0),
    (0.42, 0.0, 0.0, 90.0, -170.0, 170.0),
    (0.0, 0.0, 0.0, -90.0, -120.0, 120.0),
    (0.40, 0.0, 0.0, -90.0, -170.0, 170.0),
    (0.0, 0.0, 0.0, 90.0, -120.0, 120.0),
    (0.126, 0.0, 0.0, 0.0, -175.0, 175.0),
)


def kuka_iiwa14() -> Robot:
    """The KUKA LBR iiwa 14 R820, base to flange (entry point ``kuka-iiwa14``)."""
    return from_dh(KUKA_IIWA14_DH, name="kuka-iiwa14", degrees=True, length_unit="m")
