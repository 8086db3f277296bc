"""Public kinematics: pose, the analytic geometric Jacobian, pose_error (issue 11 item 1)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers.arms import all_arms

import fofly.robots as robots
from fofly.errors import ArgumentValueError

ARMS = all_arms()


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
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-9)
    fd = _fd_jacobian(arm, q, 1e-3)  # error ~1e-10 in mm on yumi-left, ~1e-13 in m
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-9)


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


def test_pose_l1_is_the_weighted_entry_sum():
    arm = robots.make("yumi-left")
    q = arm.random_joints(np.random.default_rng(6), 5)
    T = arm.pose(arm.random_joints(np.random.default_rng(7), 5))
    w = np.ones((3, 4))
    w[:, 3] = 0.01
    expect = (np.abs(T[:, :3] - arm.pose(q)[:, :3]) * w).sum((1, 2))
    np.testing.assert_allclose(arm.pose_l1(q, T[:, :3], w), expect, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(arm.pose_l1(q[2], T[2, :3], w), arm.pose_l1(q, T[:, :3], w)[2])
