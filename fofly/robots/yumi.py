"""The ABB YuMi left arm of the HMFOA paper (Table 1), in millimetres and radians.

Table 1 is a standard DH table (eq. 1); its theta column is a constant joint offset
(``theta_i = q_i + offset_i``), its angles are degrees (converted here) and its joint limits
bound the joint variable ``q``.  With this reading the paper's Table 5 solutions reproduce its
Table 6 pose errors (tests/test_kinematics.py).  The end link ``tool`` is the frame of eq. 2.
"""

from __future__ import annotations

from ..data.shi2020 import YUMI_LEFT_DH
from .robot import Robot, from_dh

__all__ = ["yumi_left"]


def yumi_left() -> Robot:
    """The 7-DOF YuMi left arm from the paper's Table 1 (entry point ``yumi-left``)."""
    return from_dh(YUMI_LEFT_DH, name="yumi-left", degrees=True, length_unit="mm")
