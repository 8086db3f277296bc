"""What a report needs of results, gathered one record at a time: memory grows with the
table, not with the file.

A :class:`Tally` takes the records of one or more results files one by one
(:func:`fofly.bench.results.iter_results` reads them line by line) and keeps, per
(experiment, algorithm):

* per run, a :class:`RunSummary`: seed, final value ``best_f``, ``nfev``, ``nit``,
  ``optimum`` and the evaluations at which the run first reached each of the report's
  precision targets (the ERT table's and the ECDF's), all the statistics, tests, ERT and
  ECDF need, exactly as computed from the whole curve;
* the ``best_x`` of the best run only (the solution tables);
* for the convergence figures, the curves of at most ``sample_runs`` runs (the lowest
  seeds: the same runs whatever order the records come in), each at at most
  ``curve_points`` iterations (evenly spread, the first and last kept), compressed.

A curve is never kept whole: a record whose curve inflates to millions of points costs
its decoding (bounded by its ``nit``, at most :data:`~fofly.bench.results.MAX_ITER`) while
it is added, and a few kilobytes after.  With at most ``sample_runs`` runs and
curves of at most ``curve_points`` points, the figures are exactly those of the whole records.
The same run twice counts once, as :func:`~fofly.bench.results.merge_records` merges.
"""

from __future__ import annotations

import hashlib
import heapq
import json
import logging
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from .anytime import DEFAULT_ERT_TARGETS, first_hits, log_targets
from .grid import AlgorithmSpec, canonical_hyper
from .results import RunRecord
from .stats import DEFAULT_SR_THRESHOLD, Experiment, Stats, _experiment, succeeded

__all__ = ["CURVE_POINTS", "SAMPLE_RUNS", "RunSummary", "Tally"]

#: The most runs per (experiment, algorithm) whose curves a streamed report draws.
SAMPLE_RUNS = 100
#: The most iterations per curve a streamed report draws (a budget of 1000 iterations: all).
CURVE_POINTS = 1001

_log = logging.getLogger("fofly.bench")


@dataclass(eq=False, slots=True)
class RunSummary:
    """One run as a report sees it: its final value and when it reached each target."""

    seed: int
    best_f: float
    nfev: int
    nit: int
    optimum: float | None
    #: the evaluations at which the run first reached each target (``inf``: never)
    hits: np.ndarray = field(repr=False)
    #: target -> its column in ``hits`` (shared by the runs of a tally)
    index: dict[float, int] = field(repr=False)
    #: the best solution, kept for the best run of its algorithm only
    best_x: list[float] | None = field(default=None, repr=False)
    source: str | None = field(default=None, repr=False)

    def columns(self, targets: npt.ArrayLike) -> list[int]:
        """The columns of ``hits`` of ``targets`` (those the tally was made with);
        ``ValueError`` for another target."""
        try:
            return [self.index[t] for t in np.asarray(targets, dtype=np.float64).tolist()]
        except KeyError as exc:
            raise ValueError(
                f"target {exc.args[0]!r} is not one this report's runs were summarised for "
                f"({', '.join(f'{t:g}' for t in self.index)})"
            ) from None

    def hits_at(self, targets: npt.ArrayLike) -> np.ndarray:
        """The evaluations at which the run first reached each of ``targets`` (those the
        tally was made with); ``ValueError`` for another target."""
        return self.hits[self.columns(targets)]


@dataclass(eq=False)
class _Group:
    runs: list[RunSummary] = field(default_factory=list)
    best: tuple[float, int, int] | None = None
    best_run: RunSummary | None = None
    #: max-heap (by seed, then arrival) of (-seed, -arrival, length, compressed points)
    sample: list[tuple[int, int, int, bytes]] = field(default_factory=list)
    max_len: int = 0


class Tally:
    """The summaries of the runs added, grouped by experiment and algorithm.

    ``targets``: the precision targets ``Δf`` whose hitting evaluations each run keeps
    (default: :data:`~fofly.bench.anytime.DEFAULT_ERT_TARGETS` and
    :func:`~fofly.bench.anytime.log_targets`); ``sample_runs`` / ``curve_points``: the
    bound on the curves kept for figures (``None``: every run, every iteration);
    ``merge``: count the same run (key) once, warning when it comes again with other
    numbers.
    """

    def __init__(
        self,
        targets: npt.ArrayLike | None = None,
        *,
        sample_runs: int | None = SAMPLE_RUNS,
        curve_points: int | None = CURVE_POINTS,
        merge: bool = True,
    ) -> None:
        if targets is None:
            targets = np.concatenate([DEFAULT_ERT_TARGETS, log_targets()])
        self.targets = np.asarray(targets, dtype=np.float64).ravel()
        self._index: dict[float, int] = {}
        for i, t in enumerate(self.targets.tolist()):
            self._index.setdefault(t, i)
        self.sample_runs = sample_runs
        self.curve_points = None if curve_points is None else max(2, int(curve_points))
        self._merge = merge
        self._seen: dict[tuple, tuple[bytes, str | None]] = {}
        self._canon: dict[tuple[str, str], str] = {}
        self._strings: dict[str, str] = {}
        self._by_setting: dict[tuple, _Group] = {}
        self._groups: dict[Experiment, dict[AlgorithmSpec, _Group]] = {}
        self._grids: dict[int, np.ndarray] = {}
        self._arrivals = 0
        self.runs = 0

    def __len__(self) -> int:
        return self.runs

    def update(self, records: Iterable[RunRecord]) -> Tally:
        """:meth:`add` every record; returns the tally."""
        for r in records:
            self.add(r)
        return self

    def add(self, r: RunRecord) -> bool:
        """Count one run; ``False`` when the same run was counted already."""
        problem = self._intern(json.dumps(r.problem, sort_keys=True))
        hyper = self._intern(json.dumps(r.hyper, sort_keys=True))
        setting = (r.algorithm, hyper, problem, r.pop_size, r.max_iter, r.max_evals)
        if self._merge:
            # the identity of run_key (algorithm, problem with kwargs and digests, settings
            # with the canonical hyper-parameters, seed), without a JSON text per run
            canon = self._canon.get((r.algorithm, hyper))
            if canon is None:
                canon = json.dumps(canonical_hyper(r.algorithm, r.hyper), sort_keys=True)
                self._canon[r.algorithm, hyper] = canon = self._intern(canon)
            key = (r.algorithm, canon, problem, r.pop_size, r.max_iter, r.max_evals, r.seed)
            digest = _digest(r)
            first = self._seen.get(key)
            if first is not None:
                if first[0] != digest:
                    _log.warning(
                        "%s and %s hold the same run (%s seed %d on %s) with different "
                        "results; keeping the first",
                        first[1] or "a record",
                        r.source or "another",
                        r.algorithm,
                        r.seed,
                        r.problem["id"],
                    )
                return False
            self._seen[key] = (digest, r.source)
        g = self._by_setting.get(setting)
        if g is None:
            exp = _experiment(r)
            algos = self._groups.setdefault(exp, {})
            g = self._by_setting[setting] = algos.setdefault(
                AlgorithmSpec(r.algorithm, r.hyper), _Group()
            )
        arrival = self._arrivals
        self._arrivals += 1
        s = RunSummary(
            seed=r.seed,
            best_f=r.best_f,
            nfev=r.nfev,
            nit=r.nit,
            optimum=r.optimum,
            hits=first_hits(r.curve, r.optimum, r.nfev, self.targets),
            index=self._index,
            source=r.source,
        )
        g.runs.append(s)
        rank = (r.best_f, r.seed, arrival)
        if g.best is None or rank < g.best:
            if g.best_run is not None:
                g.best_run.best_x = None
            s.best_x = list(r.best_x)
            g.best, g.best_run = rank, s
        g.max_len = max(g.max_len, len(r.curve))
        entry = (-r.seed, -arrival)
        full = self.sample_runs is not None and len(g.sample) >= self.sample_runs
        if not full or entry > g.sample[0][:2]:
            curve = np.asarray(r.curve, dtype=np.float64)
            grid = self._grid(curve.size)
            points = curve if grid is None else curve[grid]
            item = (*entry, curve.size, zlib.compress(points.tobytes(), 1))
            if full:
                heapq.heapreplace(g.sample, item)
            else:
                heapq.heappush(g.sample, item)
        self.runs += 1
        return True

    def _intern(self, text: str) -> str:
        return self._strings.setdefault(text, text)

    def _grid(self, length: int) -> np.ndarray | None:
        """The indices of a curve of ``length`` points kept (``None``: all of them): at
        most ``curve_points``, evenly spread, the first and the last included."""
        if self.curve_points is None or length <= self.curve_points:
            return None
        return np.unique(np.linspace(0, length - 1, self.curve_points).round().astype(np.int64))

    def stats(
        self, threshold: float = DEFAULT_SR_THRESHOLD
    ) -> dict[Experiment, dict[AlgorithmSpec, Stats]]:
        """``{experiment: {algorithm: Stats}}`` of the runs added (as
        :func:`fofly.bench.stats.summarize` computes them; the curves those kept)."""
        return {
            e: {a: self._summarize(e, a, g, threshold) for a, g in algos.items()}
            for e, algos in self._groups.items()
        }

    def _summarize(self, e: Experiment, a: AlgorithmSpec, g: _Group, threshold: float) -> Stats:
        runs = sorted(g.runs, key=lambda s: s.seed)
        f = np.array([s.best_f for s in runs], dtype=np.float64)
        n = g.max_len
        kept = [
            (size, np.frombuffer(zlib.decompress(c), dtype=np.float64))
            for _, _, size, c in sorted(g.sample, reverse=True)
        ]
        final = self._grid(n)
        x = None
        if final is None:  # every curve whole: as stack_curves holds them
            curves = np.stack([np.pad(c, (0, n - c.size), mode="edge") for _, c in kept])
        else:  # each curve at the final columns: its value at the last point kept before
            x = final
            rows = []
            for size, c in kept:
                own = self._grid(size)
                own = np.arange(size) if own is None else own
                at = np.searchsorted(own, np.minimum(final, size - 1), side="right") - 1
                rows.append(c[at])
            curves = np.stack(rows)
        assert g.best_run is not None
        return Stats(
            algorithm=a,
            experiment=e,
            n=len(runs),
            best=float(f.min()),
            mean=float(f.mean()),
            worst=float(f.max()),
            std=float(f.std(ddof=0)),
            sr=100.0 * sum(succeeded(cast(Any, s), threshold) for s in runs) / len(runs),
            threshold=float(threshold),
            best_run=cast(Any, g.best_run),
            mean_curve=curves.mean(axis=0),
            curves=curves,
            std_sample=float(f.std(ddof=1)) if len(f) > 1 else 0.0,
            runs=runs,
            iterations=x,
        )

    def sampled(self) -> bool:
        """Whether some figure curve is a sample (fewer runs or iterations than recorded)."""
        for algos in self._groups.values():
            for g in algos.values():
                if len(g.sample) < len(g.runs):
                    return True
        return any(
            g.max_len > (self.curve_points or g.max_len)
            for algos in self._groups.values()
            for g in algos.values()
        )


def _digest(r: RunRecord) -> bytes:
    """A digest of what the run computed (:attr:`RunRecord.numbers`), to tell a conflict."""
    h = hashlib.blake2b(digest_size=16)
    optimum = None if r.optimum is None else r.optimum + 0.0  # + 0.0: -0.0 is 0.0
    h.update(repr((r.best_f + 0.0, r.nfev, r.nit, optimum)).encode())
    h.update(cast(Any, np.asarray(r.best_x, dtype=np.float64) + 0.0))
    h.update(cast(Any, np.ascontiguousarray(r.curve, dtype=np.float64)))  # no copy
    return h.digest()
