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
from fofly.algorithms.base import Algorithm


class ToyAlgo(Algorithm):
    name = "toy"
    defaults: ClassVar = {"shrink": 0.9}
    _state_keys = ("_scale", "_first")
    min_pop_size = 2

    def _check_params(self, params):
        if not 0 < params["shrink"] <= 1:
            raise ValueError(f"shrink must be in (0, 1], got {params['shrink']!r}")

    def _init_state(self):
        self._scale = 1.0
        self._first = True

    def _ask(self):
        n, d = self.pop_size, self.dim
        U = self._draw(lambda g: g.uniform(size=(n, d)))
        if self._first:
            return self.lower + U * (self.upper - self.lower)
        X = self._best_x[:, None, :] + self._scale * (U - 0.5) * (self.upper - self.lower)
        return np.clip(X, self.lower, self.upper)

    def _tell(self, X, F):
        if self._first:
            self._first = False
        else:
            self.nit += 1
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
