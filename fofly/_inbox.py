"""One pass over a batch of candidates: are they all finite and inside the box?

:func:`all_inside` is the check :meth:`fofly.envs.Problem.evaluate` runs on every numpy
batch.  Once numba is loaded in the process (by a compiled algorithm, problem or the IK
engine; ``pip install 'fofly[fast]'``) it is one compiled loop that stops at the first
point out (about 1 µs for a 50-row ask, where the two numpy comparisons cost 4); before
that, without numba, or for input that is not a C-contiguous float64 array, it is the two
numpy comparisons.  The check never imports numba itself: the import (about a second)
would cost more than the check saves in a process that has no other use for numba (a
bench worker running a pure-numpy algorithm, a short script).  Both give the same answer:
``lower <= x <= upper`` for every entry, which NaN fails.  The kernel is compiled once per
process on first use (one signature: a 2-D float64 array and two 1-D ones) and cached
beside this module where numba can write.
"""

from __future__ import annotations

import pickle
import sys
from typing import Any

import numpy as np

from ._jit import njit_or_none

__all__ = ["all_inside"]

_CACHE_ERRORS = (OSError, EOFError, pickle.UnpicklingError)
_kernel: list[Any] = []  # [the compiled kernel] once built; [None] when numba is not used


def _inside_rows(Y, lo, up):  # pragma: no cover - compiled
    n, d = Y.shape
    for i in range(n):
        for j in range(d):
            v = Y[i, j]
            if not (v >= lo[j] and v <= up[j]):  # NaN fails both
                return False
    return True


def _build() -> Any:
    return njit_or_none(_inside_rows, nogil=True)


def _numba_loaded() -> bool:
    """Whether numba is imported in this process already (the check does not import it)."""
    return "numba" in sys.modules


def all_inside(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """True when every entry of ``X`` (float64, ``(..., dim)``) is in ``[lower, upper]``.

    NaN and ``±inf`` (outside any finite box) give False.  ``lower`` and ``upper`` are
    C-contiguous float64 arrays of shape ``(dim,)``.
    """
    if not _kernel and _numba_loaded():
        _kernel.append(_build())
    kernel = _kernel[0] if _kernel else None
    if kernel is not None and X.flags.c_contiguous and X.dtype == np.float64 and X.size:
        Y = X.reshape(-1, lower.shape[0])
        try:
            return bool(kernel(Y, lower, upper))
        except _CACHE_ERRORS:  # a damaged or unwritable cache: the numpy check from now on
            _kernel[0] = None
    return bool((X >= lower).all()) and bool((X <= upper).all())
