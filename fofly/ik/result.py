"""The result of :func:`fofly.ik.solve`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["IKResult"]


@dataclass(frozen=True)
class IKResult:
    """Solutions of K targets, up to S each (``num_solutions``).

    Attributes
    ----------
    joints:
        ``(K, S, n)``: solution ``s`` of target ``k`` in ``joints[k, s]``, inside the joint
        limits.  Slots beyond ``n_solutions[k]`` are NaN; a target with no solution holds its
        lowest-error attempt in ``joints[k, 0]`` (inside the limits too, ``success`` false).
    success:
        ``(K,)``: at least one solution within ``pos_tol`` / ``rot_tol`` and the limits.
    n_solutions:
        ``(K,)``: solutions found (``0 .. S``), pairwise at least ``min_distance`` apart.
    position_error, orientation_error:
        ``(K, S)``: errors of each slot (robot's length unit, rad); NaN where ``joints`` is.
    iterations, fk_evaluations:
        ``(K,)``: Levenberg-Marquardt iterations and FK(+Jacobian) evaluations spent on each
        target, over all its attempts (the work done: with parallel attempts a target may
        spend more than the attempts its solutions needed).
    attempts:
        ``(K,)``: attempts (starts) run for each target.
    wall_time:
        Seconds for the whole call.
    timed_out:
        True when ``time_limit`` stopped the search before every target was settled.
    """

    joints: Any
    success: np.ndarray
    n_solutions: np.ndarray
    position_error: Any
    orientation_error: Any
    iterations: np.ndarray
    fk_evaluations: np.ndarray
    attempts: np.ndarray
    wall_time: float
    timed_out: bool = False
    settings: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def num_targets(self) -> int:
        return int(self.success.shape[0])

    @property
    def best(self) -> Any:
        """``(K, n)``: the first slot of each target (its solution, or its best attempt)."""
        return self.joints[:, 0]

    def __repr__(self) -> str:
        return (
            f"IKResult(targets={self.num_targets}, solved={int(np.sum(self.success))}, "
            f"solutions={int(np.sum(self.n_solutions))}, wall_time={self.wall_time:.3g} s)"
        )
