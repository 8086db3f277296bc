"""A third-party optimiser for fofly: uniform random search.

fofly finds it through the entry point declared in this package's ``pyproject.toml``::

    [project.entry-points."fofly.algorithms"]
    random-search = "fofly_example_plugin.algorithm:RandomSearch"
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from fofly.algorithms import Algorithm


class RandomSearch(Algorithm):
    """Sample ``pop_size`` points uniformly in the box per iteration; keep the best.

    The first sample is the initialisation (iteration 0), so a run costs
    ``pop_size * (max_iter + 1)`` evaluations, the same budget as FOA's.
    """

    name: ClassVar[str] = "random-search"
    defaults: ClassVar[dict[str, Any]] = {}
    _state_keys = ("_started",)

    def _init_state(self) -> None:
        self._started = False

    def _ask(self) -> np.ndarray:
        u = self._random(self.pop_size, self.dim)  # one generator call per run
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def _tell(self, X: np.ndarray, F: np.ndarray) -> None:
        if self._started:
            self.nit += 1
        self._started = True
