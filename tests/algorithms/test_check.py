"""check_algorithm catches each kind of broken optimiser (it is a test that can fail)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from fofly.algorithms import Algorithm
from fofly.testing import CheckProblem, check_algorithm


class Uniform(Algorithm):
    """A correct reference: uniform sampling, one iteration per tell after the first."""

    name = "uniform"
    defaults: ClassVar[dict] = {"spread": 1.0}
    _state_keys = ("_started", "_centre")

    def _init_state(self):
        self._started = False
        self._centre = (self.lower + self.upper) / 2 + np.zeros((self._R, self.dim))

    def _sample(self):
        return self._random(self.pop_size, self.dim)

    def _ask(self):
        u = self._sample()
        X = self._centre[:, None] + (u - 0.5) * (self.upper - self.lower) * self.params["spread"]
        return np.clip(X, self.lower, self.upper)

    def _tell(self, X, F):
        b = F.argmin(axis=1)
        self._centre = X[np.arange(self._R), b]
        if self._started:
            self.nit += 1
        self._started = True


def test_the_reference_passes():
    check_algorithm(Uniform)
    check_algorithm(Uniform, spread=0.5, max_iter=3, pop_size=4)


class OutOfBox(Uniform):
    def _ask(self):
        return super()._ask() + 0.5 * (self.upper - self.lower)


class GlobalRNG(Uniform):
    def _sample(self):
        return np.random.random((self._R, self.pop_size, self.dim))  # noqa: NPY002


class IgnoresSeed(Uniform):
    def _init_state(self):
        super()._init_state()
        self._g = np.random.default_rng(0)

    def _sample(self):
        return self._g.random((self._R, self.pop_size, self.dim))


class ForgetsState(Uniform):
    _state_keys = ("_started",)  # the centre is not saved


class HoldsAnObject(Uniform):
    _state_keys = ("_started", "_centre", "_helper")

    def _init_state(self):
        super()._init_state()
        self._helper = np.random.default_rng(1)


class CoupledRuns(Uniform):
    def _sample(self):
        u = self._rngs[0].random((self._R, self.pop_size, self.dim))  # run 0 feeds all
        for g in self._rngs[1:]:
            g.random()
        return u


class NeverStops(Uniform):
    def _tell(self, X, F):
        self._started = True


class NaNAsk(Uniform):
    def _ask(self):
        X = super()._ask()
        X[0, 0, 0] = np.nan
        return X


BROKEN = [
    (OutOfBox, "outside the box"),
    (NaNAsk, "non-finite candidates"),
    (GlobalRNG, "the same seed must give identical asks"),
    (IgnoresSeed, "a different seed gave the same first ask"),
    (ForgetsState, r"load_state_dict\(\) between iterations must give identical asks"),
    (HoldsAnObject, "holds a Generator, which is not plain data"),
    (CoupledRuns, r"seed=\[11, 22, 33\], runs=3 vs seed=\[11\] alone"),
    (NeverStops, "did not stop after 20000 asks"),
]


@pytest.mark.parametrize(("cls", "message"), BROKEN, ids=[c.__name__ for c, _ in BROKEN])
def test_each_broken_algorithm_is_caught(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_algorithm(cls)


def test_check_problem_has_a_lopsided_box():
    p = CheckProblem()
    assert not ((p.lower <= 0) & (p.upper >= 0)).all()  # some dimensions exclude 0
    assert p.evaluate(p.centre) == 0.0


def test_bad_argument():
    with pytest.raises(TypeError, match="registry name or an Algorithm subclass"):
        check_algorithm(42)
