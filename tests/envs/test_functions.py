"""The 8 Table 2 functions: optima, hand-computed values, batch and library invariance."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import fofly
from fofly.envs.functions import FUNCTIONS

NAMES = list(FUNCTIONS)

# Table 2 of the paper: search space half-width and optimum location (copied, not imported).
TABLE2 = {
    "Sphere": (100.0, 0.0),
    "Rosenbrock": (30.0, 1.0),
    "Schwefel12": (100.0, 0.0),
    "Schwefel222": (10.0, 0.0),
    "Griewank": (600.0, 0.0),
    "Rastrigin": (5.12, 0.0),
    "Ackley": (100.0, 0.0),
    "Schaffer": (100.0, 0.0),
}


def _schaffer_g(x: float, y: float) -> float:
    r2 = x * x + y * y
    return 0.5 + (math.sin(math.sqrt(r2)) ** 2 - 0.5) / (1 + 0.001 * r2) ** 2


# (function, point, value derived by hand; the derivation is in the comment)
HAND = [
    ("Sphere", [1.0, 2.0], 5.0),  # 1 + 4
    ("Sphere", [3.0, -4.0, 0.0], 25.0),  # 9 + 16
    ("Rosenbrock", [0.0, 0.0], 1.0),  # 100 (0 - 0)^2 + (1 - 0)^2
    ("Rosenbrock", [1.0, 2.0], 100.0),  # 100 (2 - 1)^2 + 0
    ("Rosenbrock", [2.0, 3.0, 4.0], 2605.0),  # [100 (3-4)^2 + 1] + [100 (4-9)^2 + 4]
    ("Schwefel12", [1.0, 2.0, 3.0], 46.0),  # prefix sums 1, 3, 6 -> 1 + 9 + 36
    ("Schwefel12", [1.0, -1.0], 1.0),  # prefix sums 1, 0
    ("Schwefel222", [1.0, -2.0, 3.0], 12.0),  # (1 + 2 + 3) + 1 * 2 * 3
    ("Schwefel222", [0.5, -4.0], 6.5),  # 4.5 + 2
    # cos(pi / sqrt 1) = -1, cos(0) = 1: pi^2 / 4000 - (-1) + 1
    ("Griewank", [math.pi, 0.0], math.pi**2 / 4000 + 2.0),
    # x2 = pi sqrt(2) / 2 gives cos(x2 / sqrt 2) = cos(pi / 2) = 0 -> x2^2 / 4000 + 1
    ("Griewank", [0.0, math.pi * math.sqrt(2) / 2], (math.pi**2 / 2) / 4000 + 1.0),
    ("Rastrigin", [1.0, 1.0, 1.0], 3.0),  # integers: cos(2 pi k) = 1 -> sum x^2
    ("Rastrigin", [1.0, 0.5], 21.25),  # 1 + (0.25 - 10 cos(pi) + 10)
    # sqrt(mean x^2) = 1 and mean cos(2 pi) = 1: -20 e^-0.2 - e + 20 + e
    ("Ackley", [1.0, 1.0], 20.0 - 20.0 * math.exp(-0.2)),
    ("Ackley", [-1.0, 1.0, 1.0, -1.0], 20.0 - 20.0 * math.exp(-0.2)),
    ("Schaffer", [3.0, 4.0], 2 * _schaffer_g(3.0, 4.0)),  # pairs (3,4) and (4,3)
    ("Schaffer", [1.0, 0.0, 2.0], _schaffer_g(1, 0) + _schaffer_g(0, 2) + _schaffer_g(2, 1)),
]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [2, 7, 30])
def test_optimum_value_at_minimiser(name, dim):
    p = fofly.make(name, dim=dim)
    b, at = TABLE2[name]
    assert p.dim == dim
    np.testing.assert_array_equal(p.lower, np.full(dim, -b))
    np.testing.assert_array_equal(p.upper, np.full(dim, b))
    np.testing.assert_array_equal(p.x_opt, np.full(dim, at))
    assert p.optimum == 0.0
    f = float(p.evaluate(np.full(dim, at)))
    if name == "Ackley":
        # -20 - e + 20 + e rounds to a few ulp of e, not 0 (the paper prints 8.9e-16)
        assert abs(f) <= 4 * np.finfo(float).eps
    else:
        assert f == 0.0


def test_default_dim_is_the_papers_30():
    assert fofly.make("Sphere").dim == 30


@pytest.mark.parametrize(("name", "x", "expected"), HAND)
def test_hand_computed_values(name, x, expected):
    p = fofly.make(name, dim=len(x))
    assert float(p.evaluate(np.array(x))) == pytest.approx(expected, rel=1e-14, abs=1e-14)
    assert float(p.evaluate(torch.tensor(x, dtype=torch.float64))) == pytest.approx(
        expected, rel=1e-14, abs=1e-14
    )


@pytest.mark.parametrize("name", NAMES)
def test_batch_shape_invariance_and_torch_equals_numpy(name):
    p = fofly.make(name, dim=30)
    rng = np.random.default_rng(1)
    X = rng.uniform(p.lower, p.upper, size=(4, 5, 30))
    F = p.evaluate(X)
    assert F.shape == (4, 5) and F.dtype == np.float64
    rows = np.array([[p.evaluate(X[a, b]) for b in range(5)] for a in range(4)])
    np.testing.assert_array_equal(F, rows)
    np.testing.assert_array_equal(F.reshape(-1), p.evaluate(X.reshape(20, 30)))
    Ft = p.evaluate(torch.from_numpy(X))
    assert isinstance(Ft, torch.Tensor) and Ft.dtype == torch.float64 and Ft.shape == (4, 5)
    # torch and numpy use different libm kernels for cos/exp/sin: equal to rounding
    np.testing.assert_allclose(Ft.numpy(), F, rtol=1e-13, atol=1e-13)


@settings(max_examples=25, deadline=None)
@given(
    name=st.sampled_from(NAMES),
    shape=st.lists(st.integers(1, 3), min_size=0, max_size=3),
    dim=st.integers(2, 9),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_leading_shape(name, shape, dim, seed):
    p = fofly.make(name, dim=dim)
    X = np.random.default_rng(seed).uniform(p.lower, p.upper, size=(*shape, dim))
    F = p.evaluate(X)
    assert F.shape == tuple(shape)
    flat = X.reshape(-1, dim)
    expected = np.array([p.evaluate(x) for x in flat]).reshape(shape)
    np.testing.assert_array_equal(F, expected)


def test_float32_and_integer_input_is_evaluated_in_float64():
    p = fofly.make("Sphere", dim=3)
    x32 = np.array([0.1, 0.2, 0.3], dtype=np.float32)
    assert p.evaluate(x32) == pytest.approx(float(np.sum(x32.astype(np.float64) ** 2)), rel=1e-15)
    assert p.evaluate(np.array([1, 2, 3])) == 14.0
    assert p.evaluate(torch.tensor([1, 2, 3])).item() == 14.0


class TestShifted:
    @pytest.mark.parametrize("name", NAMES)
    def test_optimum_moves_to_the_stored_shift(self, name):
        p = fofly.make(f"Shifted{name}", dim=10, shift_seed=3)
        b, at = TABLE2[name]
        assert np.all(np.abs(p.shift) <= 0.2 * b)
        assert np.any(np.abs(p.shift) > 0.01 * b)  # really off the origin
        np.testing.assert_allclose(p.x_opt, p.shift + at)
        f = float(p.evaluate(p.x_opt))
        assert abs(f) <= 1e-12
        if name != "Rosenbrock":
            assert float(p.evaluate(np.zeros(10))) > 1e-6  # the origin is no longer optimal

    def test_shift_is_drawn_from_the_seed(self):
        a = fofly.make("ShiftedSphere", dim=5, shift_seed=7)
        b = fofly.make("ShiftedSphere", dim=5, shift_seed=7)
        c = fofly.make("ShiftedSphere", dim=5, shift_seed=8)
        np.testing.assert_array_equal(a.shift, b.shift)
        assert not np.array_equal(a.shift, c.shift)
        # o_j ~ U(0.2 L, 0.2 U) from SeedSequence(seed)
        expected = np.random.default_rng(np.random.SeedSequence(7)).uniform(-20, 20, 5)
        np.testing.assert_array_equal(a.shift, expected)

    def test_value_is_the_function_of_the_shifted_point(self):
        p = fofly.make("ShiftedRastrigin", dim=4, shift=[0.5, -1.0, 0.0, 2.0])
        base = fofly.make("Rastrigin", dim=4)
        x = np.array([1.0, 1.0, 1.0, 1.0])
        assert p.evaluate(x) == base.evaluate(x - np.array([0.5, -1.0, 0.0, 2.0]))

    def test_rotation(self):
        p = fofly.make("ShiftedSphere", dim=6, shift_seed=1, rotate=True)
        R = p.rotation
        np.testing.assert_allclose(R @ R.T, np.eye(6), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        x = np.random.default_rng(0).uniform(-50, 50, 6)
        assert p.evaluate(x) == pytest.approx(np.sum((R @ (x - p.shift)) ** 2), rel=1e-12)
        # a rotated sphere is still the sphere: equal to the unrotated shifted value
        q = fofly.make("ShiftedSphere", dim=6, shift_seed=1)
        assert p.evaluate(x) == pytest.approx(q.evaluate(x), rel=1e-12)
        r = fofly.make("ShiftedRastrigin", dim=6, shift_seed=1, rotate=True)
        assert abs(r.evaluate(r.x_opt)) < 1e-12
        t = r.evaluate(torch.from_numpy(np.tile(x / 20, (3, 1))))
        np.testing.assert_allclose(t.numpy(), r.evaluate(np.tile(x / 20, (3, 1))), rtol=1e-13)

    def test_bad_shift(self):
        with pytest.raises(ValueError, match=r"shift must be a finite array of shape \(4,\)"):
            fofly.make("ShiftedSphere", dim=4, shift=[1.0, 2.0])
        with pytest.raises(ValueError, match="finite"):
            fofly.make("ShiftedSphere", dim=2, shift=[np.nan, 0.0])
