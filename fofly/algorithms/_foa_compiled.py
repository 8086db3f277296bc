"""The FOA family's generation (FOA, SFOA, IFOA, LGMS-FOA, AE-LGMS-FOA) as numba kernels.

The algorithms' :meth:`~fofly.algorithms.Algorithm.fused_iteration` draw the generation's
uniforms in numpy exactly as their ``propose`` does (one generator call per run), then run
these kernels: every fly's candidate written out entry by entry in the numpy path's order
(the bound repair with numpy's ``maximum``/``minimum`` semantics), the problem's compiled
fitness of all of them in one call (a row's value does not depend on its batch), then the
vision step (the first minimum, strict improvement).  No contraction into fused
multiply-adds (numba's default), so the bits are the ask/tell path's (tested).

The fitness is called between the kernels, not from inside them (one call for the whole
generation), so these are compiled once and cached beside this module whatever the
problem's kernel.  Imported only
when numba imports.

* :func:`swarm_flies`, :func:`swarm_vision` -- FOA, SFOA and IFOA:
  ``S = (sgn) 1 / max(sqrt(X^2 + Y^2), tiny)`` around the swarm location
  ``(X_axis, Y_axis)``, steps ``(2 u - 1) h_i``;
* :func:`flies`, :func:`vision` -- LGMS-FOA's flies ``X_axis + omega (L + (U - L) u)``;
* :func:`elite_mean`, :func:`averaged_vision` -- AE-LGMS-FOA's ``X_Av`` (the mean of the
  elite, by stable ranks) and its choice between the best fly and ``X_Av``.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit

__all__ = [
    "averaged_vision",
    "elite_mean",
    "flies",
    "swarm_flies",
    "swarm_vision",
    "vision",
]

_TINY = float(np.finfo(np.float64).tiny)


@jit(nogil=True)
def _bound(x, lo, up, width, rule21, rand):  # pragma: no cover - compiled
    """One component through ``clip`` or eq. 21 (:mod:`._bounds`), as numpy computes it."""
    if x >= lo and x <= up:
        return x
    t = x if x >= lo else lo  # np.maximum, then np.minimum
    t = t if t <= up else up
    if rule21:
        dev = x - t
        dev = dev if dev <= width else width
        dev = -dev
        dev = dev if dev <= width else width
        dev = dev * rand
        t = t + dev
        t = t if t >= lo else lo
        t = t if t <= up else up
    return t


@jit(nogil=True)
def _first_min(F):  # pragma: no cover - compiled
    """``np.argmin`` of a row: the first minimiser."""
    b = 0
    fb = F[0]
    for i in range(1, F.shape[0]):
        if F[i] < fb:
            b = i
            fb = F[i]
    return b


@jit(nogil=True)
def swarm_flies(  # pragma: no cover - compiled
    xa, ya, u, widths, ns, signs, rule21, lo, up, width, XI, YI, X,
):  # fmt: skip
    """The flies of FOA / SFOA (``signs``) / IFOA: ``u`` (R, 2 m ns [+ m D]) holds the
    generation's uniforms; the fly coordinates go to ``XI``, ``YI`` and the bounded smell
    vectors to ``X``, all (R, m, D)."""
    R, m, D = X.shape
    nb = m * ns
    for r in range(R):
        for i in range(m):
            w = widths[i]
            for d in range(D):
                k = i * ns + (d if ns > 1 else 0)
                x = xa[r, d] + (u[r, k] * 2.0 - 1.0) * w
                y = ya[r, d] + (u[r, nb + k] * 2.0 - 1.0) * w
                XI[r, i, d] = x
                YI[r, i, d] = y
                dist = x * x
                dist = dist + y * y
                dist = np.sqrt(dist)
                dist = dist if dist >= _TINY else _TINY  # np.maximum
                s = 1.0 / dist
                if signs and (x < 0) != (y < 0):
                    s = s * -1.0
                rand = u[r, 2 * nb + i * D + d] if rule21 else 0.0
                X[r, i, d] = _bound(s, lo[d], up[d], width[d], rule21, rand)


@jit(nogil=True)
def swarm_vision(fstar, F, XI, YI, xa, ya):  # pragma: no cover - compiled
    """Vision: each run's swarm moves to its best fly when that improves strictly on f*."""
    R, D = F.shape[0], XI.shape[2]
    for r in range(R):
        b = _first_min(F[r])
        if F[r, b] < fstar[r]:
            fstar[r] = F[r, b]
            for d in range(D):
                xa[r, d] = XI[r, b, d]
                ya[r, d] = YI[r, b, d]


@jit(nogil=True)
def flies(xa, u, omega, rule21, lo, up, width, X):  # pragma: no cover - compiled
    """LGMS-FOA's flies ``bound(((u (U - L)) + L) omega + X_axis)`` into ``X`` (R, k, D)."""
    R, k, D = X.shape
    for r in range(R):
        for i in range(k):
            for d in range(D):
                x = u[r, i * D + d] * width[d]
                x = x + lo[d]
                x = x * omega
                x = x + xa[r, d]
                rand = u[r, k * D + i * D + d] if rule21 else 0.0
                X[r, i, d] = _bound(x, lo[d], up[d], width[d], rule21, rand)


@jit(nogil=True)
def vision(fstar, F, X, xa):  # pragma: no cover - compiled
    """Vision: each run's incumbent moves to its best fly when that improves strictly."""
    R, D = F.shape[0], X.shape[2]
    for r in range(R):
        b = _first_min(F[r])
        if F[r, b] < fstar[r]:
            fstar[r] = F[r, b]
            for d in range(D):
                xa[r, d] = X[r, b, d]


@jit(nogil=True)
def elite_mean(F, X, elite, lo, up, Xa, best):  # pragma: no cover - compiled
    """AE-LGMS-FOA's ``X_Av`` into ``Xa`` (R, D): the clipped mean of the ``elite`` best flies
    by numpy's stable ranks (``np.mean`` over them: 0, plus the rows in rank order, over
    their number); each run's best fly into ``best``."""
    R, D = X.shape[0], X.shape[2]
    for r in range(R):
        order = np.argsort(F[r], kind="mergesort")
        best[r] = order[0]
        for d in range(D):
            s = 0.0
            for j in range(elite):
                s = s + X[r, order[j], d]
            s = s / elite
            s = s if s >= lo[d] else lo[d]
            Xa[r, d] = s if s <= up[d] else up[d]


@jit(nogil=True)
def averaged_vision(fstar, F, X, best, Fa, Xa, xa):  # pragma: no cover - compiled
    """The generation's candidate (the best fly if ``F_best <= F_Av``, else ``X_Av``)
    replaces the incumbent when it improves strictly on f*."""
    R, D = F.shape[0], X.shape[2]
    for r in range(R):
        b = best[r]
        fly = F[r, b] <= Fa[r]
        fc = F[r, b] if fly else Fa[r]
        if fc < fstar[r]:
            fstar[r] = fc
            for d in range(D):
                xa[r, d] = X[r, b, d] if fly else Xa[r, d]
