"""HMFOA's real-time iteration (steps 2-5, every fly of every run) as one numba kernel.

:meth:`fofly.algorithms.hmfoa.HMFOA.fused_iteration` draws the iteration's uniforms in numpy
exactly as the ask/tell path does, then runs this kernel: fly after fly, the fly's factors
derived from its uniforms as ``HMFOA._derive`` derives them (eq. 15's branch, the
``A``/``C``/``W`` factors of eqs. 16-17 and the table positions of ``r1``, ``r2`` and the
base vector), the candidate of every run written out entry by entry in the numpy path's
order (``((Pb_r1 - Pb_r2) w + Pb_base a) (+ c)``, eq. 21's steps one at a time with numpy's
``maximum``/``minimum`` semantics), the problem's compiled fitness of the R rows, then eqs.
19-20.  No contraction into fused multiply-adds (numba's default), so the bits are the
ask/tell path's (tested).  ``None`` without numba.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._jit import call, njit_or_none

__all__ = ["kernel"]


def _iteration(  # pragma: no cover - compiled
    pb, pbf, g, fg, tab, u, w, n3, n5, lo, up, width, rule21, fit, fit_args, Xi, Fi, X, F,
):  # fmt: skip
    m, R = pb.shape[1], pb.shape[0]
    D = lo.shape[0]
    A = np.empty((R, D))
    C = np.empty((R, D))
    W = np.empty(R)
    for i in range(m):
        # HMFOA._derive for fly i: eq. 15's branch and the factors of eqs. 16-17
        any_restart = False
        for j in range(R):
            exploit = u[j, i, 0] < 1.0 - w
            contract = exploit and u[j, i, 1] >= 0.5
            restart = (not exploit) and u[j, i, 2] >= 0.5
            any_restart = any_restart or restart
            W[j] = 0.0 if restart else w
            for d in range(D):
                A[j, d] = 1.0
                C[j, d] = 0.0
                if contract:
                    A[j, d] = u[j, i, 5 + (d if n3 else 0)]
                if restart:
                    A[j, d] = 0.0
                    C[j, d] = lo[d] + u[j, i, 5 + (d if n5 else 0)] * width[d]
        for j in range(R):
            gj = g[j]
            base = m - 1 if u[j, i, 0] < 1.0 - w else m  # Pb_g (eq. 16) or Pb_i (eq. 17)
            K = m - 1 if gj == i else m - 2  # the allowed indices: all but i and g
            pa = min(int(u[j, i, 3] * K), K - 1)  # HMFOA._pair
            pb2 = min(int(u[j, i, 4] * (K - 1)), K - 2)
            if pb2 >= pa:
                pb2 += 1
            r1 = tab[i, gj, pa]
            r2 = tab[i, gj, pb2]
            rb = tab[i, gj, base]
            wj = W[j]
            for d in range(D):
                x = (pb[j, r1, d] - pb[j, r2, d]) * wj
                x = x + pb[j, rb, d] * A[j, d]
                if any_restart:
                    x = x + C[j, d]
                if not (x >= lo[d] and x <= up[d]):
                    t = x if x >= lo[d] else lo[d]  # np.maximum, then np.minimum
                    t = t if t <= up[d] else up[d]
                    if rule21:
                        dev = x - t
                        dev = dev if dev <= width[d] else width[d]
                        dev = -dev
                        dev = dev if dev <= width[d] else width[d]
                        dev = dev * u[j, i, 5 + D + d]
                        t = t + dev
                        t = t if t >= lo[d] else lo[d]
                        t = t if t <= up[d] else up[d]
                    x = t
                Xi[j, d] = x
        fit(Xi, Fi, fit_args)
        for j in range(R):
            f = Fi[j]
            F[i, j] = f
            for d in range(D):
                X[i, j, d] = Xi[j, d]
            if f <= fg[j]:  # eq. 19
                g[j] = i
                fg[j] = f
            if f <= pbf[j, i]:  # eq. 20
                pbf[j, i] = f
                for d in range(D):
                    pb[j, i, d] = Xi[j, d]


_cache: list[Any] = []
#: argument types -> the iteration compiled for them (its entry point)
_entries: dict[tuple[Any, ...], Any] = {}
#: where the problem's kernel, its arguments and the kernel's two arrays are in the call
_FIT, _FIT_ARGS, _XI, _FI = 13, 14, 15, 16


def kernel() -> Any:
    """The compiled iteration (built on first use), or ``None`` without numba."""
    if not _cache:
        _cache.append(njit_or_none(_iteration, nogil=True))
    return _cache[0]


def entry(args: tuple[Any, ...]) -> Any:
    """The compiled iteration for the call ``args`` (:func:`_iteration`'s), to call with
    them: the problem's kernel goes in as a first-class function of its signature
    (``kernel(X (n, D) C float64, out (n,) float64, args)``), so one compiled iteration
    serves every kernel of that signature and numba's cache finds it in the next process;
    a kernel passed as itself would be part of the cache key, compiled again in every
    process (about 1.5 s) and never found on disk.  A kernel numba cannot take that way
    (not a numba dispatcher) is passed as itself."""
    from numba import typeof, types
    from numba.core.errors import NumbaError

    run = kernel()
    fit = args[_FIT]
    tys = [typeof(a) for a in args]
    sig = types.void(tys[_XI], tys[_FI], tys[_FIT_ARGS])
    tys[_FIT] = types.FunctionType(sig)
    key = tuple(tys)
    try:
        fit.compile(sig)  # the problem's kernel, for that signature (at once when it is)
        found = _entries.get(key)
        if found is None:
            call(run.compile, key)
            found = _entries[key] = run.overloads[key].entry_point
    except (AttributeError, NumbaError):  # not a dispatcher, or not of that signature
        return run
    return found
