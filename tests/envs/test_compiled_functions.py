"""The compiled kernels of Table 2's functions (issue 20.2): the numpy formula's bits, row
for row, at several dimensions (numpy's pairwise summation has its cases at 8 and 128) and
batch sizes; what is not offered."""

from __future__ import annotations

import numpy as np
import pytest

import fofly
from fofly.envs import CompiledFitness

pytest.importorskip("numba")

OFFERED = ("Sphere", "Rosenbrock", "Schwefel12", "Griewank", "Rastrigin", "Schaffer")


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.int64)


@pytest.mark.parametrize("name", OFFERED)
def test_a_kernel_gives_the_formulas_bits(name):
    rng = np.random.default_rng(7)
    for dim in (2, 7, 30, 100, 200):
        for shifted in (False, True):
            problem = fofly.make(f"Shifted{name}" if shifted else name, dim=dim)
            fit = problem.compiled_fitness()
            assert isinstance(fit, CompiledFitness)
            lo, up = problem.lower, problem.upper
            for n in (1, 3, 50):
                # points across the box, some near 0 (where the sums cancel)
                X = lo + rng.random((n, dim)) * (up - lo)
                X[n // 2 :] *= 10.0 ** rng.integers(-8, 0, (n - n // 2, 1))
                out = np.full(n, np.nan)
                fit.kernel(X, out, fit.args)
                assert np.array_equal(_bits(out), _bits(problem.fitness(X))), (dim, n)
            # a row's value does not depend on its batch
            assert np.array_equal(_bits(out[:1]), _bits(problem.fitness(X[:1])))


def test_a_long_row_sums_as_numpy_does():
    # rows of more than 128 terms are summed in halves, recursively (D = 1000: 3 levels)
    problem = fofly.make("Sphere", dim=1000)
    fit = problem.compiled_fitness()
    X = np.random.default_rng(1).uniform(-100, 100, (3, 1000)) * np.array([[1.0], [1e-7], [3.0]])
    out = np.empty(3)
    fit.kernel(X, out, fit.args)
    assert np.array_equal(_bits(out), _bits(problem.fitness(X)))
    in_order = [float(sum((x * x).tolist())) for x in X]  # a plain loop: other bits
    assert not np.array_equal(out, in_order)


def test_what_is_not_offered():
    assert fofly.make("Ackley", dim=5).compiled_fitness() is None  # numpy's own exp
    assert fofly.make("Schwefel222", dim=5).compiled_fitness() is None  # ... and log
    assert fofly.make("ShiftedSphere", dim=5, rotate=True).compiled_fitness() is None  # BLAS

    class Scaled(fofly.envs.functions.Sphere):
        def fitness(self, X):
            return 2.0 * super().fitness(X)

    assert Scaled(dim=4).compiled_fitness() is None  # a subclass that changed the formula
