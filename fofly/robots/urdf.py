"""URDF text -> a validated serial chain -> a float64 pytorch-kinematics ``SerialChain``.

The URDF is parsed with ``defusedxml`` (no DTD, no entity expansion, no external entities)
and only its kinematics are read: links, and joints with ``origin`` (xyz, rpy), ``axis`` and
``limit``.  The path from the root link to the requested end link must be a serial chain:
every link has at most one parent joint and there is no loop; branches off that path (e.g.
the other arm, gripper fingers) are ignored, as pytorch-kinematics' ``SerialChain`` does.

The chain is built here, frame by frame, in float64: pytorch-kinematics 0.10 turns each
joint origin's rpy into a rotation in float32 (``_convert_transform`` in its ``urdf.py``),
which on the YuMi arm puts about 3e-5 mm of error into the forward kinematics.

Movable joints must be ``revolute`` or ``prismatic`` with explicit finite ``lower <
upper`` limits (they become the problem's search box); ``continuous``, ``floating`` and
``planar`` joints, mimic joints and joints without limits are refused with a clear error.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["URDFError", "load_urdf_text", "parse_urdf", "rpy_matrix", "write_urdf"]

_MOVABLE = ("revolute", "prismatic")
_KNOWN_TYPES = ("revolute", "prismatic", "fixed", "continuous", "floating", "planar")


class URDFError(ValueError):
    """A URDF that cannot be used as a serial chain (the message says why)."""


@dataclass(frozen=True)
class JointSpec:
    """One joint of the serial path: its origin, axis and limits (float64, radians)."""

    name: str
    type: str  # revolute | prismatic | fixed
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None

    def origin(self) -> np.ndarray:
        """The joint's origin as a float64 4x4 (URDF: ``Trans(xyz) Rz(y) Ry(p) Rx(r)``)."""
        m = np.eye(4)
        m[:3, :3] = rpy_matrix(*self.rpy)
        m[:3, 3] = self.xyz
        return m


@dataclass(frozen=True)
class ChainSpec:
    """A serial chain read from a URDF: the root link, the joints in order, the end link."""

    robot: str
    root_link: str
    end_link: str
    joints: tuple[JointSpec, ...]

    @property
    def movable(self) -> tuple[JointSpec, ...]:
        return tuple(j for j in self.joints if j.type in _MOVABLE)


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw rotation ``Rz(yaw) Ry(pitch) Rx(roll)``, float64."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


# -- reading ---------------------------------------------------------------------------------
def load_urdf_text(urdf: str | os.PathLike[str] | bytes) -> str:
    """URDF text from XML text (a ``str`` that starts with ``<``), bytes or a file path."""
    if isinstance(urdf, bytes):
        return urdf.decode("utf-8")
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        return urdf
    if not isinstance(urdf, (str, os.PathLike)):
        raise TypeError(f"urdf must be URDF text or a file path, got {type(urdf).__name__}")
    path = Path(urdf)
    if not path.is_file():
        raise FileNotFoundError(f"URDF file {str(path)!r} does not exist (or is not a file)")
    return path.read_text(encoding="utf-8")


def _parse_xml(text: str) -> Any:
    import defusedxml.ElementTree as DET
    from defusedxml import DefusedXmlException

    try:
        return DET.fromstring(text, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise URDFError(
            f"URDF refused: it declares a DTD or entities ({exc!r}); URDF needs neither, "
            "and they are not expanded for safety"
        ) from exc
    except SyntaxError as exc:  # xml.etree.ElementTree.ParseError
        raise URDFError(f"URDF does not parse as XML: {exc}") from exc


def _floats(text: str | None, n: int, what: str, default: tuple[float, ...]) -> tuple:
    if text is None:
        return default
    parts = text.split()
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise URDFError(f"{what} must be {n} numbers, got {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise URDFError(f"{what} must be {n} finite numbers, got {text!r}")
    return vals


def _number(elem: Any, attr: str, what: str) -> float | None:
    text = elem.get(attr)
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        raise URDFError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise URDFError(f"{what} must be finite, got {text!r}")
    return v


def _read_joint(j: Any) -> JointSpec:
    name = j.get("name")
    if not name:
        raise URDFError("a <joint> has no name attribute")
    jtype = j.get("type")
    if jtype not in _KNOWN_TYPES:
        raise URDFError(f"joint {name!r} has type {jtype!r}; expected one of {_KNOWN_TYPES}")
    parent, child = j.find("parent"), j.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise URDFError(f"joint {name!r} needs <parent link=...> and <child link=...>")
    origin = j.find("origin")
    xyz = _floats(
        None if origin is None else origin.get("xyz"), 3, f"joint {name!r} origin xyz", (0.0,) * 3
    )
    rpy = _floats(
        None if origin is None else origin.get("rpy"), 3, f"joint {name!r} origin rpy", (0.0,) * 3
    )
    ax = j.find("axis")
    axis = _floats(
        None if ax is None else ax.get("xyz"), 3, f"joint {name!r} axis", (1.0, 0.0, 0.0)
    )  # URDF's default axis is x
    lower = upper = None
    lim = j.find("limit")
    if lim is not None:
        lower = _number(lim, "lower", f"joint {name!r} lower limit")
        upper = _number(lim, "upper", f"joint {name!r} upper limit")
    return JointSpec(
        name, jtype, parent.get("link"), child.get("link"), xyz, rpy, axis, lower, upper
    )


def _check_movable(j: JointSpec, has_mimic: bool) -> JointSpec:
    if j.type == "continuous":
        raise URDFError(
            f"joint {j.name!r} is continuous: it has no position limits, and the IK search "
            "box needs them; make it revolute with <limit lower=... upper=...>"
        )
    if j.type in ("floating", "planar"):
        raise URDFError(
            f"joint {j.name!r} is {j.type}: only revolute/prismatic/fixed are supported"
        )
    if j.type == "fixed":
        return j
    if has_mimic:
        raise URDFError(f"joint {j.name!r} mimics another joint: mimic joints are not supported")
    if j.lower is None or j.upper is None:
        raise URDFError(
            f"joint {j.name!r} ({j.type}) has no limits: give <limit lower=... upper=...>"
        )
    if not j.lower < j.upper:
        raise URDFError(f"joint {j.name!r} has lower limit {j.lower!r} >= upper limit {j.upper!r}")
    norm = math.sqrt(sum(a * a for a in j.axis))
    if norm == 0.0:
        raise URDFError(f"joint {j.name!r} has a zero axis {j.axis!r}")
    return j


def parse_urdf(text: str, end_link: str, root_link: str | None = None) -> ChainSpec:
    """Read the serial chain from ``root_link`` (default: the tree's root) to ``end_link``."""
    if not isinstance(end_link, str) or not end_link:
        raise TypeError(f"end_link must be a non-empty link name, got {end_link!r}")
    root = _parse_xml(text)
    if root.tag != "robot":
        raise URDFError(f"URDF's root element must be <robot>, got <{root.tag}>")
    links = [e.get("name") for e in root.findall("link")]
    if any(not n for n in links):
        raise URDFError("a <link> has no name attribute")
    if len(set(links)) != len(links):
        dup = sorted({n for n in links if links.count(n) > 1})
        raise URDFError(f"link name(s) {dup} appear more than once")
    link_set = set(links)
    elems = root.findall("joint")
    joints = [_read_joint(e) for e in elems]
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise URDFError(f"joint name(s) {dup} appear more than once")
    mimic = {j.name for j, e in zip(joints, elems, strict=True) if e.find("mimic") is not None}
    parent_of: dict[str, JointSpec] = {}
    for j in joints:
        for link in (j.parent, j.child):
            if link not in link_set:
                raise URDFError(f"joint {j.name!r} refers to link {link!r}, which is not defined")
        if j.child in parent_of:
            raise URDFError(
                f"not a serial chain: link {j.child!r} is the child of two joints, "
                f"{parent_of[j.child].name!r} and {j.name!r} (closed kinematic loop)"
            )
        parent_of[j.child] = j
    if end_link not in link_set:
        raise URDFError(f"no link named {end_link!r}; the URDF's links are {sorted(link_set)}")
    if root_link is not None and root_link not in link_set:
        raise URDFError(f"no link named {root_link!r}; the URDF's links are {sorted(link_set)}")
    path: list[JointSpec] = []
    link, seen = end_link, {end_link}
    while link != root_link and link in parent_of:
        j = parent_of[link]
        path.append(j)
        link = j.parent
        if link in seen:
            raise URDFError(f"not a serial chain: the joints through link {link!r} form a loop")
        seen.add(link)
    if root_link is not None and link != root_link:
        raise URDFError(f"link {end_link!r} is not below link {root_link!r} in the URDF's tree")
    path.reverse()
    path = [_check_movable(j, j.name in mimic) for j in path]
    spec = ChainSpec(root.get("name") or "robot", link, end_link, tuple(path))
    if not spec.movable:
        raise URDFError(f"the chain from {link!r} to {end_link!r} has no movable joint")
    return spec


# -- writing ---------------------------------------------------------------------------------
def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)  # repr round-trips float64 exactly


def write_urdf(spec: ChainSpec, *, length_scale: float = 1.0, comment: str | None = None) -> str:
    """URDF text of a serial chain (kinematics only); lengths multiplied by ``length_scale``.

    Numbers are written with ``repr``, so ``parse_urdf(write_urdf(spec))`` is exact.
    """
    s = float(length_scale)
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"length_scale must be a positive finite number, got {length_scale!r}")
    out = ['<?xml version="1.0"?>']
    if comment:
        out.append(f"<!-- {comment.replace('--', '- -')} -->")
    out.append(f'<robot name="{_attr(spec.robot)}">')
    out.append(f'  <link name="{_attr(spec.root_link)}"/>')
    for j in spec.joints:
        out.append(f'  <link name="{_attr(j.child)}"/>')
    for j in spec.joints:
        out.append(f'  <joint name="{_attr(j.name)}" type="{j.type}">')
        out.append(f'    <parent link="{_attr(j.parent)}"/>')
        out.append(f'    <child link="{_attr(j.child)}"/>')
        xyz = tuple(v * s for v in j.xyz)
        out.append(f'    <origin xyz="{_fmt(xyz)}" rpy="{_fmt(j.rpy)}"/>')
        if j.type != "fixed":
            lo, up = (j.lower, j.upper) if j.type == "revolute" else (j.lower * s, j.upper * s)
            out.append(f'    <axis xyz="{_fmt(j.axis)}"/>')
            out.append(f'    <limit lower="{lo!r}" upper="{up!r}" effort="0" velocity="0"/>')
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _attr(name: str) -> str:
    return name.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


# -- pytorch-kinematics ------------------------------------------------------------------------
def build_chain(spec: ChainSpec) -> Any:
    """The float64 pytorch-kinematics ``SerialChain`` of ``spec``, built frame by frame."""
    import pytorch_kinematics as pk
    import torch
    from pytorch_kinematics.frame import Frame, Joint, Link

    f64 = torch.float64
    root = Frame(spec.root_link, link=Link(spec.root_link), joint=Joint(dtype=f64))
    parent = root
    for j in spec.joints:
        offset = pk.Transform3d(matrix=torch.tensor(j.origin(), dtype=f64))
        limits = None if j.type == "fixed" else (float(j.lower), float(j.upper))
        joint = Joint(
            j.name, offset=offset, joint_type=j.type, axis=j.axis, dtype=f64, limits=limits
        )
        child = Frame(j.child, link=Link(j.child), joint=joint)
        parent.children = [child]
        parent = child
    chain = pk.Chain(root, dtype=f64)
    return pk.SerialChain(chain, spec.end_link, dtype=f64)
