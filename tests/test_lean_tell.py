"""minimize's lean tell (issue 20.3) and the problems' one-pass box check."""

from __future__ import annotations

import numpy as np
import pytest

import fofly
from fofly._inbox import all_inside
from fofly.algorithms.base import Algorithm
from fofly.runner import _teller


def _public_loop(problem, name, **kw):
    algo = fofly.algorithms.make(name, problem, **kw)
    while not algo.stop:
        X = algo.ask()
        algo.tell(X, problem.evaluate(X))
    algo.close()
    return algo


@pytest.mark.parametrize("name", ["hmfoa", "foa", "scipy-de"])
def test_minimize_lean_tell_gives_the_public_tells_bits(name):
    problem = fofly.make("Rastrigin", dim=5)
    kw = dict(pop_size=8, max_iter=12, seed=[1, 2, 3], runs=3)
    res = fofly.minimize(problem, name, **kw)
    algo = _public_loop(problem, name, **kw)
    assert np.array_equal(res.x, algo.best_x) and np.array_equal(res.fun, algo.best_f)
    assert np.array_equal(res.nfev, algo.nfev)


def test_the_lean_tell_still_checks_the_fitness():
    problem = fofly.make("Sphere", dim=3)
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=5, max_iter=3, seed=0, runs=2)
    tell = _teller(algo)
    X = algo.ask()
    F = problem.evaluate(X)
    with pytest.raises(ValueError, match="F must have shape"):
        tell(X, F[:, :2])
    bad = F.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        tell(X, bad)
    with pytest.raises(ValueError, match="real numbers"):
        tell(X, F.astype(complex))
    assert algo.pending is not None  # refused tells leave the ask pending
    tell(X, F)
    assert algo.pending is None and algo.nfev.tolist() == [5, 5]


def test_a_class_that_overrides_tell_is_told_through_it():
    calls = []

    class Counting(fofly.algorithms.get("foa")):
        def tell(self, X, F):
            calls.append(np.shape(X))
            super().tell(X, F)

    algo = Counting(fofly.make("Sphere", dim=2), pop_size=4, max_iter=2, seed=0)
    assert _teller(algo) == algo.tell
    fofly.minimize(fofly.make("Sphere", dim=2), algo)
    assert len(calls) == 3  # the initialisation + 2 iterations
    plain = fofly.algorithms.make("foa", fofly.make("Sphere", dim=2), pop_size=4)
    assert _teller(plain) != plain.tell
    assert type(plain).tell is Algorithm.tell


def test_a_buggy_algorithm_asking_outside_the_box_is_caught():
    class Outside(fofly.algorithms.get("foa")):
        def propose(self):
            X = super().propose()
            X[..., 0] = self.upper[0] + 1.0
            return X

    problem = fofly.make("Sphere", dim=3)
    with pytest.raises(ValueError, match="outside the box"):
        fofly.minimize(problem, Outside, pop_size=4, max_iter=2, seed=0)


@pytest.mark.parametrize("shape", [(1, 3), (7, 3), (2, 5, 3), (0, 3)])
def test_all_inside_agrees_with_numpy(shape):
    pytest.importorskip("numba")  # loaded: the compiled loop runs (the check never imports it)
    rng = np.random.default_rng(0)
    lo, up = np.array([-1.0, 0.0, 2.0]), np.array([1.0, 0.5, 3.0])
    X = lo + rng.random(shape) * (up - lo)
    assert all_inside(X, lo, up)
    n = int(np.prod(shape[:-1]))
    for value, j in [(np.nan, 1), (np.inf, 0), (-np.inf, 2), (1.0 + 1e-12, 0), (-1e-300, 1)]:
        for k in {0, max(n - 1, 0)} if n else ():
            Y = X.reshape(-1, 3).copy()
            Y[k, j] = value
            Y = Y.reshape(shape)
            expect = bool((Y >= lo).all()) and bool((Y <= up).all())
            assert all_inside(Y, lo, up) is expect is False
            assert all_inside(np.asfortranarray(Y), lo, up) is False  # the numpy path
    edges = np.stack([lo, up])
    assert all_inside(edges, lo, up)  # the bounds themselves are inside


def test_the_box_check_does_not_load_numba_itself(monkeypatch):
    """Before numba is loaded the check is numpy's (no kernel is built); it gives the same
    answers, and builds the kernel once numba is loaded."""
    from fofly import _inbox

    monkeypatch.setattr(_inbox, "_kernel", [])
    monkeypatch.setattr(_inbox, "_numba_loaded", lambda: False)
    lo, up = np.array([0.0, -1.0]), np.array([1.0, 1.0])
    assert all_inside(np.array([[0.5, 0.0]]), lo, up)
    assert not all_inside(np.array([[0.5, np.nan]]), lo, up)
    assert not all_inside(np.array([[1.5, 0.0]]), lo, up)
    assert _inbox._kernel == []  # nothing built, nothing cached
    pytest.importorskip("numba")
    monkeypatch.setattr(_inbox, "_numba_loaded", lambda: True)
    assert not all_inside(np.array([[0.5, 2.0]]), lo, up)
    assert len(_inbox._kernel) == 1 and _inbox._kernel[0] is not None
