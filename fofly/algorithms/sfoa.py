"""SFOA: Babalik, Iscan, Babaoglu, Gunduz, Soft Comput. 22(22) (2018) 7587-7603.  [RECON]

docs/spec.md §6.  Only the abstract was available: "two sign parameters are added into the original
FOA to consider not only the positive side of the search space, but also the whole".

[RECON] "quadrant signs" (low-to-medium confidence): FOA exactly as :mod:`fofly.algorithms.foa`,
except the smell judgement value

    ``S_ij = sgn(X_ij) * sgn(Y_ij) / Dist_ij``,  with ``sgn(0) := +1``,

so the sign lives in the swarm state (X_axis, Y_axis) and is inherited by the next
generation (the same device as ``iffoa.m``; sign memory is what matches the paper's
f3/f1 ratio, docs/spec.md §6).  The init zone ``[0, 10]`` (FOA's) makes every S positive at the
start; ``zone=(-5, 5)`` is the option the spec names.

[INTERP] The step half-width ``h`` (default 1, FOA's step) is exposed: the paper's SFOA
magnitudes need about ``h = 3.5`` (docs/spec.md §6, §10.5).

Evaluations: ``m (T + 1)``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ._swarm import _FUSED_SMELLS, SwarmFOA, _dist

__all__ = ["SFOA"]


class SFOA(SwarmFOA):
    """SFOA with quadrant signs, reconstructed (docs/spec.md §6); ``bound``, ``zone``, ``h``."""

    name: ClassVar[str] = "sfoa"
    display_name: ClassVar[str] = "SFOA"
    description: ClassVar[str] = "FOA with sign parameters: quadrant signs on S (reconstructed)"
    paper: ClassVar[str | None] = (
        "A. Babalik, H. Iscan, I. Babaoglu, M. Gunduz, An improvement in fruit fly optimization "
        "algorithm by using sign parameters, Soft Comput. 22(22) (2018) 7587-7603"
    )
    defaults: ClassVar[dict[str, Any]] = {"bound": "clip", "zone": (0.0, 10.0), "h": 1.0}

    def _smell(self, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        S = np.divide(1.0, _dist(X, Y))
        S[(X < 0) != (Y < 0)] *= -1.0  # sgn(X) sgn(Y) / Dist, with sgn(0) = +1
        return S


_FUSED_SMELLS[SFOA._smell] = True  # the compiled generation's signed smell
