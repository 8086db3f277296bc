"""The chain model: a typed description of a serial chain's links and joints.

A :class:`ChainSpec` is what every road to a :class:`fofly.robots.Robot` builds first: the URDF
reader (:mod:`fofly.robots.urdf`), the DH and modified-DH tables (:mod:`fofly.robots.dh`,
:mod:`fofly.robots.mdh`) and the frame helpers (``Robot.with_tool`` / ``with_base``).  The
pytorch-kinematics chain is built from it (:mod:`fofly.robots.pk`) and the URDF writer writes it
(:func:`fofly.robots.urdf.write_urdf`).

Every number is a float64; angles in radians, lengths in the robot's unit.  A joint's origin is
URDF's ``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)``, or, for a frame given as a matrix (a tool or
base transform, a reversed fixed joint), that matrix itself (:attr:`JointSpec.transform`), so it
is used exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ArgumentValueError

__all__ = [
    "JOINT_TYPES",
    "MAX_CHAIN_JOINTS",
    "MOVABLE_TYPES",
    "ChainSpec",
    "JointSpec",
    "URDFError",
    "check_chain_length",
    "matrix_rpy",
    "rpy_matrix",
    "transform_tuple",
]

#: The longest serial path (joints from the root link to the end link, fixed ones included)
#: fofly builds.  pytorch-kinematics walks a chain recursively (``Chain._get_joints``,
#: ``find_frame``, ``Frame.to``: one Python call per joint) and builds it in time quadratic
#: in its length (about a second at 500 joints); this bound keeps that recursion far below
#: Python's default limit of 1000 whatever the caller's own stack.
MAX_CHAIN_JOINTS = 512

#: Joint types of a chain: ``continuous`` is an unbounded revolute joint.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
MOVABLE_TYPES = ("revolute", "continuous", "prismatic")

Matrix34 = tuple[tuple[float, ...], ...]


class URDFError(ArgumentValueError):
    """A robot description (a URDF, a DH table) that cannot be used as a serial chain (the
    message says why)."""


def check_chain_length(n_joints: int) -> None:
    """Refuse a serial path longer than :data:`MAX_CHAIN_JOINTS` joints, with a clear error."""
    if n_joints > MAX_CHAIN_JOINTS:
        raise URDFError(
            f"the chain has {n_joints} joints; fofly builds chains of at most "
            f"{MAX_CHAIN_JOINTS} (pytorch-kinematics walks chains recursively)"
        )


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw rotation ``Rz(yaw) Ry(pitch) Rx(roll)``, float64."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def matrix_rpy(R: Any) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of a rotation matrix (``R = Rz(y) Ry(p) Rx(r)``)."""
    R = np.asarray(R, dtype=np.float64)
    s = float(np.clip(-R[2, 0], -1.0, 1.0))
    pitch = math.asin(s)
    if math.cos(pitch) > 1e-12:
        return (
            math.atan2(R[2, 1], R[2, 2]),
            pitch,
            math.atan2(R[1, 0], R[0, 0]),
        )
    # gimbal lock: yaw folds into roll
    if s > 0:  # pitch = +pi/2: R = Ry(pi/2) Rx(r)
        return math.atan2(R[0, 1], R[1, 1]), math.pi / 2, 0.0
    return math.atan2(-R[0, 1], R[1, 1]), -math.pi / 2, 0.0


def transform_tuple(T: Any) -> Matrix34:
    """The top three rows of a 4x4 (or 3x4) transform as nested float tuples (hashable)."""
    A = np.asarray(T, dtype=np.float64)
    return tuple(tuple(float(v) for v in row) for row in A[:3, :4])


@dataclass(frozen=True)
class JointSpec:
    """One joint of the serial path: its type, links, origin, axis and limits.

    Attributes
    ----------
    name, type:
        The joint's name and type, one of :data:`JOINT_TYPES`.
    parent, child:
        The links it joins (the child moves with the joint).
    xyz, rpy:
        The origin (URDF: ``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)``); ignored when
        ``transform`` is given.
    axis:
        The joint axis in the joint frame (a unit vector for movable joints).
    lower, upper:
        Position limits of a revolute or prismatic joint (rad or length unit); ``None`` for
        fixed and continuous joints.
    transform:
        The origin as the top three rows of a 4x4 matrix, used exactly (a tool or base
        frame, a fixed joint walked backwards); ``None`` for an ``xyz``/``rpy`` origin.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float | None = None
    upper: float | None = None
    transform: Matrix34 | None = None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES

    def origin(self) -> np.ndarray:
        """The joint's origin as a float64 4x4."""
        m = np.eye(4)
        if self.transform is not None:
            m[:3, :4] = self.transform
            return m
        m[:3, :3] = rpy_matrix(*self.rpy)
        m[:3, 3] = self.xyz
        return m

    def unit_axis(self) -> np.ndarray:
        """The axis divided by its norm, float64 ``(3,)``: the unit axis of the chain's joint.

        pytorch-kinematics divides a joint's axis by ``axis.norm()``.  This sums the squares
        as a chain of fused multiply-adds (``fma(z, z, fma(y, y, x * x))``, one rounding per
        term, exactly in rationals), the order in which torch's CPU norm gave the same bits
        on every axis tested (x86-64 with FMA), so the compiled kernel's axes are the
        chain's without importing torch; elsewhere they are within 1 ulp of them (tested).
        A unit axis is itself.
        """
        x, y, z = (float(a) for a in self.axis)
        s = x * x
        s = float(Fraction(y) * Fraction(y) + Fraction(s))
        s = float(Fraction(z) * Fraction(z) + Fraction(s))
        n = math.sqrt(s)
        return np.array([x / n, y / n, z / n], dtype=np.float64)

    def origin_xyz_rpy(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(xyz, rpy)`` of the origin (from ``transform`` when given), for a URDF file."""
        if self.transform is None:
            return self.xyz, self.rpy
        m = self.origin()
        return tuple(float(v) for v in m[:3, 3]), matrix_rpy(m[:3, :3])


@dataclass(frozen=True)
class ChainSpec:
    """A serial chain: the robot's name, the root link, the joints in order, the end link."""

    robot: str
    root_link: str
    end_link: str
    joints: tuple[JointSpec, ...]

    @property
    def movable(self) -> tuple[JointSpec, ...]:
        """The movable joints, root to end (the robot's joint vector)."""
        return tuple(j for j in self.joints if j.movable)

    @property
    def links(self) -> tuple[str, ...]:
        """Every link of the path, root to end."""
        return (self.root_link, *(j.child for j in self.joints))

    def with_tool(self, T: Any, link: str) -> ChainSpec:
        """This chain with a fixed joint from the end link to a new end ``link`` at ``T``."""
        j = JointSpec(f"{link}_joint", "fixed", self.end_link, link, transform=transform_tuple(T))
        return ChainSpec(self.robot, self.root_link, link, (*self.joints, j))

    def with_base(self, T: Any, link: str) -> ChainSpec:
        """This chain below a new root ``link``, the old root at pose ``T`` in it."""
        j = JointSpec(f"{link}_joint", "fixed", link, self.root_link, transform=transform_tuple(T))
        return ChainSpec(self.robot, link, self.end_link, (j, *self.joints))
