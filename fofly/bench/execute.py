"""Running a grid: cells batched in one process, spread over local processes or Dask.

* A cell's seeds run as **one batched call** (``runs=len(seeds)``, a per-run seed list), so
  each run's numbers depend on its seed alone.
* Cells go to a pool of local processes (``spawn``; default: one per CPU; with one worker
  or one cell they run in this process), to a Dask distributed cluster
  (``scheduler="tcp://host:port"``), or run in this process one after another
  (``executor="inline"``).  Whichever runs them, the numbers are the same.
* Pool workers die with the bench (Linux's parent-death signal, plus a watchdog thread on
  the parent's sentinel everywhere): a bench killed even by ``SIGKILL`` leaves no worker
  running.  Interrupted (``KeyboardInterrupt``; the CLI turns ``SIGTERM`` into one), a
  bench stops its workers and keeps every finished run.
* Workers run each cell with one BLAS/OpenMP/torch thread (``threadpoolctl``; the workers
  are the parallelism); this process's own thread settings are never changed.  The library
  prints nothing: what it has to say goes to the ``fofly.bench`` logger (the CLI shows it).
* The parent process alone writes the results file, appending each cell's runs as soon as
  the cell ends; a rerun skips the runs already there.
* An algorithm registered in this process (``fofly.algorithms.register``) and a problem
  registered in it (``fofly.envs.register_problem``) travel with their cells, so workers
  need no packaging for them (the class must be importable there, or, with Dask, picklable
  by cloudpickle).  A problem family installed as a plugin (``fofly.problems``) is loaded
  by each worker on first use.
* A cell that fails in a worker comes back as plain data (the error's type name, message
  and where it was raised), whatever the error: :class:`CellError` names the cell and the
  original message.  In this process the original exception propagates, with a note
  naming the cell.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, ArgumentValueError, check_choice, check_int
from .cluster import LOST_AFTER, connect, finished
from .failure import Failure, cell_text
from .grid import Cell, Grid, GridError, check_grid
from .progress import Progress
from .results import ResultsFile, RunRecord

__all__ = [
    "EXECUTORS",
    "BenchSummary",
    "estimated_cost",
    "limited_threads",
    "longest_first",
    "pending_cells",
    "run_cell",
    "run_grid",
]

_log = logging.getLogger("fofly.bench")

#: The ways to run cells.
EXECUTORS = ("process", "inline", "dask")

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _die_with_parent(parent_pid: int) -> None:
    """End this worker when the process that started it dies, even by ``SIGKILL``.

    Linux: the kernel's parent-death signal (``prctl(PR_SET_PDEATHSIG, SIGKILL)``);
    everywhere: a daemon thread waiting on the parent's sentinel (its end of a pipe, which
    closes when the parent dies).  Without this a killed bench leaves its workers running,
    holding the bench's stdout open.
    """
    import multiprocessing as mp
    import signal
    import threading

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no libc prctl: the watchdog below remains
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    parent = mp.parent_process()
    if parent is not None and parent.sentinel is not None:
        sentinel = parent.sentinel

        def watch() -> None:
            from multiprocessing.connection import wait

            wait([sentinel])
            os._exit(1)

        threading.Thread(target=watch, name="fofly-parent-watchdog", daemon=True).start()


def _init_worker(parent_pid: int) -> None:
    """Process-pool initialiser: die with the parent; ignore Ctrl-C (the parent stops the
    pool).  Each cell runs with one BLAS/OpenMP/torch thread (:func:`limited_threads`)."""
    import signal

    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_in_worker(payload: bytes) -> list[RunRecord] | Failure:
    """A worker's task: unpickle the cell (so a class the worker cannot import is the
    cell's failure too) and run it; any exception comes back as a :class:`Failure`."""
    import pickle

    try:
        cell, algo_cls, problem = pickle.loads(payload)
        return run_cell(cell, algo_cls, threads=1, problem=problem)
    except (Exception, SystemExit) as exc:  # SystemExit too: a plugin must not end the worker
        return Failure.of(exc)


def _payload(cell: Cell, carried: _Carried, dumps: Callable[[Any], bytes]) -> bytes:
    return dumps(
        (cell, carried.classes.get(cell.algorithm.name), carried.problems.get(cell.problem.id))
    )


def _records(value: list[RunRecord] | Failure, cell: Cell, place: str) -> list[RunRecord]:
    if isinstance(value, Failure):
        raise value.error_for(cell, place)
    return value


@dataclass
class _Carried:
    """What this process registered that the cells need in a worker."""

    classes: dict[str, type]  # algorithm name -> class
    problems: dict[str, Any]  # env id -> ProblemEntry

    @classmethod
    def of(cls, cells: list[Cell]) -> _Carried:
        classes = {
            c.algorithm.name: k
            for c in cells
            if (k := _runtime_class(c.algorithm.name)) is not None
        }
        problems = {
            c.problem.id: e for c in cells if (e := _runtime_problem(c.problem.id)) is not None
        }
        return cls(classes, problems)


def _runtime_problem(env_id: str) -> Any:
    """The :class:`~fofly.envs.ProblemEntry` of a problem registered in this process."""
    from ..envs import RUNTIME, available_problems

    info = available_problems().get(env_id)
    return info.entry if info is not None and info.dist == RUNTIME else None


def _runtime_class(name: str) -> type | None:
    """The class of an algorithm registered in this process (it must travel to workers)."""
    from .. import algorithms

    info = algorithms.available().get(name)
    if info is not None and info.dist == "<runtime>":
        return algorithms.get(name)
    return None


def _module_frame(name: str) -> tuple[str, int] | None:
    """(file, line) where the top-level code of a module run as ``name`` (``"__main__"``,
    or ``"__mp_main__"``: a spawned worker importing the main script) is running now."""
    import inspect

    frame = inspect.currentframe()
    while frame is not None:
        if frame.f_code.co_name == "<module>" and frame.f_globals.get("__name__") == name:
            return frame.f_code.co_filename, frame.f_lineno
        frame = frame.f_back
    return None


def _is_name_guarded(filename: str, line: int) -> bool | None:
    """Whether ``line`` of the script lies under an ``if`` testing ``__name__`` (``None``:
    the source cannot be read)."""
    import ast

    try:
        tree = ast.parse(Path(filename).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
        return None
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and any(
            isinstance(n, ast.Name) and n.id == "__name__" for n in ast.walk(node.test)
        ):
            body = [*node.body, *node.orelse]
            if body and body[0].lineno <= line <= (body[-1].end_lineno or body[-1].lineno):
                return True
    return False


_GUARD_HINT = (
    'put the call under `if __name__ == "__main__":` (the worker processes, started by '
    "spawn, import the main script again)"
)


def _check_main_module(pool: bool) -> None:
    """Refuse a grid started by the main script's top-level code where workers would run it
    again: in a spawned worker importing the script, and, before a pool starts, a script
    whose call is not under an ``if __name__ ...`` guard."""
    # (``multiprocessing.parent_process()`` is still None while a spawned worker imports the
    # main script, so the module name ``__mp_main__`` it is run under tells this case)
    if (where := _module_frame("__mp_main__")) is not None:
        raise GridError(
            f"run_grid was called while a worker process imported the main script "
            f"({where[0]}, line {where[1]}): {_GUARD_HINT}"
        )
    where = _module_frame("__main__")
    if pool and where is not None and _is_name_guarded(*where) is False:
        raise GridError(
            f"run_grid is called by the top-level code of {where[0]} (line {where[1]}), "
            f"which every worker process would run again: {_GUARD_HINT}"
        )


class _Limits:
    """The thread limits of the blocks running now in this process (a Dask worker runs
    several cells at once, in its threads): applied by the first, restored by the last."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.running = 0
        self.threads = 0
        self.stack = contextlib.ExitStack()
        self.torch_before: int | None = None


_LIMITS = _Limits()


def _apply_limits(threads: int) -> None:
    """Under ``_LIMITS.lock``: limit every thread pool loaded now (again, where a library
    was loaded since) and torch's intra-op threads, restored when the stack closes."""
    from threadpoolctl import threadpool_info, threadpool_limits

    if _LIMITS.running == 0 or any(p["num_threads"] != threads for p in threadpool_info()):
        _LIMITS.stack.enter_context(threadpool_limits(limits=threads))
    torch = sys.modules.get("torch")
    if torch is not None and _LIMITS.torch_before is None:
        _LIMITS.torch_before = before = torch.get_num_threads()
        _LIMITS.stack.callback(lambda: torch.set_num_threads(before))
    if torch is not None:
        torch.set_num_threads(threads)


@contextlib.contextmanager
def limited_threads(threads: int | None) -> Iterator[None]:
    """At most ``threads`` BLAS/OpenMP threads (threadpoolctl) and torch intra-op threads
    while the block runs, restored after (``None``: no limit).  threadpoolctl limits the
    libraries loaded when it starts: scipy's BLAS is loaded first here, and a cell makes its
    problem (which may load torch) before entering.  Blocks that run at once in one process
    (the cells of a Dask worker's threads) share the first one's limit, which holds until
    the last one ends, which restores them (from its thread: OpenMP keeps some settings per
    thread); a process-wide limit restored by one cell would lift it under another still
    running."""
    if threads is None:
        yield
        return
    import importlib

    importlib.import_module("scipy.linalg")  # scipy's own BLAS, loaded later by algorithms
    with _LIMITS.lock:
        if _LIMITS.running == 0:
            _LIMITS.threads = threads
        _apply_limits(_LIMITS.threads)
        _LIMITS.running += 1
    try:
        yield
    finally:
        with _LIMITS.lock:
            _LIMITS.running -= 1
            if _LIMITS.running == 0:
                _LIMITS.torch_before = None
                _LIMITS.stack.close()  # every limit restored, the last applied first
                _LIMITS.stack = contextlib.ExitStack()


def run_cell(
    cell: Cell,
    algo_cls: type | None = None,
    *,
    threads: int | None = None,
    problem: Any = None,
) -> list[RunRecord]:
    """Run one cell's seeds as one batched call; one :class:`RunRecord` per seed.

    ``algo_cls``: the class of an algorithm registered in the parent process only.
    ``problem``: the :class:`~fofly.envs.ProblemEntry` of a problem registered in the parent
    process only (registered here first).
    ``threads``: limit the cell to that many BLAS/OpenMP/torch threads (the pool and Dask
    executors pass 1: their workers are the parallelism); the numbers do not change.
    """
    if algo_cls is not None:
        from .. import algorithms

        algorithms.register(cell.algorithm.name, algo_cls, replace=True)
    if problem is not None:
        from ..envs import register_problem

        register_problem(problem, replace=True)
    problem = cell.problem.make()  # loads what the cell needs (e.g. torch) before the limit
    with limited_threads(threads):
        return _run(cell, problem)


def _run(cell: Cell, problem: Any) -> list[RunRecord]:
    from ..runner import minimize

    R = len(cell.seeds)
    t0 = time.perf_counter()
    res = minimize(
        problem,
        cell.algorithm.name,
        pop_size=cell.pop_size,
        max_iter=cell.max_iter,
        max_evals=cell.max_evals,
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
            max_evals=cell.max_evals,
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


def estimated_cost(cell: Cell) -> float:
    """A relative estimate of ``cell``'s run time: its runs x evaluations x dimension x the
    algorithm's :attr:`~fofly.algorithms.Algorithm.relative_cost` (1 for an algorithm that
    states none)."""
    from .. import algorithms

    try:
        weight = float(getattr(algorithms.get(cell.algorithm.name), "relative_cost", 1.0))
    except LookupError:  # a class carried to the workers only: counted as the FOA family
        weight = 1.0
    dim = cell.problem.kwargs.get("dim", 30)
    dim = dim if isinstance(dim, int) and dim > 0 else 30
    evals = cell.pop_size * (cell.max_iter + 1)
    if cell.max_evals is not None:
        evals = min(evals, cell.max_evals)
    return len(cell.seeds) * evals * dim * weight


def longest_first(cells: list[Cell]) -> list[Cell]:
    """``cells`` ordered by :func:`estimated_cost`, costliest first (ties keep the grid's
    order), so that no worker is left with a long cell at the end while the others idle."""
    return sorted(cells, key=estimated_cost, reverse=True)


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


def _iter_inline(cells: list[Cell]) -> Iterator[list[RunRecord]]:
    for c in cells:
        try:
            records = run_cell(c)  # this process: no thread limit, its own registrations
        except Exception as exc:
            exc.add_note(f"in {cell_text(c)}")
            raise
        yield records


def _iter_process(cells: list[Cell], carried: _Carried, workers: int) -> Iterator[list[RunRecord]]:
    import multiprocessing as mp
    import pickle

    ex = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_init_worker,
        initargs=(os.getpid(),),
    )
    futures: dict[Future[list[RunRecord] | Failure], Cell] = {}
    try:
        futures = {ex.submit(_run_in_worker, _payload(c, carried, pickle.dumps)): c for c in cells}
        for f in as_completed(futures):
            yield _records(f.result(), futures[f], "a worker process")
    except BrokenProcessPool:
        for proc in list(getattr(ex, "_processes", {}).values()):
            proc.terminate()
        raise GridError(
            "a worker process died before finishing its cells (killed, out of memory, or it "
            "failed on start: see its message above); the finished runs are saved"
        ) from None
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
    cells: list[Cell], carried: _Carried, scheduler: str, lost_after: float
) -> Iterator[list[RunRecord]]:
    client = connect(scheduler, "running a bench on a Dask scheduler")
    from distributed.protocol.pickle import dumps as dask_dumps  # a script's class by value

    futures: dict[Any, Cell] = {}
    try:
        for rank, c in enumerate(cells):  # the costliest first: the highest priority
            payload = _payload(c, carried, dask_dumps)
            f = client.submit(_run_in_worker, payload, pure=False, priority=len(cells) - rank)
            futures[f] = c
        for f in finished(client, futures, scheduler=scheduler, lost_after=lost_after):
            yield _records(f.result(), futures[f], f"a Dask worker ({scheduler})")
    finally:
        if futures:
            client.cancel(list(futures))
        client.close()


def run_grid(
    grid: Grid,
    results: str | os.PathLike[str],
    *,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    lost_after: float = LOST_AFTER,
    quiet: bool = False,
    progress: Progress | None = None,
    on_records: Callable[[list[RunRecord]], None] | None = None,
) -> BenchSummary:
    """Run every run of ``grid`` not yet in the results file ``results``; append as they end.

    ``executor``: ``"process"`` (local processes, ``workers`` of them, default one per
    CPU), ``"inline"`` (this process) or ``"dask"`` (needs ``scheduler``, the address of a
    running Dask scheduler; a cluster with no worker for ``lost_after`` seconds ends the
    bench with :class:`~fofly.bench.cluster.ClusterError`, the finished runs saved).  Local
    workers and Dask take the costliest cells first (:func:`longest_first`).  The grid is
    checked (every problem and algorithm built once) and the results file validated before
    anything runs or is written.

    A script that runs the ``"process"`` executor must call this under
    ``if __name__ == "__main__":``: its workers import the script again, and an unguarded
    call (or a call from a worker's import) raises :class:`GridError` saying so.
    """
    try:  # reported as a GridError, as every setting of a run is
        check_choice("executor", executor, EXECUTORS)
        if workers is not None:
            workers = check_int("workers", workers, minimum=1)
    except (ArgumentTypeError, ArgumentValueError) as exc:
        raise GridError(str(exc)) from None
    if (executor == "dask") != (scheduler is not None):
        raise GridError("the dask executor needs a scheduler address, and only it takes one")
    n_pool = min(workers or os.cpu_count() or 1, len(grid.cells))
    _check_main_module(pool=executor == "process" and n_pool > 1)
    t0 = time.perf_counter()
    check_grid(grid)
    carried = _Carried.of(grid.cells)
    with ResultsFile(results) as rf:
        todo = pending_cells(grid, rf.keys)
        n_todo = sum(len(c.seeds) for c in todo)
        skipped = grid.runs - n_todo
        prog = progress or Progress(n_todo, quiet=quiet)
        if skipped:
            _log.info("%d of %d runs already in %s", skipped, grid.runs, rf.path)
        ran = 0
        if todo:
            if executor == "dask":
                assert scheduler is not None  # checked above: dask needs an address
                it = _iter_dask(longest_first(todo), carried, scheduler, lost_after)
            elif executor == "process" and min(workers or os.cpu_count() or 1, len(todo)) > 1:
                n = min(workers or os.cpu_count() or 1, len(todo))
                it = _iter_process(longest_first(todo), carried, n)
            else:  # inline, or a single worker / cell: the same numbers without a pool
                it = _iter_inline(todo)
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
