"""The swarm-location machinery shared by FOA, IFOA and SFOA (docs/spec.md §2, §5, §6).

One swarm location ``(X_axis, Y_axis)`` per run; every generation ``m`` flies step around it,
``S = 1 / Dist`` (SFOA: with a quadrant sign) is the decision vector, and the swarm moves to
the generation's best fly when it improves strictly on ``f*`` ("vision").  Generation 0 (the
initial one) moves the swarm unconditionally and is iteration 0; generations 1..T are the
iterations, so a run costs ``m (T + 1)`` evaluations (docs/spec.md §9).

Each generation draws its random numbers with one generator call per run.  The swarm lives
in smell space (``S = 1 / Dist``), so these algorithms take no ``x0``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .._jit import call
from .._optional import importable
from ..errors import ArgumentValueError, check_real
from ._bounds import check_bound, clip, rule21
from .base import Algorithm, StateField

__all__ = ["SwarmFOA"]

_TINY = np.finfo(np.float64).tiny  # guards Dist = 0 (docs/spec.md §2)


def _dist(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``max(sqrt(X^2 + Y^2), tiny)`` elementwise, in one new array."""
    d = np.multiply(X, X)
    d += Y * Y
    np.sqrt(d, out=d)
    return np.maximum(d, _TINY, out=d)


class SwarmFOA(Algorithm):
    """Base of the FOA family (not registered): Pan's swarm location, smell and vision.

    Subclasses may override :meth:`_step_widths` (the step half-width of each fly) and
    :meth:`_smell` (the decision vector from the flies' coordinates).
    """

    defaults: ClassVar[dict[str, Any]] = {"bound": "clip", "zone": (0.0, 10.0), "h": 1.0}
    state_fields = (
        StateField.array("_xa", "runs", "dim"),  # X_axis
        StateField.array("_ya", "runs", "dim"),  # Y_axis
        StateField.array("_fstar", "runs"),  # f*
        StateField.scalar("_gen", "int"),  # the generation asked next (0 = the initial one)
        StateField.array("_xi", "runs", "pop_size", "dim", optional=True),  # pending flies
        StateField.array("_yi", "runs", "pop_size", "dim", optional=True),
    )

    def check_params(self, params: dict[str, Any]) -> None:
        params["bound"] = check_bound(params["bound"])
        zone = params["zone"]
        try:
            low, high = (float(v) for v in zone)
        except (TypeError, ValueError):
            raise ArgumentValueError(f"zone must be a pair (low, high), got {zone!r}") from None
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ArgumentValueError(f"zone must be finite with low < high, got {zone!r}")
        params["zone"] = (low, high)
        params["h"] = check_real(
            "h", params["h"], positive=True, expected="a positive finite number"
        )

    def _step_widths(self) -> np.ndarray:
        """Step half-width per fly, shape (m, 1): FOA's U(-h, h) for every fly."""
        return np.full((self.pop_size, 1), self.params["h"])

    def _smell(self, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """FOA's smell-concentration judgement value S = 1 / Dist (elementwise)."""
        return np.divide(1.0, _dist(X, Y), out=np.empty_like(X))

    def _shared_step(self) -> bool:
        return False

    def setup(self) -> None:
        a, b = self.params["zone"]
        zone = self.draw(lambda g: g.uniform(a, b, (2, self.dim)))  # (R, 2, D)
        self._xa = zone[:, 0].copy()
        self._ya = zone[:, 1].copy()
        self._fstar = np.full(self.runs, np.inf)
        self._gen = 0  # index of the generation asked next (0 = the initial one)
        self._xi: np.ndarray | None = None  # the pending generation's fly coordinates
        self._yi: np.ndarray | None = None

    def derive(self) -> None:
        self._widths = self._step_widths()

    def propose(self) -> np.ndarray:
        m, D = self.pop_size, self.dim
        ns = 1 if self._shared_step() else D  # one scalar per fly, or one per dimension
        nb = m * D if self.params["bound"] == "rule21" else 0
        u = self.random(2 * m * ns + nb)  # one generator call per run
        steps = u[:, : 2 * m * ns].reshape(self.runs, 2, m, ns)
        steps *= 2.0
        steps -= 1.0  # U(-1, 1)
        steps *= self._widths
        self._xi = self._xa[:, None, :] + steps[:, 0]
        self._yi = self._ya[:, None, :] + steps[:, 1]
        S = self._smell(self._xi, self._yi)
        if nb:
            return rule21(S, self.lower, self.upper, u[:, 2 * m * ns :].reshape(S.shape))
        return clip(S, self.lower, self.upper, out=S)

    def fused_iteration(self, fitness: Any) -> list[tuple[np.ndarray, np.ndarray]] | None:
        """The generation in one compiled kernel (:mod:`._foa_compiled`) and one call of the
        problem's compiled fitness: the same bits as its ask and tell.
        Offered with numba installed, for FOA's smell and SFOA's signed one (a subclass
        that changes ``propose``, ``observe`` or ``_smell`` keeps ask/tell)."""
        cls = type(self)
        signs = _FUSED_SMELLS.get(cls._smell)
        if signs is None or cls.propose is not SwarmFOA.propose:
            return None
        if cls.observe is not SwarmFOA.observe or self._gen == 0 or self._xi is not None:
            return None
        if not importable("numba"):
            return None
        from . import _foa_compiled

        m, D, R = self.pop_size, self.dim, self.runs
        ns = 1 if self._shared_step() else D
        rule = self.params["bound"] == "rule21"
        u = self.random(2 * m * ns + (m * D if rule else 0))  # what propose() draws
        X, F = np.empty((R, m, D)), np.empty((R, m))
        XI, YI = np.empty((R, m, D)), np.empty((R, m, D))
        widths = np.ascontiguousarray(self._widths[:, 0], dtype=np.float64)
        lo, up = self.lower, self.upper
        fc = _foa_compiled
        call(
            fc.swarm_flies, self._xa, self._ya, u, widths, ns, signs, rule, lo, up, up - lo,
            XI, YI, X,
        )  # fmt: skip
        call(fitness.kernel, X.reshape(R * m, D), F.reshape(R * m), fitness.args)
        call(fc.swarm_vision, self._fstar, F, XI, YI, self._xa, self._ya)
        self._gen += 1
        return [(X, F)]

    def observe(self, X: np.ndarray, F: np.ndarray) -> None:
        assert self._xi is not None and self._yi is not None  # set by propose()
        r = np.arange(self.runs)
        b = F.argmin(axis=1)
        fb = F[r, b]
        move = fb < self._fstar if self._gen > 0 else np.ones(self.runs, dtype=bool)
        self._xa[move] = self._xi[move, b[move]]
        self._ya[move] = self._yi[move, b[move]]
        self._fstar[move] = fb[move]
        self._xi = self._yi = None
        self._gen += 1  # generation 0 is the initialisation; each later one an iteration


#: the smells a compiled generation computes: ``_smell`` -> whether S carries the quadrant
#: signs (SFOA adds its own, :mod:`.sfoa`)
_FUSED_SMELLS: dict[Any, bool] = {SwarmFOA._smell: False}
