"""A third-party optimiser for fofly: uniform random search, written on the public contract.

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
    ``pop_size * (max_iter + 1)`` evaluations, the same budget as FOA's.  The base class
    keeps the best-so-far, counts the iterations (every tell after the first is one) and
    saves the generators, so there is no state of its own to declare.
    """

    name: ClassVar[str] = "random-search"
    display_name: ClassVar[str] = "Random search"
    description: ClassVar[str] = "Uniform random sampling of the box (a sanity baseline)"
    paper: ClassVar[str | None] = None
    default_pop_size: ClassVar[int] = 50
    defaults: ClassVar[dict[str, Any]] = {}

    def propose(self) -> np.ndarray:  # (runs, pop_size, dim), inside the box
        u = self.random(self.pop_size, self.dim)  # one generator call per run
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def observe(self, X: np.ndarray, F: np.ndarray) -> None:
        pass  # nothing to learn; returning None counts one iteration per tell
