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
A movable joint's axis may have any finite non-zero length: it is rescaled by a power of two
before its norm is taken (exact, so ordinary axes are untouched), so ``1e155`` or ``1e-160``
components give a unit axis; a zero axis is refused.  The joints' graph must be a forest
(no cycle anywhere, whatever ``root_link`` is asked for), and the path at most
:data:`MAX_CHAIN_JOINTS` joints long.

Input: a ``str`` is URDF text if, after a byte-order mark and whitespace, it starts with
``<``, else a file path; ``bytes`` and files are handed to the XML parser undecoded, so a
BOM or an ``encoding`` declaration (UTF-16, latin-1, ...) is honoured.  Error messages quote
at most a short excerpt of the input.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, ArgumentValueError, check_real

__all__ = [
    "MAX_CHAIN_JOINTS",
    "URDFError",
    "check_chain_length",
    "load_urdf_text",
    "parse_urdf",
    "rpy_matrix",
    "write_urdf",
]

#: The longest serial path (joints from the root link to the end link, fixed ones included)
#: fofly builds.  pytorch-kinematics walks a chain recursively (``Chain._get_joints``,
#: ``find_frame``, ``Frame.to``: one Python call per joint) and builds it in time quadratic
#: in its length (about a second at 500 joints); this bound keeps that recursion far below
#: Python's default limit of 1000 whatever the caller's own stack.
MAX_CHAIN_JOINTS = 512
_EXCERPT = 60  # characters of the input an error message may quote
_LISTED = 10  # names an error message may list

_MOVABLE = ("revolute", "prismatic")
_KNOWN_TYPES = ("revolute", "prismatic", "fixed", "continuous", "floating", "planar")


class URDFError(ArgumentValueError):
    """A URDF that cannot be used as a serial chain (the message says why)."""


def _excerpt(text: Any, limit: int = _EXCERPT) -> str:
    """``repr`` of ``text``, cut to about ``limit`` characters with the length said."""
    r = repr(text)
    if len(r) <= limit:
        return r
    return f"{r[:limit]}... ({len(text)} characters)"


def _listed(names: Any) -> str:
    names = sorted(names)
    head = ", ".join(_excerpt(n) for n in names[:_LISTED])
    more = len(names) - _LISTED
    return f"[{head}{f', ... and {more} more' if more > 0 else ''}]"


def check_chain_length(n_joints: int) -> None:
    """Refuse a serial path longer than :data:`MAX_CHAIN_JOINTS` joints, with a clear error."""
    if n_joints > MAX_CHAIN_JOINTS:
        raise URDFError(
            f"the chain has {n_joints} joints; fofly builds chains of at most "
            f"{MAX_CHAIN_JOINTS} (pytorch-kinematics walks chains recursively)"
        )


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
_BOM = "\ufeff"


def load_urdf_text(urdf: str | os.PathLike[str] | bytes) -> str | bytes:
    """The URDF document from XML text, bytes or a file path, for :func:`parse_urdf`.

    A ``str`` whose first character after a byte-order mark and whitespace is ``<`` is the
    text itself; any other ``str`` is a path.  ``bytes`` and a file's content are returned
    undecoded: the XML parser reads their BOM or ``encoding`` declaration.
    """
    if isinstance(urdf, (bytes, bytearray, memoryview)):
        return bytes(urdf)
    if isinstance(urdf, str) and urdf.lstrip(_BOM + " \t\r\n").startswith("<"):
        return urdf.lstrip(_BOM)
    if not isinstance(urdf, (str, os.PathLike)):
        raise ArgumentTypeError(f"urdf must be URDF text or a file path, got {type(urdf).__name__}")
    name = os.fspath(urdf)
    if isinstance(name, bytes) or "\0" in name or "\n" in name or len(name) > 4096:
        raise FileNotFoundError(
            f"URDF file {_excerpt(name)} is not a usable path (and not URDF text, which starts "
            "with '<')"
        )
    path = Path(name)
    shown = repr(name)  # a usable path (<= 4096 characters) is shown whole
    try:
        found = path.is_file()
    except OSError as exc:
        raise FileNotFoundError(f"URDF file {shown} cannot be read: {exc.strerror}") from None
    if not found:
        raise FileNotFoundError(f"URDF file {shown} does not exist (or is not a file)")
    return path.read_bytes()


def _parse_xml(document: str | bytes) -> Any:
    import defusedxml.ElementTree as DET
    from defusedxml import DefusedXmlException

    try:
        return DET.fromstring(document, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise URDFError(
            f"URDF refused: it declares a DTD or entities ({type(exc).__name__}); URDF needs "
            "neither, and they are not expanded for safety"
        ) from exc
    except SyntaxError as exc:  # xml.etree.ElementTree.ParseError
        raise URDFError(f"URDF does not parse as XML: {_excerpt(str(exc), 200)}") from exc
    except (ValueError, LookupError) as exc:  # e.g. a multi-byte encoding without a BOM
        raise URDFError(
            f"URDF cannot be decoded: {_excerpt(str(exc), 200)}; declare an encoding the "
            "XML parser reads (UTF-8, UTF-16 with a BOM, latin-1, ...)"
        ) from exc


def _floats(text: str | None, n: int, what: str, default: tuple[float, ...]) -> tuple:
    if text is None:
        return default
    parts = text.split()
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise URDFError(f"{what} must be {n} numbers, got {_excerpt(text)}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise URDFError(f"{what} must be {n} finite numbers, got {_excerpt(text)}")
    return vals


def _number(elem: Any, attr: str, what: str) -> float | None:
    text = elem.get(attr)
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        raise URDFError(f"{what} must be a number, got {_excerpt(text)}") from None
    if not math.isfinite(v):
        raise URDFError(f"{what} must be finite, got {_excerpt(text)}")
    return v


def _read_joint(j: Any) -> JointSpec:
    name = j.get("name")
    if not name:
        raise URDFError("a <joint> has no name attribute")
    shown = _excerpt(name)
    jtype = j.get("type")
    if jtype not in _KNOWN_TYPES:
        raise URDFError(f"joint {shown} has type {_excerpt(jtype)}; expected one of {_KNOWN_TYPES}")
    parent, child = j.find("parent"), j.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise URDFError(f"joint {shown} needs <parent link=...> and <child link=...>")
    origin = j.find("origin")
    xyz = _floats(
        None if origin is None else origin.get("xyz"), 3, f"joint {shown} origin xyz", (0.0,) * 3
    )
    rpy = _floats(
        None if origin is None else origin.get("rpy"), 3, f"joint {shown} origin rpy", (0.0,) * 3
    )
    ax = j.find("axis")
    axis = _floats(
        None if ax is None else ax.get("xyz"), 3, f"joint {shown} axis", (1.0, 0.0, 0.0)
    )  # URDF's default axis is x
    lower = upper = None
    lim = j.find("limit")
    if lim is not None:
        lower = _number(lim, "lower", f"joint {shown} lower limit")
        upper = _number(lim, "upper", f"joint {shown} upper limit")
    return JointSpec(
        name, jtype, parent.get("link"), child.get("link"), xyz, rpy, axis, lower, upper
    )


#: An axis whose largest component lies in [2^-480, 2^480] has a norm computed without
#: overflow or underflow (its largest square is a normal float64).
_SAFE_EXPONENT = 480


def _scaled_axis(axis: tuple[float, float, float]) -> tuple[float, float, float] | None:
    """``axis`` times a power of two (exact) such that its norm neither overflows nor
    underflows; the axis itself when it is already safe; ``None`` for a zero axis.

    pytorch-kinematics divides the axis by its norm: scaling by ``2^k`` first gives the same
    unit vector bit for bit wherever the plain norm was exact, and the right one where
    ``1e155`` squared overflowed or ``1e-160`` squared underflowed.
    """
    big = max(abs(a) for a in axis)
    if big == 0.0:
        return None
    exponent = math.frexp(big)[1]  # big = m * 2^exponent, 0.5 <= m < 1
    if -_SAFE_EXPONENT <= exponent <= _SAFE_EXPONENT:
        return axis
    return tuple(math.ldexp(a, -exponent) for a in axis)  # type: ignore[return-value]


def _check_movable(j: JointSpec, has_mimic: bool) -> JointSpec:
    shown = _excerpt(j.name)
    if j.type == "continuous":
        raise URDFError(
            f"joint {shown} is continuous: it has no position limits, and the IK search "
            "box needs them; make it revolute with <limit lower=... upper=...>"
        )
    if j.type in ("floating", "planar"):
        raise URDFError(f"joint {shown} is {j.type}: only revolute/prismatic/fixed are supported")
    if j.type == "fixed":
        return j
    if has_mimic:
        raise URDFError(f"joint {shown} mimics another joint: mimic joints are not supported")
    if j.lower is None or j.upper is None:
        raise URDFError(f"joint {shown} ({j.type}) has no limits: give <limit lower=... upper=...>")
    if not j.lower < j.upper:
        raise URDFError(f"joint {shown} has lower limit {j.lower!r} >= upper limit {j.upper!r}")
    axis = _scaled_axis(j.axis)
    if axis is None:
        raise URDFError(f"joint {shown} has a zero axis {j.axis!r}; a {j.type} joint needs one")
    return j if axis == j.axis else replace(j, axis=axis)


def _duplicates(names: list[str]) -> list[str]:
    return sorted(n for n, c in Counter(names).items() if c > 1)


def _check_forest(parent_of: dict[str, JointSpec]) -> None:
    """Refuse a cycle anywhere in the joints' graph (each link has one parent at most, so
    following parents from every link, with memory of the links already cleared, is linear)."""
    cleared: set[str] = set()
    for start in parent_of:
        path: list[str] = []
        on_path: set[str] = set()
        link = start
        while link in parent_of and link not in cleared:
            if link in on_path:
                raise URDFError(
                    f"not a serial chain: the joints through link {_excerpt(link)} form a loop"
                )
            on_path.add(link)
            path.append(link)
            link = parent_of[link].parent
        cleared.update(path)


def parse_urdf(document: str | bytes, end_link: str, root_link: str | None = None) -> ChainSpec:
    """Read the serial chain from ``root_link`` (default: the tree's root) to ``end_link``.

    ``document`` is URDF text or undecoded bytes (see :func:`load_urdf_text`).
    """
    if not isinstance(end_link, str) or not end_link:
        raise ArgumentTypeError(f"end_link must be a non-empty link name, got {_excerpt(end_link)}")
    if root_link is not None and (not isinstance(root_link, str) or not root_link):
        raise ArgumentTypeError(
            f"root_link must be None or a non-empty link name, got {_excerpt(root_link)}"
        )
    if not isinstance(document, (str, bytes)):
        raise ArgumentTypeError(f"URDF must be text or bytes, got {type(document).__name__}")
    root = _parse_xml(document)
    if root.tag != "robot":
        raise URDFError(f"URDF's root element must be <robot>, got <{_excerpt(root.tag)}>")
    links = [e.get("name") for e in root.findall("link")]
    if any(not n for n in links):
        raise URDFError("a <link> has no name attribute")
    dup = _duplicates(links)
    if dup:
        raise URDFError(f"link name(s) {_listed(dup)} appear more than once")
    link_set = set(links)
    elems = root.findall("joint")
    joints = [_read_joint(e) for e in elems]
    dup = _duplicates([j.name for j in joints])
    if dup:
        raise URDFError(f"joint name(s) {_listed(dup)} appear more than once")
    mimic = {j.name for j, e in zip(joints, elems, strict=True) if e.find("mimic") is not None}
    parent_of: dict[str, JointSpec] = {}
    for j in joints:
        for link in (j.parent, j.child):
            if link not in link_set:
                raise URDFError(
                    f"joint {_excerpt(j.name)} refers to link {_excerpt(link)}, which is not "
                    "defined"
                )
        if j.child in parent_of:
            raise URDFError(
                f"not a serial chain: link {_excerpt(j.child)} is the child of two joints, "
                f"{_excerpt(parent_of[j.child].name)} and {_excerpt(j.name)} "
                "(closed kinematic loop)"
            )
        parent_of[j.child] = j
    _check_forest(parent_of)
    for name in (end_link, root_link):
        if name is not None and name not in link_set:
            raise URDFError(
                f"no link named {_excerpt(name)}; the URDF's links are {_listed(link_set)}"
            )
    path: list[JointSpec] = []
    link = end_link
    while link != root_link and link in parent_of:  # ends: the forest has no cycle
        j = parent_of[link]
        path.append(j)
        link = j.parent
    if root_link is not None and link != root_link:
        raise URDFError(
            f"link {_excerpt(end_link)} is not below link {_excerpt(root_link)} in the URDF's tree"
        )
    check_chain_length(len(path))
    path.reverse()
    path = [_check_movable(j, j.name in mimic) for j in path]
    spec = ChainSpec(root.get("name") or "robot", link, end_link, tuple(path))
    if not spec.movable:
        raise URDFError(
            f"the chain from {_excerpt(link)} to {_excerpt(end_link)} has no movable joint"
        )
    return spec


# -- writing ---------------------------------------------------------------------------------
def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)  # repr round-trips float64 exactly


def write_urdf(spec: ChainSpec, *, length_scale: float = 1.0, comment: str | None = None) -> str:
    """URDF text of a serial chain (kinematics only); lengths multiplied by ``length_scale``.

    Numbers are written with ``repr``, so ``parse_urdf(write_urdf(spec))`` is exact.
    """
    s = check_real("length_scale", length_scale, positive=True)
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
    """The float64 pytorch-kinematics ``SerialChain`` of ``spec``, built frame by frame.

    Frames are :class:`fofly.robots._frames.ChainFrame`, so that ``SerialChain``'s copies of
    the path take linear time and no recursion (see that module).
    """
    import pytorch_kinematics as pk
    import torch
    from pytorch_kinematics.frame import Joint, Link

    from ._frames import ChainFrame, relinking

    check_chain_length(len(spec.joints))
    f64 = torch.float64
    root = ChainFrame(spec.root_link, link=Link(spec.root_link), joint=Joint(dtype=f64))
    parent = root
    for j in spec.joints:
        offset = pk.Transform3d(matrix=torch.tensor(j.origin(), dtype=f64))
        limits = None if j.type == "fixed" else (float(j.lower), float(j.upper))
        joint = Joint(
            j.name, offset=offset, joint_type=j.type, axis=j.axis, dtype=f64, limits=limits
        )
        child = ChainFrame(j.child, link=Link(j.child), joint=joint)
        parent.children = [child]
        parent = child
    chain = pk.Chain(root, dtype=f64)
    with relinking():
        return pk.SerialChain(chain, spec.end_link, dtype=f64)
