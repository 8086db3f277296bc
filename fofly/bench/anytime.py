"""Anytime performance of runs: evaluations per curve point, ECDF of targets reached, ERT.

* **Evaluations** (:func:`curve_evaluations`): a results record stores its best-so-far
  curve per iteration (``nit + 1`` points: after initialisation, then after every
  iteration) and the run's total ``nfev``, not the evaluations at each point.  Point ``i``
  is placed at ``(i + 1) * nfev // (nit + 1)`` evaluations: exact when the initialisation
  and every iteration cost the same number of evaluations (a population's worth, as for
  every built-in algorithm), an interpolation otherwise.
* **Targets** (:func:`log_targets`): precision targets ``Δf`` log-spaced from ``1e2`` down
  to ``1e-8`` (51 of them, 5 per decade, as cocopp draws its ECDFs); a run reaches target
  ``Δf`` at the first point where ``best-so-far - f* <= Δf`` (``f*`` = the record's
  ``optimum``, 0 when unknown).
* **ECDF** (:func:`ecdf`): the share of (run, target) pairs reached within a budget of
  evaluations, pooled over the runs (and problems) given: a step function of the budget
  rising from 0 to at most 1.
* **ERT** (:func:`ert`): the expected running time to reach ``Δf``, the evaluations of
  every run until it reached the target (its whole ``nfev`` when it never did) summed and
  divided by the number of runs that reached it (``inf`` when none did).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .results import RunRecord

__all__ = [
    "DEFAULT_ERT_TARGETS",
    "ERT",
    "curve_evaluations",
    "ecdf",
    "ert",
    "erts",
    "first_hits",
    "hitting_evaluations",
    "log_targets",
]

#: The fixed precision targets of the ERT table (cocopp's table targets, and 1e-8).
DEFAULT_ERT_TARGETS = (1e1, 1e-1, 1e-3, 1e-5, 1e-8)


def log_targets(high: float = 1e2, low: float = 1e-8, count: int = 51) -> np.ndarray:
    """``count`` precision targets log-spaced from ``high`` down to ``low`` (both kept)."""
    if not (0 < low < high) or count < 2:
        raise ValueError(f"need 0 < low < high and count >= 2, got {low}, {high}, {count}")
    return np.logspace(np.log10(high), np.log10(low), count)


def curve_evaluations(record: RunRecord) -> np.ndarray:
    """The evaluations at each point of ``record.curve`` (int64, non-decreasing, the last
    one ``nfev``); see the module note for how they are computed."""
    n = len(record.curve)
    return (np.arange(1, n + 1, dtype=np.int64) * int(record.nfev)) // n


def first_hits(
    curve: npt.ArrayLike, optimum: float | None, nfev: int, targets: npt.ArrayLike
) -> np.ndarray:
    """The evaluations at which one run's ``curve`` (``nfev`` evaluations in all) first
    reached each precision target (``best-so-far - f* <= Δf``), ``inf`` where it never did;
    nothing the size of the curve is allocated but its gap to ``f*``."""
    deltas = np.asarray(targets, dtype=np.float64)
    out = np.full(deltas.size, np.inf)
    gap = np.asarray(curve, dtype=np.float64) - (optimum or 0.0)  # a new array
    n = gap.size
    best = np.minimum.accumulate(gap, out=gap)  # the curve is best-so-far; guard anyway
    # first index with best <= delta: best is non-increasing, so the values <= delta are
    # a prefix of its reverse (as searchsorted(-best, -deltas, side="left") finds it)
    idx = n - np.searchsorted(best[::-1], deltas, side="right")
    hit = idx < n
    # curve_evaluations(record)[idx], without its n values
    out[hit] = ((idx[hit].astype(np.int64) + 1) * np.int64(int(nfev))) // n
    return out


def hitting_evaluations(runs: Sequence[Any], targets: npt.ArrayLike) -> np.ndarray:
    """``(runs, targets)`` array: the evaluations at which each run first reached each
    precision target (``best-so-far - f* <= Δf``), ``inf`` where it never did.

    ``runs``: :class:`~fofly.bench.results.RunRecord` objects, or the run summaries of a
    streamed report (:class:`fofly.bench.tally.RunSummary`, which hold these evaluations
    for the report's targets)."""
    deltas = np.asarray(targets, dtype=np.float64)
    index = getattr(runs[0], "index", None) if len(runs) else None
    if index is not None and all(getattr(r, "index", None) is index for r in runs):
        # summaries of one tally: one column lookup, one stack
        cols = runs[0].columns(deltas)
        return np.vstack([r.hits for r in runs])[:, cols]
    out = np.full((len(runs), deltas.size), np.inf)
    for k, r in enumerate(runs):
        hits_at = getattr(r, "hits_at", None)
        if hits_at is not None:
            out[k] = hits_at(deltas)
        else:
            out[k] = first_hits(r.curve, r.optimum, r.nfev, deltas)
    return out


def ecdf(
    runs: Sequence[Any], targets: npt.ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The ECDF of (run, target) pairs reached: ``(budgets, share)``, a step function that
    takes the value ``share[i]`` from ``budgets[i]`` evaluations on (0 before the first).

    ``targets``: precision targets (default :func:`log_targets`); pooled over ``runs``,
    which may come from several problems (each run against its own ``optimum``).
    """
    t = log_targets() if targets is None else np.asarray(targets, dtype=np.float64)
    if len(runs) == 0 or t.size == 0:
        return np.zeros(0), np.zeros(0)
    hits = hitting_evaluations(runs, t).ravel()
    reached = np.sort(hits[np.isfinite(hits)])
    budgets, counts = np.unique(reached, return_counts=True)
    return budgets, np.cumsum(counts) / hits.size


@dataclass(frozen=True)
class ERT:
    """The expected running time to one target, with what it was computed from."""

    target: float
    value: float  # inf when no run reached the target
    successes: int
    runs: int
    evaluations: float  # summed over the runs


def ert(runs: Sequence[Any], target: float) -> ERT:
    """The expected running time (evaluations) of ``runs`` to reach precision ``target``."""
    return erts(runs, [target])[0]


def erts(runs: Sequence[Any], targets: npt.ArrayLike) -> list[ERT]:
    """:func:`ert` of ``runs`` for each of ``targets``, from one
    :func:`hitting_evaluations` of them all."""
    if not runs:
        raise ValueError("ert needs at least one run")
    deltas = np.asarray(targets, dtype=np.float64).reshape(-1)
    hits = hitting_evaluations(runs, deltas)
    nfev = np.array([float(r.nfev) for r in runs])
    out = []
    for j, t in enumerate(deltas.tolist()):
        col = hits[:, j]
        spent = np.where(np.isfinite(col), col, nfev)
        ok = int(np.isfinite(col).sum())
        total = float(spent.sum())
        out.append(ERT(float(t), total / ok if ok else float("inf"), ok, len(runs), total))
    return out
