"""Seeds -> one ``numpy.random.Generator`` per independent run (never the global RNG).

Rule (documented in the README):

* a *scalar* seed (``None``, an int or a ``SeedSequence``) names an experiment and is split
  into ``runs`` streams with ``SeedSequence.spawn`` (``runs=None`` counts as one run);
* a ``Generator`` is split with ``Generator.spawn`` (used directly for a single run);
* a *list* (or tuple / 1-D integer array) gives one seed per run, each used directly:
  ``seed=[a, b]`` runs exactly the streams ``seed=[a]`` and ``seed=[b]`` run alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

SeedLike = None | int | np.integer | np.random.SeedSequence | np.random.Generator
Seed = SeedLike | Sequence[SeedLike] | np.ndarray

__all__ = ["Seed", "SeedLike", "run_generators"]


def _one(seed: SeedLike) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not (
        seed is None or isinstance(seed, (int, np.integer, np.random.SeedSequence))
    ):
        raise TypeError(
            f"seed must be None, an int, a SeedSequence, a Generator or a list of those; "
            f"got {type(seed).__name__}"
        )
    if isinstance(seed, (int, np.integer)) and seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return np.random.default_rng(seed)


def run_generators(seed: Seed, runs: int | None) -> list[np.random.Generator]:
    """One independent generator per run, following the rule in the module docstring."""
    n = 1 if runs is None else int(runs)
    if runs is not None and (isinstance(runs, bool) or n < 1 or n != runs):
        raise ValueError(f"runs must be a positive integer or None, got {runs!r}")
    if isinstance(seed, (list, tuple, np.ndarray)):
        seeds = list(np.asarray(seed).tolist()) if isinstance(seed, np.ndarray) else list(seed)
        if len(seeds) != n:
            raise ValueError(f"got {len(seeds)} seeds for {n} run(s); give one seed per run")
        return [_one(s) for s in seeds]
    if isinstance(seed, np.random.Generator):
        return [seed] if n == 1 else list(seed.spawn(n))
    _one(seed)  # type/value check
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.default_rng(child) for child in ss.spawn(n)]
