"""Running a grid: cells batched in one process, spread over local processes or Dask.

* A cell's seeds run as **one batched call** (``runs=len(seeds)``, a per-run seed list), so
  each run's numbers depend on its seed alone.
* Cells go to a pool of local processes (``spawn``; default: one per CPU; with one worker
  or one cell they run in this process), to a Dask distributed cluster
  (``scheduler="tcp://host:port"``), or run in this process one after another
  (``executor="inline"``).  Whichever runs them, the numbers are the same.
* The parent process alone writes the results file, appending each cell's runs as soon as
  the cell ends; a rerun skips the runs already there.
* An algorithm registered in this process (``fofly.algorithms.register``) travels with its
  cells, so workers need no packaging for it (the class must be importable there, or, with
  Dask, picklable by cloudpickle).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._optional import require
from .grid import Cell, Grid, GridError, check_grid
from .progress import Progress
from .results import ResultsFile, RunRecord

__all__ = ["EXECUTORS", "BenchSummary", "pending_cells", "run_cell", "run_grid"]

#: The ways to run cells.
EXECUTORS = ("process", "inline", "dask")

_IN_WORKER = False


def _init_worker() -> None:
    """Process-pool initialiser: one BLAS/OpenMP thread per worker (the pool is the
    parallelism; torch's intra-op threads on top would oversubscribe the cores)."""
    global _IN_WORKER
    _IN_WORKER = True
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = "1"


def _runtime_class(name: str) -> type | None:
    """The class of an algorithm registered in this process (it must travel to workers)."""
    from .. import algorithms

    info = algorithms.available().get(name)
    if info is not None and info.dist == "<runtime>":
        return algorithms.get(name)
    return None


def run_cell(cell: Cell, algo_cls: type | None = None) -> list[RunRecord]:
    """Run one cell's seeds as one batched call; one :class:`RunRecord` per seed.

    ``algo_cls``: the class of an algorithm registered in the parent process only.
    """
    if algo_cls is not None:
        from .. import algorithms

        algorithms.register(cell.algorithm.name, algo_cls, replace=True)
    problem = cell.problem.make()
    if _IN_WORKER and "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)
    from ..runner import minimize

    R = len(cell.seeds)
    t0 = time.perf_counter()
    res = minimize(
        problem,
        cell.algorithm.name,
        pop_size=cell.pop_size,
        max_iter=cell.max_iter,
        seed=list(cell.seeds),
        runs=R,
        **cell.algorithm.hyper,
    )
    curves, best_x, best_f, nfev = res.history, res.x, res.fun, res.nfev
    nit = np.asarray(res.nit)
    wall = (time.perf_counter() - t0) / R
    return [
        RunRecord(
            algorithm=cell.algorithm.name,
            hyper=dict(cell.algorithm.hyper),
            problem=cell.problem.to_json(),
            pop_size=cell.pop_size,
            max_iter=cell.max_iter,
            seed=int(s),
            best_f=float(best_f[k]),
            best_x=[float(v) for v in best_x[k]],
            nfev=int(nfev[k]),
            nit=int(nit[k]),
            curve=curves[k].copy(),
            optimum=getattr(problem, "optimum", None),
            wall_s=wall,
            batch=R,
        )
        for k, s in enumerate(cell.seeds)
    ]


def pending_cells(grid: Grid, done: set[str]) -> list[Cell]:
    """The grid's cells restricted to the seeds whose run is not in ``done``."""
    out = []
    for c in grid.cells:
        seeds = [s for s in c.seeds if c.key(s) not in done]
        if seeds:
            out.append(c.with_seeds(seeds))
    return out


@dataclass
class BenchSummary:
    """What a :func:`run_grid` call did."""

    path: Path
    total: int  # runs in the grid
    skipped: int  # already in the results file
    ran: int  # finished by this call
    wall_s: float
    repaired_bytes: int = 0  # a truncated last line cut off on opening

    def __str__(self) -> str:
        text = f"{self.ran} run(s) finished, {self.skipped} already in {self.path}"
        if self.repaired_bytes:
            text += f" (cut off a truncated last line of {self.repaired_bytes} bytes)"
        return text + f"; {self.wall_s:.1f} s"


def _iter_inline(cells: list[Cell], classes: dict[str, Any]) -> Iterator[list[RunRecord]]:
    for c in cells:
        yield run_cell(c, classes.get(c.algorithm.name))


def _iter_process(
    cells: list[Cell], classes: dict[str, Any], workers: int
) -> Iterator[list[RunRecord]]:
    import multiprocessing as mp

    ex = ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init_worker
    )
    futures: list[Future] = []
    try:
        futures = [ex.submit(run_cell, c, classes.get(c.algorithm.name)) for c in cells]
        for f in as_completed(futures):
            yield f.result()
    except BaseException:
        # interrupted or a cell failed: stop the workers now rather than wait for their
        # cells (they write nothing, so nothing is lost but the unfinished cells' work);
        # ProcessPoolExecutor has no public way to do this before Python 3.14
        for proc in list(getattr(ex, "_processes", {}).values()):
            proc.terminate()
        raise
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


def _iter_dask(
    cells: list[Cell], classes: dict[str, Any], scheduler: str
) -> Iterator[list[RunRecord]]:
    require("distributed", "dask", "running a bench on a Dask scheduler")
    from distributed import Client
    from distributed import as_completed as dask_completed

    try:
        client = Client(scheduler, timeout="10s", set_as_default=False)
    except OSError as exc:
        raise GridError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
    futures = []
    try:
        futures = [
            client.submit(run_cell, c, classes.get(c.algorithm.name), pure=False) for c in cells
        ]
        for f in dask_completed(futures, loop=client.loop):
            yield f.result()
    finally:
        if futures:
            client.cancel(futures)
        client.close()


def run_grid(
    grid: Grid,
    results: str | os.PathLike[str],
    *,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
    progress: Progress | None = None,
    on_records: Callable[[list[RunRecord]], None] | None = None,
) -> BenchSummary:
    """Run every run of ``grid`` not yet in the results file ``results``; append as they end.

    ``executor``: ``"process"`` (local processes, ``workers`` of them, default one per
    CPU), ``"inline"`` (this process) or ``"dask"`` (needs ``scheduler``, the address of a
    running Dask scheduler).  The grid is checked (every problem and algorithm built once)
    and the results file validated before anything runs or is written.
    """
    if executor not in EXECUTORS:
        raise GridError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if (executor == "dask") != (scheduler is not None):
        raise GridError("the dask executor needs a scheduler address, and only it takes one")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
        raise GridError(f"workers must be a positive integer, got {workers!r}")
    if workers is not None and workers < 1:
        raise GridError(f"workers must be a positive integer, got {workers!r}")
    t0 = time.perf_counter()
    check_grid(grid)
    classes = {
        c.algorithm.name: cls
        for c in grid.cells
        if (cls := _runtime_class(c.algorithm.name)) is not None
    }
    with ResultsFile(results) as rf:
        todo = pending_cells(grid, rf.keys)
        n_todo = sum(len(c.seeds) for c in todo)
        skipped = grid.runs - n_todo
        prog = progress or Progress(n_todo, quiet=quiet)
        if skipped and not quiet:
            print(f"{skipped} of {grid.runs} runs already in {rf.path}", file=sys.stderr)
        ran = 0
        if todo:
            if executor == "dask":
                it = _iter_dask(todo, classes, scheduler)
            elif executor == "process" and min(workers or os.cpu_count() or 1, len(todo)) > 1:
                n = min(workers or os.cpu_count() or 1, len(todo))
                it = _iter_process(todo, classes, n)
            else:  # inline, or a single worker / cell: the same numbers without a pool
                it = _iter_inline(todo, classes)
            prog.start()
            try:
                for records in it:
                    ran += rf.append(records)
                    prog.update(len(records))
                    if on_records is not None:
                        on_records(records)
            finally:
                prog.close()
        return BenchSummary(rf.path, grid.runs, skipped, ran, time.perf_counter() - t0, rf.repaired)
