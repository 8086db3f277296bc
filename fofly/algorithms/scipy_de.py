"""scipy's ``differential_evolution`` as an ask/tell baseline (``scipy-de``).

The solver is scipy's own (:func:`scipy.optimize.differential_evolution`, not a
re-implementation), run with the settings of a fair baseline:

* ``vectorized=True, updating="deferred"``: each generation's trial population is one
  objective call, which this class hands out as one ``ask()``;
* the population is exactly ``pop_size`` (an ``init`` array: scipy's own Latin hypercube
  :class:`scipy.stats.qmc.LatinHypercube`, seeded from the run's generator, or uniform
  points drawn from it) and ``maxiter = max_iter``, so a run costs ``pop_size (max_iter + 1)``
  evaluations, the FOA budget (spec §9);
* ``tol = atol = 0`` (no early convergence stop; scipy still stops if every energy of the
  population is identical), ``polish=False`` unless asked, scipy's defaults for
  ``strategy``, ``mutation`` and ``recombination``;
* scipy is seeded with the run's generator (``rng=``), so batched runs equal the same
  seeds run one at a time.

**Inversion of control.**  scipy calls its objective; fofly's algorithms are called.  Each
run's solver lives in a daemon worker thread whose objective posts its population and
blocks until ``tell()`` delivers the fitness; the runs' populations are stacked into one
ask of shape ``(runs, n, dim)``, so the env evaluates them in one batched call.  Only one
thread runs at a time (hand-offs are sequential), so nothing depends on thread timing.
Errors in a solver surface in ``ask()``/``tell()``; ``close()`` (also called when the
object is garbage-collected) stops the workers.

* [INTERP] scipy's scaling ``0.5 (L + U) + (t - 0.5) |U - L|`` can step outside the box by
  one rounding error; asked candidates are clipped to the box (scipy is told the value of
  the clipped point).
* With ``polish=True`` the L-BFGS-B calls (one point each) are asked as ``n = 1``.  When
  runs need different ``n`` (a run polishing, a run finished), shorter requests are padded
  by repeating their last point (a finished run: its best point); the padding is evaluated
  by the env but not counted in ``nfev``.  ``nit`` counts DE generations; ``stop`` turns
  true when every run's solver has returned; ``results`` holds scipy's
  ``OptimizeResult`` of each run.
* ``state_dict()`` holds the generators' initial states and every fitness array told so
  far (plain arrays, no pickle); ``load_state_dict()`` replays them into fresh solvers,
  which is deterministic, and checks that the replay reproduces the saved generator state.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any, ClassVar

import numpy as np

from .base import Algorithm, _choice

__all__ = ["ScipyDE"]

#: scipy's named strategies (``differential_evolution(strategy=...)``)
STRATEGIES = (
    "best1bin",
    "best1exp",
    "rand1bin",
    "rand1exp",
    "rand2bin",
    "rand2exp",
    "randtobest1bin",
    "randtobest1exp",
    "currenttobest1bin",
    "currenttobest1exp",
    "best2exp",
    "best2bin",
)
INITS = ("latinhypercube", "random")
_JOIN_TIMEOUT = 5.0


class _Abort(BaseException):
    """Raised inside a worker's objective to unwind scipy when the run is closed."""


class _Channel:
    """The hand-off between one worker thread (scipy) and the main thread (ask/tell).

    Two locks used as binary semaphores (cheaper than ``threading.Event``): the worker
    releases ``req`` when a request (or the end) is ready, the main thread releases
    ``resp`` when the response is ready.
    """

    def __init__(self) -> None:
        self.req = threading.Lock()
        self.resp = threading.Lock()
        self.req.acquire()
        self.resp.acquire()
        self.request: np.ndarray | None = None  # (S, dim)
        self.response: np.ndarray | None = None  # (S,)
        self.abort = False
        self.done = False
        self.error: BaseException | None = None
        self.result: Any = None
        self.thread: threading.Thread | None = None

    def objective(self, x: np.ndarray) -> np.ndarray:
        """scipy's vectorised objective: ``x`` of shape (dim, S) -> (S,)."""
        self.request = np.array(x.T, dtype=np.float64)
        self.req.release()
        self.resp.acquire()
        if self.abort:
            raise _Abort
        return self.response

    def run(self, bounds: list[tuple[float, float]], kwargs: dict[str, Any]) -> None:
        from scipy.optimize import differential_evolution

        try:
            self.result = differential_evolution(self.objective, bounds, **kwargs)
        except _Abort:
            pass
        except BaseException as exc:  # surfaced by the main thread
            self.error = exc
        finally:
            self.done = True
            self.req.release()

    def wait(self) -> None:
        """Block until the worker has posted its next request or returned."""
        self.req.acquire()

    def reply(self, response: np.ndarray | None) -> None:
        """Hand the worker its response (``None``: abort)."""
        self.response = response
        self.resp.release()


def _shutdown(channels: list[_Channel]) -> None:
    for ch in channels:
        if not ch.done and ch.thread is not None:
            ch.abort = True
            ch.reply(None)
    for ch in channels:
        if ch.thread is not None and ch.thread is not threading.current_thread():
            ch.thread.join(_JOIN_TIMEOUT)


class ScipyDE(Algorithm):
    """scipy's ``differential_evolution`` behind ask/tell (see the module docstring).

    Hyper-parameters: ``strategy``, ``mutation``, ``recombination``, ``init``
    (``"latinhypercube"`` | ``"random"``), ``polish``, ``tol``, ``atol``.
    """

    name: ClassVar[str] = "scipy-de"
    defaults: ClassVar[dict[str, Any]] = {
        "strategy": "best1bin",
        "mutation": (0.5, 1.0),
        "recombination": 0.7,
        "init": "latinhypercube",
        "polish": False,
        "tol": 0.0,
        "atol": 0.0,
    }
    min_pop_size: ClassVar[int] = 5  # scipy needs more than 4 members
    _state_keys = ("_rng0", "_told")

    def _check_params(self, params: dict[str, Any]) -> None:
        _choice("strategy", params["strategy"], STRATEGIES)
        _choice("init", params["init"], INITS)
        mut = params["mutation"]
        if isinstance(mut, (int, float)) and not isinstance(mut, bool):
            if not 0 <= mut < 2:
                raise ValueError(f"mutation must be in [0, 2), got {mut!r}")
            params["mutation"] = float(mut)
        else:
            try:
                lo, hi = (float(v) for v in mut)
            except (TypeError, ValueError):
                raise ValueError(
                    f"mutation must be a number or a pair (min, max), got {mut!r}"
                ) from None
            if not 0 <= lo <= hi < 2:
                raise ValueError(f"mutation must satisfy 0 <= min <= max < 2, got {mut!r}")
            params["mutation"] = (lo, hi)
        rec = params["recombination"]
        if isinstance(rec, bool) or not isinstance(rec, (int, float)) or not 0 <= rec <= 1:
            raise ValueError(f"recombination must be in [0, 1], got {rec!r}")
        params["recombination"] = float(rec)
        if not isinstance(params["polish"], bool):
            raise ValueError(f"polish must be True or False, got {params['polish']!r}")
        for key in ("tol", "atol"):
            v = params[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
                raise ValueError(f"{key} must be a number >= 0, got {v!r}")
            params[key] = float(v)

    # -- workers -----------------------------------------------------------------------
    def _init_state(self) -> None:
        self._rng0 = [g.bit_generator.state for g in self._rngs]
        self._told: list[np.ndarray] = []  # every fitness array told, for replay
        self._gens = np.zeros(self._R, dtype=np.int64)  # DE generations told per run
        self._calls = np.zeros(self._R, dtype=np.int64)  # objective calls answered per run
        self._channels: list[_Channel] = []
        self._sizes = np.zeros(self._R, dtype=np.int64)  # n requested per run (0: done)
        self._finalizer: Any = None
        self.results: list[Any] = [None] * self._R

    def _initial_population(self, g: np.random.Generator) -> np.ndarray:
        n, D = self.pop_size, self.dim
        if self.params["init"] == "latinhypercube":
            from scipy.stats.qmc import LatinHypercube

            # scipy's QMC engines spawn a child of the Generator they are given, which
            # depends on its SeedSequence rather than its state; seed a fresh one from g
            child = np.random.default_rng(int(g.integers(2**63)))
            u = LatinHypercube(d=D, rng=child).random(n)
        else:
            u = g.random((n, D))
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def _start(self) -> None:
        bounds = list(zip(self.lower.tolist(), self.upper.tolist(), strict=True))
        p = self.params
        self._channels = [_Channel() for _ in range(self._R)]
        self._finalizer = weakref.finalize(self, _shutdown, self._channels)
        for r, (ch, g) in enumerate(zip(self._channels, self._rngs, strict=True)):
            kwargs = {
                "strategy": p["strategy"],
                "maxiter": self.max_iter,
                "tol": p["tol"],
                "atol": p["atol"],
                "mutation": p["mutation"],
                "recombination": p["recombination"],
                "rng": g,
                "polish": p["polish"],
                "init": self._initial_population(g),
                "updating": "deferred",
                "vectorized": True,
                "disp": False,
            }
            ch.thread = threading.Thread(
                target=ch.run, args=(bounds, kwargs), name=f"fofly-scipy-de-{r}", daemon=True
            )
            ch.thread.start()
            self._collect(r)

    def _collect(self, r: int) -> None:
        """Wait for run r's next request; record its size (0 once the solver returned)."""
        ch = self._channels[r]
        ch.wait()
        if ch.error is not None:
            err, ch.error = ch.error, None
            self.close()
            raise RuntimeError(
                f"scipy's differential_evolution failed in run {r}: {type(err).__name__}: {err}"
            ) from err
        if ch.done:
            self._sizes[r] = 0
            self.results[r] = ch.result
        else:
            self._sizes[r] = ch.request.shape[0]

    def close(self) -> None:
        """Stop the worker threads (the run cannot continue afterwards)."""
        if self._finalizer is not None:
            self._finalizer()
        self._sizes[:] = 0

    @property
    def stop(self) -> bool:
        """True once every run's solver has returned (after ``max_iter`` generations)."""
        return bool(self._channels) and not self._sizes.any()

    # -- ask / tell --------------------------------------------------------------------
    def _ask(self) -> np.ndarray:
        if not self._channels:
            self._start()
        n = int(self._sizes.max())
        X = np.empty((self._R, n, self.dim))
        for r, ch in enumerate(self._channels):
            k = int(self._sizes[r])
            if k:
                X[r, :k] = ch.request
                X[r, k:] = ch.request[-1]
            else:  # finished: re-ask its best point (padding, not counted)
                X[r] = self._best_x[r]
        return np.clip(X, self.lower, self.upper, out=X)

    def _tell(self, X: np.ndarray, F: np.ndarray) -> None:
        n = X.shape[1]
        self._told.append(np.array(F, dtype=np.float64))
        self._nfev -= n - self._sizes  # padding is not counted
        self._deliver(F)

    def _deliver(self, F: np.ndarray) -> None:
        """Hand each running solver its fitness, then wait for its next request."""
        for r, ch in enumerate(self._channels):
            k = int(self._sizes[r])
            if not k:
                continue
            if k == self.pop_size and self._calls[r] > 0:  # a generation, not the initial one
                self._gens[r] += 1
            self._calls[r] += 1
            ch.reply(np.array(F[r, :k]))
            self._collect(r)
        self.nit = int(self._gens.max())

    # -- checkpointing -------------------------------------------------------------------
    def load_state_dict(self, sd: dict[str, Any]) -> None:
        self.close()
        super().load_state_dict(sd)
        target = [g.bit_generator.state for g in self._rngs]
        told = self._told
        for g, s in zip(self._rngs, self._rng0, strict=True):
            g.bit_generator.state = s
        self._told, self._channels, self._finalizer = [], [], None
        self._gens = np.zeros(self._R, dtype=np.int64)
        self._calls = np.zeros(self._R, dtype=np.int64)
        self._sizes = np.zeros(self._R, dtype=np.int64)
        self.results = [None] * self._R
        pending = self._pending
        if told or pending is not None:
            self._start()
        for F in told:
            self._told.append(np.array(F, dtype=np.float64))
            self._deliver(np.asarray(F))
        if [g.bit_generator.state for g in self._rngs] != target:
            raise ValueError("replaying the state_dict did not reproduce its generator state")
        if pending is not None and not np.array_equal(self._ask(), pending):
            raise ValueError("replaying the state_dict did not reproduce its pending ask")
