"""Arms shared by the kinematics and IK tests: the built-ins plus small URDFs with a prismatic
joint (the n < 6 joint-space system of the IK solver, URDF units in metres)."""

from __future__ import annotations

import fofly.robots as robots

#: 3 movable joints (revolute, prismatic, revolute), rotated origins and a fixed tool frame.
PRISMATIC_URDF = """<robot name="slider">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0 0.3 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.2" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.15 0" rpy="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.05 0.02 0.1" rpy="0.2 0.1 0"/></joint>
</robot>"""

#: The same three joints without the rotated origins and the fixed tool frame.
SLIDER_URDF = """<robot name="slider">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0 0.3 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.2" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="tool"/>
    <origin xyz="0 0.15 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"""


def all_arms() -> list:
    """Every registered robot, then the prismatic URDF (named "slider")."""
    arms = [robots.make(name) for name in sorted(robots.available())]
    arms.append(robots.from_urdf(PRISMATIC_URDF, "tool", name="slider"))
    return arms


def _joint(name, jtype, parent, child, xyz, rpy, axis, limit=""):
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>'
    )


_LIM = '<limit lower="{}" upper="{}" effort="10" velocity="1"/>'


def _ur_like(types, limits, extra=""):
    """A 6-DOF UR5-like arm (metres) with joint types and limits per joint."""
    frames = [
        ("0 0 0.089", "0 0 0", "0 0 1"),
        ("0 0.136 0", "0 1.5708 0", "0 1 0"),
        ("0 -0.12 0.425", "0 0 0", "0 1 0"),
        ("0 0 0.392", "0 1.5708 0", "0 1 0"),
        ("0 0.093 0", "0 0 0", "0 0 1"),
        ("0 0 0.095", "0 0 0", "0 1 0"),
    ]
    links = ["base_link", *(f"link{i}" for i in range(1, 7)), "tool0"]
    body = "".join(f'<link name="{n}"/>' for n in links)
    for i, ((xyz, rpy, axis), jtype, lim) in enumerate(zip(frames, types, limits, strict=True)):
        limit = "" if lim is None else _LIM.format(*lim)
        body += _joint(f"joint{i + 1}", jtype, links[i], links[i + 1], xyz, rpy, axis, limit)
    body += _joint("tool0_joint", "fixed", "link6", "tool0", "0 0.082 0", "-1.5708 0 0", "1 0 0")
    return f'<robot name="ur-like">{body}{extra}</robot>'


#: A UR5-like arm whose joints 1, 4 and 6 are continuous; joint 1 carries a <limit> (with
#: bounds) that URDF says to ignore on a continuous joint.
CONTINUOUS_URDF = _ur_like(
    ["continuous", "revolute", "revolute", "continuous", "revolute", "continuous"],
    [(-1, 1), (-2.5, 2.5), (-2.8, 2.8), None, (-2.5, 2.5), None],
)

#: A 3-joint arm with a continuous base joint (the n < 6 joint-space system).
CONTINUOUS_SLIDER_URDF = SLIDER_URDF.replace(
    '<joint name="j1" type="revolute">', '<joint name="j1" type="continuous">'
)

#: Two revolute joints; j2 mimics j1 (as gripper fingers and some wrists do).
MIMIC_URDF = SLIDER_URDF.replace(
    '<joint name="j3" type="revolute"><parent link="l2"/><child link="tool"/>',
    '<joint name="j3" type="revolute"><parent link="l2"/><child link="tool"/>'
    '<mimic joint="j1" multiplier="1" offset="0"/>',
)

#: The slider with <safety_controller> soft limits: j1 tighter than its hard limits on both
#: sides, j2 on its upper side only (the lower soft limit is looser), j3 none.
SOFT_URDF = SLIDER_URDF.replace(
    '<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>\n  <joint name="j2"',
    '<limit lower="-2" upper="2" effort="1" velocity="1"/>'
    '<safety_controller soft_lower_limit="-1.5" soft_upper_limit="1.25" k_velocity="1"/>'
    "</joint>\n"
    '  <joint name="j2"',
).replace(
    '<limit lower="-0.2" upper="0.4" effort="1" velocity="1"/>',
    '<limit lower="-0.2" upper="0.4" effort="1" velocity="1"/>'
    '<safety_controller soft_lower_limit="-0.5" soft_upper_limit="0.3" k_velocity="1"/>',
)

#: A xacro file: a macro for a link and a property for the limit; expands to a 2-joint arm.
XACRO_TEXT = """<?xml version="1.0"?>
<robot name="macro_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="lim" value="1.5"/>
  <xacro:macro name="seg" params="i parent">
    <link name="l${i}"/>
    <joint name="j${i}" type="revolute"><parent link="${parent}"/><child link="l${i}"/>
      <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
      <limit lower="${-lim}" upper="${lim}" effort="1" velocity="1"/></joint>
  </xacro:macro>
  <link name="base"/>
  <xacro:seg i="1" parent="base"/>
  <xacro:seg i="2" parent="l1"/>
</robot>
"""

#: A UR-style tree with the REP-103 ``base`` frame: a sibling of the chain below
#: ``base_link``, joined to it by a fixed joint (rotated by pi about z), and a gripper with two
#: finger links (two leaves).
REP103_URDF = (
    SLIDER_URDF.replace(
        '<link name="base"/>',
        '<link name="base_link"/><link name="base"/><link name="finger_a"/><link name="finger_b"/>',
    )
    .replace('<parent link="base"/>', '<parent link="base_link"/>')
    .replace(
        "</robot>",
        '<joint name="base_link-base_fixed_joint" type="fixed"><parent link="base_link"/>'
        '<child link="base"/><origin xyz="0.01 0.02 0.03" rpy="0 0 3.141592653589793"/></joint>'
        '<joint name="fa" type="fixed"><parent link="tool"/><child link="finger_a"/>'
        '<origin xyz="0 0.02 0.05"/></joint>'
        '<joint name="fb" type="prismatic"><parent link="tool"/><child link="finger_b"/>'
        '<origin xyz="0 -0.02 0.05"/><axis xyz="0 1 0"/>'
        '<limit lower="0" upper="0.04" effort="1" velocity="1"/></joint></robot>',
    )
)

#: The UR5-like arm with the real UR range: every joint revolute within ±2 pi (so every joint
#: has 2 pi twins inside its limits).
TWO_PI_URDF = _ur_like(["revolute"] * 6, [(-6.283185307179586, 6.283185307179586)] * 6)

#: The same UR5-like arm with ±pi limits: each joint's range is exactly one turn (its two
#: ends are one angle).
PI_URDF = _ur_like(["revolute"] * 6, [(-3.141592653589793, 3.141592653589793)] * 6)
