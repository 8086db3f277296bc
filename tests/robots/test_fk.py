"""The fast FK kernel: against a closed-form DH written here (eqs. 1-2) and pytorch-kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

import fofly.robots as robots
from fofly.paper import YUMI_LEFT_DH
from fofly.robots._fk import CHUNK


def _dh_closed_form(q: np.ndarray) -> np.ndarray:
    """Eq. 1 entry by entry and eq. 2's product, for the YuMi table (theta = q + offset)."""
    T = np.broadcast_to(np.eye(4), (*q.shape[:-1], 4, 4)).copy()
    for i, (d, off, a, alpha, _lo, _up) in enumerate(YUMI_LEFT_DH):
        th = q[..., i] + math.radians(off)
        al = math.radians(alpha)
        ct, st, ca, sa = np.cos(th), np.sin(th), math.cos(al), math.sin(al)
        A = np.zeros((*q.shape[:-1], 4, 4))
        A[..., 0, 0], A[..., 0, 1], A[..., 0, 2], A[..., 0, 3] = ct, -ca * st, sa * st, a * ct
        A[..., 1, 0], A[..., 1, 1], A[..., 1, 2], A[..., 1, 3] = st, ca * ct, -sa * ct, a * st
        A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = sa, ca, d
        A[..., 3, 3] = 1.0
        T = T @ A
    return T


@pytest.fixture(scope="module")
def arm():
    return robots.make("yumi-left")


def test_fk_matches_closed_form_dh_to_1e_9_mm(arm):
    rng = np.random.default_rng(0)
    q = arm.random_joints(rng, 3000)
    wide = rng.uniform(-8.0, 8.0, (500, 7))  # FK itself is defined beyond the limits too
    for qq in (q, wide):
        ref = _dh_closed_form(qq)
        got = arm.fk(qq)
        np.testing.assert_allclose(got[..., :3, 3], ref[..., :3, 3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[..., :3, :3], ref[..., :3, :3], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(got[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], (len(qq), 4)))
    ref_pk = arm.fk_reference(q).numpy()
    np.testing.assert_allclose(ref_pk[..., :3, 3], _dh_closed_form(q)[..., :3, 3], atol=1e-9)


@pytest.mark.parametrize("layout", ["first", "last"])
@pytest.mark.parametrize("lib", ["numpy", "torch"])
def test_both_layouts_match_pytorch_kinematics_to_1e_12(arm, layout, lib):
    q = arm.random_joints(np.random.default_rng(1), 2000)
    ref = arm.fk_reference(q).numpy()[..., :3, :]
    x = torch.from_numpy(q) if lib == "torch" else q
    got = arm._kernel.pose34(x, layout=layout)
    assert isinstance(got, torch.Tensor) == (lib == "torch")
    got = got.numpy() if lib == "torch" else got
    assert got.dtype == np.float64 and got.shape == (2000, 3, 4)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_chunks_and_layouts_agree_across_batch_sizes(arm):
    q = arm.random_joints(np.random.default_rng(2), 2 * CHUNK + 3)
    big = arm.fk(q)  # compiled (numba), or the chunked batch-first numpy layout
    small = np.concatenate([arm.fk(q[i : i + 100]) for i in range(0, len(q), 100)])
    one = np.stack([arm.fk(qi) for qi in q[:20]])
    last = arm._kernel.pose34(torch.from_numpy(q), layout="last").numpy()
    np.testing.assert_allclose(big, small, rtol=0, atol=1e-12)
    np.testing.assert_allclose(one, small[:20], rtol=0, atol=1e-12)
    np.testing.assert_allclose(last, big[:, :3], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"layout must be one of \('compiled', 'first', 'last'\)"):
        arm._kernel.pose34(q, layout="middle")


def test_fk_keeps_batch_shape_and_library(arm):
    q = arm.random_joints(np.random.default_rng(3), (2, 3, 4))
    M = arm.fk(q)
    assert M.shape == (2, 3, 4, 4, 4)
    Mt = arm.fk(torch.from_numpy(q))
    assert isinstance(Mt, torch.Tensor) and Mt.dtype == torch.float64
    np.testing.assert_allclose(Mt.numpy(), M, rtol=0, atol=1e-12)
    np.testing.assert_allclose(arm.fk(q.tolist()), M, rtol=0, atol=1e-12)
    assert arm.fk(np.zeros(7)).shape == (4, 4)
    np.testing.assert_allclose(
        arm.fk_reference(q).numpy(), M, rtol=0, atol=1e-12
    )  # the reference keeps shapes too


def test_fk_on_cuda_or_a_clear_error(arm):
    q = arm.random_joints(np.random.default_rng(4), 64)
    if torch.cuda.is_available():
        got = arm.fk(torch.from_numpy(q).cuda())
        assert got.device.type == "cuda"
        np.testing.assert_allclose(got.cpu().numpy(), arm.fk(q), rtol=0, atol=1e-12)
    else:
        with pytest.raises(ValueError, match="needs CPU input"):
            arm._kernel.pose34(torch.from_numpy(q).to("meta"), layout="first")


def test_yumi_ik_fitness_rows_are_bit_identical_in_any_batch():
    import fofly

    problem = fofly.make("YuMiIK")
    X = problem.robot.random_joints(np.random.default_rng(5), 1000)
    ref = problem.evaluate(X)
    for b in (1, 3, 7, 1000):
        got = np.concatenate(
            [np.atleast_1d(problem.evaluate(X[s : s + b])) for s in range(0, 21, b)]
        )
        np.testing.assert_array_equal(got, ref[: got.size])
    np.testing.assert_array_equal(problem.evaluate(X[9]), ref[9])
    Xt = torch.from_numpy(X[:7])
    np.testing.assert_array_equal(problem.evaluate(Xt).numpy(), ref[:7])  # CPU torch: numpy path


def test_hmfoa_batched_runs_equal_the_same_seeds_alone():
    import fofly

    problem = fofly.make("YuMiIK")
    seeds = [11, 12, 13, 14, 15, 16]
    batched = fofly.minimize(problem, "hmfoa", runs=6, pop_size=10, max_iter=15, seed=seeds)
    for r, s in enumerate(seeds):
        alone = fofly.minimize(problem, "hmfoa", runs=1, pop_size=10, max_iter=15, seed=[s])
        np.testing.assert_array_equal(np.ravel(alone.fun), np.ravel(batched.fun)[r : r + 1])
        np.testing.assert_array_equal(np.ravel(alone.x), np.ravel(batched.x[r]))


def _constants_read_from(chain) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The kernel's constants as read off a pytorch-kinematics chain (every frame's link
    offset @ joint origin, folded between movable joints, and their unit axes)."""
    consts, axes, cur = [], [], np.eye(4)
    for name in chain.get_frame_names(exclude_fixed=False):
        fr = chain.find_frame(name)
        offsets = [np.eye(4) if t is None else t.get_matrix()[0].numpy() for t in (
            fr.link.offset, fr.joint.offset)]  # fmt: skip
        cur = cur @ offsets[0] @ offsets[1]
        if fr.joint.joint_type != "fixed":
            consts.append(cur)
            axes.append(fr.joint.axis.numpy())
            cur = np.eye(4)
    consts.append(cur)
    return consts, axes


@pytest.mark.parametrize(
    "urdf", [None, "PRISMATIC_URDF", "SLIDER_URDF", "CONTINUOUS_URDF", "TWO_PI_URDF"]
)
def test_the_kernel_built_from_the_model_holds_the_chains_numbers_bit_for_bit(urdf):
    from helpers import arms as helper_arms

    from fofly.robots._fk import _motion_basis

    if urdf is None:
        arms = [robots.make(name) for name in sorted(robots.available())]
    else:
        text = getattr(helper_arms, urdf)
        arms = [robots.from_urdf(text)]  # the single leaf
    for arm in arms:
        consts, axes = _constants_read_from(arm.chain)
        f = arm.factors
        np.testing.assert_array_equal(f.base, consts[0][:3])
        np.testing.assert_array_equal(f.axes, np.array(axes))
        for i, k in enumerate(axes):
            left = consts[0] if i == 0 else np.eye(4)
            G = _motion_basis("prismatic" if f.prismatic[i] else "revolute", k)
            np.testing.assert_array_equal(f.bases[i], (left @ G @ consts[i + 1])[:, :3])


def test_unit_axes_divide_by_torch_s_norm():
    from fofly.robots.chain import JointSpec

    rng = np.random.default_rng(6)
    for _ in range(500):
        v = rng.standard_normal(3) * 10.0 ** rng.uniform(-3, 3)
        mine = JointSpec("j", "revolute", "a", "b", axis=tuple(v)).unit_axis()
        t = torch.tensor(v, dtype=torch.float64)
        np.testing.assert_array_max_ulp(mine, (t / t.norm()).numpy(), maxulp=1)
