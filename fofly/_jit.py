"""numba for fofly's kernels, best-effort: cached where numba's cache works, else compiled in
memory with one warning; absent numba is the caller's numpy path.

* :func:`jit` is ``numba.njit(cache=True, ...)`` that falls back to no cache when the
  function cannot be cached (a read-only install: "no locator available");
* :func:`call` makes a kernel's call and, if numba's cache fails it (a damaged index, a full
  disk), turns the cache off for every kernel (:func:`uncached`) and calls again;
* :func:`njit_or_none` is :func:`jit` for an optional kernel: ``None`` without numba.
"""

from __future__ import annotations

import pickle
import warnings
from collections.abc import Callable
from typing import Any

from ._optional import importable

__all__ = ["CACHE_ERRORS", "call", "jit", "njit_or_none", "uncached"]

#: the errors a damaged or unwritable numba cache raises when a kernel is first called
CACHE_ERRORS = (OSError, EOFError, pickle.UnpicklingError)

_KERNELS: list[Any] = []
_warned: list[bool] = [False]


def _warn(reason: object) -> None:
    if not _warned[0]:
        _warned[0] = True
        warnings.warn(
            f"fofly's compiled kernels cannot use numba's cache ({reason}); they compile in "
            "memory for this process instead",
            RuntimeWarning,
            stacklevel=3,
        )


def jit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, **options)``, caching where it can (numba must import).

    A function whose cache cannot be located (a read-only install with no writable cache
    folder) is compiled without one, with a warning; :func:`uncached` turns the cache of
    every such kernel off after a damaged or unwritable cache failed a call.
    """
    from numba import njit

    def wrap(fn: Callable[..., Any]) -> Any:
        try:
            kernel = njit(cache=True, **options)(fn)
        except RuntimeError as exc:  # "cannot cache function ...: no locator available"
            _warn(exc)
            kernel = njit(cache=False, **options)(fn)
        _KERNELS.append(kernel)
        return kernel

    return wrap


def uncached(reason: object) -> None:
    """Turn numba's cache off for every kernel made by :func:`jit` (they recompile in memory
    on their next call), with one warning naming ``reason``."""
    from numba.core.caching import NullCache

    _warn(reason)
    for kernel in _KERNELS:
        kernel._cache = NullCache()
        kernel._cache_hits.clear()
        kernel._cache_misses.clear()


def call(kernel: Any, *args: Any) -> Any:
    """``kernel(*args)``; if numba's cache fails the call (a damaged index, a full disk), the
    cache is turned off (:func:`uncached`) and the call made again."""
    try:
        return kernel(*args)
    except CACHE_ERRORS as exc:
        uncached(exc)
        return kernel(*args)


def njit_or_none(fn: Callable[..., Any], **options: Any) -> Any:
    """:func:`jit` of ``fn`` for an optional kernel, or ``None`` when numba does not import
    (the caller keeps its numpy path)."""
    if not importable("numba"):
        return None
    return jit(**options)(fn)
