"""fofly: fruit-fly optimisation, faithful to the papers, fast, and easy to extend.

* problems are Gymnasium envs with a batched ``evaluate()`` (``gymnasium.make("fofly/...")``
  or :func:`make`);
* optimisers are entry-point plugins (:mod:`fofly.algorithms`), run through ask/tell or
  :func:`minimize`;
* robots for the inverse-kinematics problem are plugins too (:mod:`fofly.robots`).

Heavy parts (torch, the algorithms) are imported on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import algorithms, envs
from .envs import Problem

__version__ = "0.1.0"

__all__ = ["Problem", "__version__", "algorithms", "envs", "make", "minimize", "robots", "testing"]

_LAZY_MODULES = {"robots", "testing", "bench"}


def make(env_id: str, **kwargs: Any) -> Problem:
    """Make a fofly problem by id: ``"Sphere"``, ``"Sphere-v0"`` or ``"fofly/Sphere-v0"``.

    Returns the bare problem (``gymnasium.make(...).unwrapped``), whose ``evaluate()`` takes
    whole batches; use ``gymnasium.make`` for the wrapped Gymnasium env.
    """
    import gymnasium as gym

    if not isinstance(env_id, str):
        raise TypeError(f"env_id must be a str, got {type(env_id).__name__}")
    full = env_id if "/" in env_id else f"fofly/{env_id}"
    if not full.rsplit("-v", 1)[-1].isdigit():
        full += "-v0"
    if full not in gym.registry:
        known = ", ".join(sorted(k.split("/", 1)[1] for k in envs.problem_ids()))
        raise ValueError(f"unknown problem {env_id!r}; known: {known}")
    return gym.make(full, **kwargs).unwrapped


def __getattr__(name: str) -> Any:
    if name in _LAZY_MODULES:
        return importlib.import_module(f".{name}", __name__)
    if name == "minimize":
        from .runner import minimize

        return minimize
    raise AttributeError(f"module 'fofly' has no attribute {name!r}")
