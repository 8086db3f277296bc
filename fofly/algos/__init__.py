"""Optimisers: one module per algorithm, plus the scipy DE baseline.

Import the classes from their modules (``fofly.algos.hmfoa.HMFOA``) or, better, build them
by name through the registry: ``fofly.algorithms.make("hmfoa", env, ...)``.
"""

from .base import Algorithm, resolve_bounds

__all__ = ["Algorithm", "resolve_bounds"]
