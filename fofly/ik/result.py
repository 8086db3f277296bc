"""The result of :func:`fofly.ik.solve`."""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._io import atomic_write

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
        With a ``mask`` they count what it counts (:mod:`fofly.ik.mask`).
    iterations, fk_evaluations:
        ``(K,)``: Levenberg-Marquardt iterations and FK(+Jacobian) evaluations spent on each
        target, over all its attempts (the work done: with parallel attempts a target may
        spend more than the attempts its solutions needed).
    attempts:
        ``(K,)``: attempts (starts) run for each target.
    wall_time:
        Seconds for the whole call.
    timed_out:
        True when ``time_limit`` stopped the search before every target was settled, or a
        target's ``timeout`` stopped it.
    settings:
        The solver's settings (tolerances, budgets, seed entropy, the engine that ran).
    robot, length_unit, joint_names:
        The robot's name, its length unit and its joint names (for :meth:`to_csv` and
        :meth:`to_json`).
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
    robot: str = ""
    length_unit: str = ""
    joint_names: tuple[str, ...] = ()

    @classmethod
    def _from_fields(cls, fields: dict[str, Any]) -> IKResult:
        """An IKResult of every field in ``fields`` without the frozen dataclass' per-field
        ``object.__setattr__`` (the one-target path of :func:`fofly.ik.solve`: a tenth of
        the time); the same object as ``IKResult(**fields)``."""
        obj = object.__new__(cls)
        obj.__dict__.update(fields)
        return obj

    @property
    def num_targets(self) -> int:
        return int(self.success.shape[0])

    @property
    def best(self) -> Any:
        """``(K, n)``: the first slot of each target (its solution, or its best attempt)."""
        return self.joints[:, 0]

    def _numpy(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(joints (K, S, n), position and orientation errors (K, S), success (K,)), numpy."""
        out = []
        for x in (self.joints, self.position_error, self.orientation_error):
            if hasattr(x, "detach"):
                x = x.detach().cpu().numpy()
            out.append(np.asarray(x, dtype=np.float64))
        return out[0], out[1], out[2], np.asarray(self.success, dtype=bool).reshape(-1)

    def _names(self, n: int) -> list[str]:
        names = list(self.joint_names)
        return names if len(names) == n else [f"q{i}" for i in range(n)]

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write one row per solution to a CSV file: ``target, solution``, one column per joint
        (named by :attr:`joint_names`), ``position_error, orientation_error, success`` (0/1).

        Numbers are plain decimal text that reads back to the same float64.  A target without
        a solution has its best attempt as solution 0 (``success`` 0).  The file is written
        whole or not at all (:func:`fofly._io.atomic_write`: an old file survives a full disk,
        which raises :class:`~fofly.errors.OutputFileError`).
        """
        Q, pos, ang, success = self._numpy()
        with atomic_write(path) as fh:
            w = csv.writer(fh)
            w.writerow(["target", "solution", *self._names(Q.shape[-1]),
                        "position_error", "orientation_error", "success"])  # fmt: skip
            for k in range(Q.shape[0]):
                for s in range(Q.shape[1]):
                    if np.all(np.isfinite(Q[k, s])):
                        w.writerow(
                            [k, s, *(repr(float(v)) for v in Q[k, s]), repr(float(pos[k, s])),
                             repr(float(ang[k, s])), int(success[k])]
                        )  # fmt: skip

    def to_json(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        targets: Any = None,
        settings: dict[str, Any] | None = None,
    ) -> str:
        """The result as JSON text (written to ``path`` too when given).

        Keys: ``robot``, ``length_unit``, ``joint_names``, ``settings`` (``settings`` if given,
        else :attr:`settings`), ``targets`` (when given, ``(K, 4, 4)``), and per target the
        lists ``joints`` (its solutions, or its best attempt), ``position_error``,
        ``orientation_error``, plus ``success`` and ``n_solutions``.  The file is written whole
        or not at all, as by :meth:`to_csv`.
        """
        Q, pos, ang, success = self._numpy()
        filled = np.all(np.isfinite(Q), axis=-1)
        doc: dict[str, Any] = {
            "robot": self.robot,
            "length_unit": self.length_unit,
            "joint_names": self._names(Q.shape[-1]),
            "settings": _plain(self.settings if settings is None else settings),
        }
        if targets is not None:
            T = np.asarray(targets, dtype=np.float64)
            doc["targets"] = T.reshape(-1, 4, 4).tolist()
        doc["joints"] = [Q[k, filled[k]].tolist() for k in range(Q.shape[0])]
        doc["position_error"] = [pos[k, filled[k]].tolist() for k in range(Q.shape[0])]
        doc["orientation_error"] = [ang[k, filled[k]].tolist() for k in range(Q.shape[0])]
        doc["success"] = success.tolist()
        doc["n_solutions"] = [int(v) for v in np.asarray(self.n_solutions).reshape(-1)]
        text = json.dumps(doc, indent=1) + "\n"
        if path is not None:
            with atomic_write(path) as fh:
                fh.write(text)
        return text

    def __repr__(self) -> str:
        return (
            f"IKResult(targets={self.num_targets}, solved={int(np.sum(self.success))}, "
            f"solutions={int(np.sum(self.n_solutions))}, wall_time={self.wall_time:.3g} s)"
        )


def _plain(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays as plain Python numbers and lists (for JSON)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
