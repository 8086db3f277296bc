"""Public kinematics: pose, the analytic geometric Jacobian, pose_error (issue 11 item 1)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import fofly.robots as robots
from fofly.errors import ArgumentValueError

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


def _arms():
    arms = [robots.make(name) for name in sorted(robots.available())]
    arms.append(robots.from_urdf(PRISMATIC_URDF, "tool", name="slider"))
    return arms


ARMS = _arms()


def _fd_jacobian(arm, q, h):
    """Five-point central differences of the pose: linear rows from p, angular from dR R^T."""
    R = arm.pose(q)[..., :3, :3]
    J = np.zeros((*q.shape[:-1], 6, arm.dof))
    for i in range(arm.dof):
        e = np.zeros(arm.dof)
        e[i] = h
        P = [arm.pose(q + c * e) for c in (-2, -1, 1, 2)]
        dM = (P[0] - 8 * P[1] + 8 * P[2] - P[3]) / (12 * h)
        J[..., :3, i] = dM[..., :3, 3]
        W = dM[..., :3, :3] @ np.swapaxes(R, -1, -2)  # [w]x
        J[..., 3, i], J[..., 4, i], J[..., 5, i] = W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]
    return J


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.name)
def test_jacobian_matches_pytorch_kinematics_and_finite_differences(arm):
    q = arm.random_joints(np.random.default_rng(0), 64)
    J = arm.jacobian(q)
    assert J.shape == (64, 6, arm.dof) and J.dtype == np.float64
    ref = arm.chain.jacobian(torch.from_numpy(q)).numpy()
    scale = max(1.0, float(np.abs(arm.pose(q)[..., :3, 3]).max()))  # the length unit's size
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-9 * scale)
    fd = _fd_jacobian(arm, q, 1e-3)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.name)
def test_pose_equals_reference_and_torch_keeps_library(arm):
    q = arm.random_joints(np.random.default_rng(1), (2, 5))
    M = arm.pose(q)
    assert M.shape == (2, 5, 4, 4) and M.dtype == np.float64
    scale = max(1.0, float(np.abs(M[..., :3, 3]).max()))
    np.testing.assert_allclose(M, arm.fk_reference(q).numpy(), rtol=0, atol=1e-12 * scale)
    J = arm.jacobian(q)
    assert J.shape == (2, 5, 6, arm.dof)
    Jt = arm.jacobian(torch.from_numpy(q))
    assert (
        isinstance(Jt, torch.Tensor)
        and Jt.dtype == torch.float64
        and Jt.device == torch.device("cpu")
    )
    np.testing.assert_allclose(Jt.numpy(), J, rtol=0, atol=1e-12 * scale)
    Mt = arm.pose(torch.from_numpy(q))
    assert isinstance(Mt, torch.Tensor)
    assert arm.jacobian(q[0, 0]).shape == (6, arm.dof)


def test_rows_are_bit_identical_in_any_batch():
    arm = robots.make("yumi-left")
    q = arm.random_joints(np.random.default_rng(2), 1000)
    M, J = arm.pose(q), arm.jacobian(q)
    for b in (1, 3, 7):
        for s in range(0, 21, b):
            np.testing.assert_array_equal(arm.pose(q[s : s + b]), M[s : s + b])
            np.testing.assert_array_equal(arm.jacobian(q[s : s + b]), J[s : s + b])
    np.testing.assert_array_equal(arm.pose(q[5]), M[5])


def test_pose_error_is_distance_and_angle():
    arm = robots.make("yumi-left")
    q = arm.random_joints(np.random.default_rng(3), 10)
    T = arm.pose(q)
    pos, ang = arm.pose_error(q, T)
    assert np.all(pos < 1e-9) and np.all(ang < 1e-9)
    shifted = T.copy()
    shifted[:, :3, 3] += [3.0, 0.0, 4.0]  # 5 mm away
    np.testing.assert_allclose(arm.pose_error(q, shifted)[0], 5.0, atol=1e-9)
    c, s = np.cos(0.3), np.sin(0.3)
    turned = T @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    np.testing.assert_allclose(arm.pose_error(q, turned)[1], 0.3, atol=1e-12)
    pt, at = arm.pose_error(torch.from_numpy(q), turned)
    np.testing.assert_allclose(pt.numpy(), 0.0, atol=1e-9)
    assert isinstance(at, torch.Tensor)
    np.testing.assert_allclose(at.numpy(), 0.3, atol=1e-12)
    bad = T[0].copy()
    bad[0, 0] = 2.0
    with pytest.raises(ArgumentValueError, match="target is not a rigid transform"):
        arm.pose_error(q[0], bad)


def test_fk_reference_does_not_move_the_chain():
    arm = robots.make("yumi-left")
    before = arm.chain
    dev = before.device
    arm.fk_reference(np.zeros(7))
    assert arm.chain is before and str(arm.chain.device) == str(dev)
    meta = arm._chain_on("meta")  # a copy on another device; the robot's chain stays put
    assert meta is not arm.chain and str(arm.chain.device) == str(dev)
