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
