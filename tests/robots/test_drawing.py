"""Drawing an arm: the frames it draws, the pixels it gives, bad input, matplotlib missing."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import torch

import fofly.robots as robots
from fofly.errors import MissingDependencyError
from fofly.robots.drawing import draw_arm, figure_rgb, link_frames


@pytest.fixture(scope="module")
def panda():
    return robots.make("franka-panda")


def test_link_frames_end_in_the_end_pose_and_start_at_the_root(panda):
    Q = panda.random_joints(np.random.default_rng(0), (3, 2))
    F = link_frames(panda, Q)
    assert F.shape == (3, 2, 9, 4, 4) and F.dtype == np.float64
    np.testing.assert_allclose(F[..., -1, :, :], panda.fk(Q), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(F[..., 0, :, :], np.broadcast_to(np.eye(4), (3, 2, 4, 4)))
    # link 1 sits d1 = 0.333 m above the base (Franka's table), whatever q
    np.testing.assert_allclose(F[..., 2, 2, 3], 0.333, atol=1e-15)
    np.testing.assert_allclose(link_frames(panda, torch.from_numpy(Q[0, 0])), F[0, 0])
    assert str(panda.chain.device) == "cpu"  # the chain is used where it is


def test_draw_arm_gives_pixels_that_follow_q(panda):
    q = (panda.lower + panda.upper) / 2
    a = figure_rgb(draw_arm(panda, q, target=panda.fk(q), size=(2, 2), dpi=50))
    assert a.shape == (100, 100, 3) and a.dtype == np.uint8
    b = figure_rgb(draw_arm(panda, q + 0.5, target=panda.fk(q), size=(2, 2), dpi=50))
    assert b.shape == a.shape and int(np.abs(a.astype(int) - b).sum()) > 1000


def test_several_solutions_with_nan_padding_and_labels(panda):
    Q = np.stack([panda.lower * 0.5 + panda.upper * 0.5, np.full(7, np.nan), panda.upper * 0.9])
    fig = draw_arm(panda, Q, labels=["one", "pad", "three"], size=(2, 2), dpi=50)
    ax = fig.axes[0]
    drawn = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    assert drawn == ["one", "three"]
    assert ax.get_xlabel() == "x (m)"


def test_draw_into_a_given_3d_axes(panda):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    assert draw_arm(panda, np.zeros(7), ax=ax) is fig and len(ax.get_lines()) > 0
    with pytest.raises(ValueError, match="3-D axes"):
        draw_arm(panda, np.zeros(7), ax=Figure().add_subplot())


@pytest.mark.parametrize(
    ("q", "kwargs", "match"),
    [
        (np.zeros(6), {}, r"q must have shape \(7,\) or \(S, 7\)"),
        (np.zeros((2, 2, 7)), {}, r"q must have shape"),
        (np.zeros(7), {"target": 2 * np.eye(4)}, "not a rigid transform"),
        (np.zeros((2, 7)), {"labels": ["a"]}, "one entry per row"),
    ],
)
def test_bad_drawing_input(panda, q, kwargs, match):
    with pytest.raises(ValueError, match=match):
        draw_arm(panda, q, **kwargs)


def test_missing_matplotlib_names_the_extra(panda, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'fofly\[plot\]'"):
        draw_arm(panda, np.zeros(7))
