"""The built-in arms (KUKA iiwa 14, Franka Panda) against independent DH / modified-DH products."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fofly.robots as robots
from fofly.robots.franka import FRANKA_PANDA_FLANGE, FRANKA_PANDA_MDH
from fofly.robots.kuka import KUKA_IIWA14_DH
from fofly.robots.mdh import from_mdh, matrix_rpy, mdh_spec
from fofly.robots.urdf import rpy_matrix


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _tz(d):
    m = np.eye(4)
    m[2, 3] = d
    return m


def _tx(a):
    m = np.eye(4)
    m[0, 3] = a
    return m


def _standard_dh(table_deg, q):
    """Standard DH: prod Rz(q + offset) Tz(d) Tx(a) Rx(alpha), table in degrees."""
    T = np.eye(4)
    for (d, off, a, alpha, _lo, _up), qi in zip(table_deg, q, strict=True):
        T = T @ _rz(qi + math.radians(off)) @ _tz(d) @ _tx(a) @ _rx(math.radians(alpha))
    return T


def _modified_dh(table, flange, q):
    """Modified DH: prod Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q + offset) Tz(d), then the flange."""
    T = np.eye(4)
    for (a, alpha, d, off, _lo, _up), qi in zip(table, q, strict=True):
        T = T @ _rx(alpha) @ _tx(a) @ _rz(qi + off) @ _tz(d)
    a, alpha, d, theta = flange
    return T @ _rx(alpha) @ _tx(a) @ _rz(theta) @ _tz(d)


def _joints(robot, n=20, seed=1):
    return robot.random_joints(np.random.default_rng(seed), n)


def test_kuka_fk_matches_an_independent_dh_product():
    arm = robots.make("kuka-iiwa14")
    assert arm.dof == 7 and arm.length_unit == "m"
    np.testing.assert_allclose(
        arm.upper, np.radians([170, 120, 170, 120, 170, 120, 175]), rtol=0, atol=1e-15
    )
    np.testing.assert_array_equal(arm.lower, -arm.upper)
    Q = _joints(arm)
    want = np.stack([_standard_dh(KUKA_IIWA14_DH, q) for q in Q])
    np.testing.assert_allclose(arm.fk(Q), want, rtol=0, atol=1e-12)
    # stretched out, the flange is at d1 + d3 + d5 + d7 = 1.306 m on the base z axis
    np.testing.assert_allclose(arm.fk(np.zeros(7))[:3, 3], [0, 0, 1.306], atol=1e-15)


def test_franka_fk_matches_an_independent_modified_dh_product():
    arm = robots.make("franka-panda")
    assert arm.dof == 7 and arm.end_link == "flange"
    np.testing.assert_array_equal(
        arm.lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    )
    np.testing.assert_array_equal(
        arm.upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    )
    Q = _joints(arm)
    want = np.stack([_modified_dh(FRANKA_PANDA_MDH, FRANKA_PANDA_FLANGE, q) for q in Q])
    np.testing.assert_allclose(arm.fk(Q), want, rtol=0, atol=1e-12)
    # Franka's documented zero pose: flange at (0.088, 0, 0.926) m, pointing down
    np.testing.assert_allclose(
        arm.fk(np.zeros(7)),
        [[1, 0, 0, 0.088], [0, -1, 0, 0], [0, 0, -1, 0.926], [0, 0, 0, 1]],
        atol=1e-15,
    )


@pytest.mark.parametrize("name", ["kuka-iiwa14", "franka-panda"])
def test_new_arms_match_pytorch_kinematics(name):
    arm = robots.make(name)
    Q = _joints(arm, 8, seed=2)
    np.testing.assert_allclose(arm.fk(Q), arm.fk_reference(Q).numpy(), rtol=0, atol=1e-12)


def test_modified_dh_with_offsets_in_degrees_matches_the_product():
    table = [(0.1, 30.0, 0.2, 40.0, -90, 90), (0.3, -60.0, 0.05, -120.0, -45, 45)]
    tool = (0.02, 90.0, 0.1, 15.0)
    arm = from_mdh(table, tool=tool, degrees=True, end_link="tip", name="two")
    rad = [(a, math.radians(al), d, math.radians(o), 0, 0) for a, al, d, o, _, _ in table]
    trad = (0.02, math.radians(90), 0.1, math.radians(15))
    Q = _joints(arm, 10, seed=3)
    want = np.stack([_modified_dh(rad, trad, q) for q in Q])
    np.testing.assert_allclose(arm.fk(Q), want, rtol=0, atol=1e-13)
    np.testing.assert_allclose(arm.upper, np.radians([90, 45]))


@pytest.mark.parametrize(
    "rpy", [(0.3, -0.4, 2.0), (1.0, math.pi / 2, 0.7), (-0.6, -math.pi / 2, -1.1), (0, 0, 0)]
)
def test_matrix_rpy_round_trips(rpy):
    R = rpy_matrix(*rpy)
    np.testing.assert_allclose(rpy_matrix(*matrix_rpy(R)), R, rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ([(0, 0, 0, 0, -1)], "shape"),
        ([], "shape"),
        ([("x", 0, 0, 0, -1, 1)], "numeric"),
        ([(0, float("nan"), 0, 0, -1, 1)], "finite; row 0 column 'alpha'"),
        ([(0, 0, 0, 0, 1, -1)], "lower limit"),
    ],
)
def test_bad_modified_dh_tables_are_refused(table, match):
    with pytest.raises(ValueError, match=match):
        mdh_spec(table)


def test_bad_tool_row_is_refused():
    with pytest.raises(ValueError, match="tool must be 4 finite"):
        mdh_spec([(0, 0, 0, 0, -1, 1)], tool=(0, 0, 1))
