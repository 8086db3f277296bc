"""Table 2's functions (and their shifted forms) as one numba kernel with numpy's bits.

:meth:`fofly.envs.functions.BenchmarkFunction.compiled_fitness` offers :func:`fitness` as a
:class:`~fofly.envs.CompiledFitness`: ``args`` is ``(code, shift, shifted)``, ``code`` the
function's index in :data:`CODES`, ``shift`` the offset ``o`` (subtracted when
``shifted``).  Row after row, the kernel computes what the numpy formula computes, in the
same order:

* every elementwise step as numpy takes it (``x ** 2`` is ``x * x``, numpy's square; the
  constants folded as Python folds them, ``2.0 * math.pi * X`` is ``(2 pi) * x``);
* ``np.sum`` over the last axis as numpy sums a contiguous row, pairwise
  (:func:`_pairwise`: fewer than 8 terms in order; up to 128 in 8 interleaved partial sums
  combined ``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))``, then the remainder in
  order; longer rows as two halves, the first a multiple of 8), starting from 0;
* ``np.prod`` and ``np.cumsum`` in order; ``cos``, ``sin`` and ``sqrt`` from the C library,
  as numba calls them (numpy's float64 ``cos``/``sin`` give the same bits here; this is
  checked on the machine itself before a kernel is offered, :func:`offered`).

Not offered (left on the numpy path): Schwefel 2.22 and Ackley, whose ``log``/``exp`` numpy
computes with its own SIMD routines (AVX-512), whose bits libm's do not match; the rotated
forms, whose rotation is a BLAS product that sums in an order of its own, which depends on
the batch.  No contraction into fused multiply-adds (numba's default).  Imported only when
numba imports (:mod:`fofly.envs.functions` asks first); compiled on first use, cached beside
this module.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._jit import call, jit

__all__ = ["CODES", "fitness", "offered"]

#: the function names with a kernel, by code (``args[0]``)
CODES = ("Sphere", "Rosenbrock", "Schwefel12", "Griewank", "Rastrigin", "Schaffer")

_TWO_PI = 2.0 * math.pi  # folded as Python folds ``2.0 * math.pi * X``


@jit(nogil=True)
def _block(t, lo, n):  # pragma: no cover - compiled
    """numpy's pairwise sum of ``t[lo : lo + n]`` for ``n <= 128`` (one leaf)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += t[i]
        return res
    r0, r1, r2, r3 = t[lo], t[lo + 1], t[lo + 2], t[lo + 3]
    r4, r5, r6, r7 = t[lo + 4], t[lo + 5], t[lo + 6], t[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        k = lo + i
        r0 += t[k]
        r1 += t[k + 1]
        r2 += t[k + 2]
        r3 += t[k + 3]
        r4 += t[k + 4]
        r5 += t[k + 5]
        r6 += t[k + 6]
        r7 += t[k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += t[lo + i]
        i += 1
    return res


@jit(nogil=True)
def _pairwise(t, lo, n):  # pragma: no cover - compiled
    """numpy's pairwise sum of ``t[lo : lo + n]`` (``pairwise_sum_DOUBLE``): a row longer
    than 128 is the sum of two halves, the first a multiple of 8 long.  The recursion is
    walked with an explicit stack (numba cannot cache a recursive function)."""
    if n <= 128:
        return _block(t, lo, n)
    slo = np.empty(64, np.int64)  # each frame: start, length, phase, its left half's sum
    sn = np.empty(64, np.int64)
    sph = np.empty(64, np.int64)  # 0: fresh, 1: the left half is being summed, 2: the right
    sval = np.empty(64)
    top = 0
    slo[0], sn[0], sph[0] = lo, n, 0
    while True:
        m = sn[top]
        if m > 128:  # a fresh inner frame: sum its left half first
            h = m // 2
            h -= h % 8
            sph[top] = 1
            slo[top + 1], sn[top + 1], sph[top + 1] = slo[top], h, 0
            top += 1
            continue
        res = _block(t, slo[top], m)
        top -= 1
        while top >= 0:  # hand the sum up
            if sph[top] == 1:  # the left half is done: the right half next
                sval[top] = res
                sph[top] = 2
                h = sn[top] // 2
                h -= h % 8
                slo[top + 1], sn[top + 1], sph[top + 1] = slo[top] + h, sn[top] - h, 0
                top += 1
                break
            res = sval[top] + res  # both halves done
            top -= 1
        if top < 0:
            return res


@jit(nogil=True)
def _sum(t, n):  # pragma: no cover - compiled
    """``np.sum`` of a contiguous row of ``n`` terms: the identity 0, plus the pairwise sum."""
    return 0.0 + _pairwise(t, 0, n)


@jit(nogil=True)
def _row(code, z, t, sq):  # pragma: no cover - compiled
    """The function ``code`` of one (shifted) point ``z``; ``t`` is scratch, ``sq`` holds
    ``sqrt(1), ..., sqrt(D)`` (Griewank's)."""
    D = z.shape[0]
    if code == 0:  # Sphere: sum(X * X)
        for d in range(D):
            t[d] = z[d] * z[d]
        return _sum(t, D)
    if code == 1:  # Rosenbrock: sum(100 (b - a a)^2 + (1 - a)^2)
        for d in range(D - 1):
            a = z[d]
            u = z[d + 1] - a * a
            v = 1.0 - a
            t[d] = 100.0 * (u * u) + v * v
        return _sum(t, D - 1)
    if code == 2:  # Schwefel 1.2: sum(cumsum(X)^2)
        c = z[0]
        t[0] = c * c
        for d in range(1, D):
            c = c + z[d]
            t[d] = c * c
        return _sum(t, D)
    if code == 3:  # Griewank: sum(X X) / 4000 - prod(cos(X / sqrt(i))) + 1
        for d in range(D):
            t[d] = z[d] * z[d]
        s = _sum(t, D) / 4000.0
        p = 1.0
        for d in range(D):
            p = p * math.cos(z[d] / sq[d])
        return s - p + 1.0
    if code == 4:  # Rastrigin: sum(X X - 10 cos(2 pi X) + 10)
        for d in range(D):
            x = z[d]
            t[d] = (x * x - 10.0 * math.cos(_TWO_PI * x)) + 10.0
        return _sum(t, D)
    # code 5, Schaffer: sum(0.5 + (sin^2(sqrt(r2)) - 0.5) / (1 + 0.001 r2)^2), cyclic pairs
    for d in range(D):
        x = z[d]
        y = z[d + 1] if d + 1 < D else z[0]
        r2 = x * x + y * y
        s = math.sin(math.sqrt(r2))
        q = 1.0 + 0.001 * r2
        t[d] = 0.5 + (s * s - 0.5) / (q * q)
    return _sum(t, D)


@jit(nogil=True)
def fitness(X, out, args):  # pragma: no cover - compiled
    """The :class:`~fofly.envs.CompiledFitness` kernel: ``args = (code, shift, shifted)``."""
    code, o, shifted = args
    n, D = X.shape
    z = np.empty(D)
    t = np.empty(D)
    sq = np.empty(D)
    for d in range(D):
        sq[d] = math.sqrt(d + 1.0)
    for b in range(n):
        for d in range(D):
            z[d] = X[b, d] - o[d] if shifted else X[b, d]
        out[b] = _row(code, z, t, sq)


_checked: dict[tuple[int, int], bool] = {}


def offered(code: int, formula: Any, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether the kernel gives ``formula``'s bits for function ``code`` on this machine: a
    check, once per process and shape, on 64 fixed points of the box (with zeros and the
    bounds among them) at the problem's dimension, before the kernel is offered."""
    D = lower.shape[0]
    key = (code, D)
    if key not in _checked:
        rng = np.random.default_rng(20)
        X = lower + rng.random((64, D)) * (upper - lower)
        X[0], X[1], X[2] = 0.0, lower, upper
        X[3] *= 1e-9
        with np.errstate(all="ignore"):
            ref = formula(X, np)
        out = np.empty(64)
        call(fitness, X, out, (code, np.zeros(D), False))
        _checked[key] = bool(np.array_equal(out.view(np.int64), ref.view(np.int64)))
    return _checked[key]
