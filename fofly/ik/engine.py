"""What an IK engine is given and what it gives back (:func:`fofly.ik.solve` picks one).

Two engines run the same algorithm (:mod:`fofly.ik.lm`, starts from :mod:`fofly.ik.sampling`,
the selection rule of :mod:`fofly.ik.selection`):

* ``"numba"`` (:mod:`fofly.ik.compiled`): one target's attempts one after another, compiled;
  numpy input, needs ``fofly[fast]``;
* ``"array"`` (:mod:`fofly.ik.array`): many targets' attempts side by side as rows of numpy
  or torch arrays (torch input runs here, on the tensor's device).

``"auto"`` is ``"numba"`` for numpy input when numba is installed, else ``"array"``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._optional import importable, require
from ..errors import ArgumentValueError, check_choice
from .sampling import Streams

__all__ = ["ENGINES", "Job", "Outcome", "have_numba", "pick_engine"]

ENGINES = ("auto", "numba", "array")


@dataclass(eq=False, slots=True)
class Job:
    """One call's work: the targets, the fixed first attempts, the settings, the streams."""

    robot: Any
    targets: np.ndarray  # (K, 4, 4), checked
    fixed: np.ndarray  # (K, F, n): x0 and the global stage's seeds, in that order
    restarts: int
    num_solutions: int
    min_distance: float
    pos_tol: float
    rot_tol: float
    max_iter: int
    streams: Streams
    deadline: float | None  # time.perf_counter() value, or None
    mask: Any = None  # a fofly.ik.mask.Mask (None: the whole pose)
    circular: Any = None  # (n,) bool: joints compared modulo 2 pi (None: none)
    timeout: float | None = None  # seconds one target may spend, or None
    cap: np.ndarray | None = None  # (K,) attempts allowed per target (<= attempts), or None
    spent: float = 0.0  # seconds each target has spent before the engine starts
    probe: int = 0  # the position probe's attempts (0: none; fofly.ik.probe)
    lattice: bool = False  # restarts from the lattice over the whole box (the probe's attempts)
    wrap: bool = False  # full-turn joints wrap with one solution too (the probe's attempts)

    def caps(self) -> np.ndarray:
        """``(K,)`` int64: the attempts each target may start."""
        if self.cap is None:
            return np.full(self.num_targets, self.attempts, np.int64)
        return np.minimum(np.asarray(self.cap, np.int64), self.attempts)

    def spent_before(self) -> np.ndarray:
        """``(K,)`` float64: each target's seconds spent before the engine (its share of a
        global stage)."""
        return np.full(self.num_targets, self.spent, np.float64)

    @property
    def num_targets(self) -> int:
        return int(self.targets.shape[0])

    @property
    def attempts(self) -> int:
        """Attempts per target: the fixed ones, then the random restarts."""
        return int(self.fixed.shape[1]) + self.restarts


@dataclass(eq=False, slots=True)
class Outcome:
    """An engine's answer, per target ``k``."""

    solutions: np.ndarray  # (K, S, n): the chosen attempts' joints in attempt order, NaN after
    count: np.ndarray  # (K,): chosen attempts
    best: np.ndarray  # (K, n): the lowest-cost attempt (NaN where none ran)
    iterations: np.ndarray  # (K,)
    fk_evaluations: np.ndarray  # (K,)
    attempts: np.ndarray  # (K,): attempts started
    timed_out: bool  # the deadline stopped the search, or a target's timeout expired
    expired: np.ndarray | None = None  # (K,) bool: the target's timeout stopped it
    given_up: np.ndarray | None = None  # (K,) bool: the position probe gave it up


def have_numba() -> bool:
    """True when numba imports (the compiled engine is available)."""
    return importable("numba")


def pick_engine(engine: Any, is_torch: bool) -> str:
    """``"numba"`` or ``"array"`` for the ``engine=`` argument (checked) and the input kind."""
    engine = check_choice("engine", engine, ENGINES)
    if engine == "auto":
        return "numba" if not is_torch and have_numba() else "array"
    if engine == "numba":
        if is_torch:
            raise ArgumentValueError(
                "engine='numba' takes numpy targets; torch targets run on engine='array'"
            )
        require("numba", "fast", "the compiled IK engine (engine='numba')")
    return engine
