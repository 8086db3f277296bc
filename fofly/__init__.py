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

from . import algorithms, envs, errors
from .envs import Problem, make
from .errors import FoflyError, UnknownNameError

__version__ = "0.2.0"

__all__ = [
    "FoflyError",
    "Problem",
    "UnknownNameError",
    "__version__",
    "algorithms",
    "envs",
    "errors",
    "make",
    "minimize",
    "plot",
    "plotting",
    "robots",
    "testing",
]

_LAZY_MODULES = {"robots", "testing", "bench", "plotting"}


def __getattr__(name: str) -> Any:
    if name in _LAZY_MODULES:
        return importlib.import_module(f".{name}", __name__)
    if name == "minimize":
        from .runner import minimize

        return minimize
    if name == "plot":  # fofly.plot(res): a Figure of a result's convergence
        from .plotting import plot

        return plot
    raise AttributeError(f"module 'fofly' has no attribute {name!r}")
