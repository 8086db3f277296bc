"""ToyAlgo: a small ask/tell algorithm for the bench tests (importable by worker processes).

``ToyAlgo`` is a shrinking random search: the initialisation samples the box, then every
iteration samples ``pop_size`` points around the best-so-far in a box that shrinks by
``shrink`` per iteration.  Every random number comes from the run's own generator, so
batched runs equal single runs.  Register it with :func:`register` (tests do this through
the ``toy`` fixture; subprocesses call it before ``fofly.cli.main``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import ClassVar

import numpy as np

import fofly
from fofly.algorithms.base import Algorithm, StateField


class ToyAlgo(Algorithm):
    name = "toy"
    display_name = "Toy"
    description = "A shrinking random search for the tests"
    defaults: ClassVar = {"shrink": 0.9}
    state_fields = (StateField.scalar("_scale", "float"),)
    min_pop_size = 2

    def check_params(self, params):
        if not 0 < params["shrink"] <= 1:
            raise ValueError(f"shrink must be in (0, 1], got {params['shrink']!r}")

    def setup(self):
        self._scale = 1.0

    def propose(self):
        n, d = self.pop_size, self.dim
        U = self.draw(lambda g: g.uniform(size=(n, d)))
        if not self.initialized:
            return self.lower + U * (self.upper - self.lower)
        X = self.run_best_x[:, None, :] + self._scale * (U - 0.5) * (self.upper - self.lower)
        return np.clip(X, self.lower, self.upper)

    def observe(self, X, F):
        if self.initialized:
            self._scale *= self.params["shrink"]


def register() -> None:
    fofly.algorithms.register("toy", ToyAlgo, replace=True)


@contextmanager
def registered() -> Iterator[str]:
    """``toy`` registered in this process for the duration of the block."""
    register()
    try:
        yield "toy"
    finally:
        fofly.algorithms.unregister("toy")
