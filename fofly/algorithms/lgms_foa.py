"""LGMS-FOA: Shan, Cao, Dong, Math. Probl. Eng. 2013, Article ID 108768.

docs/spec.md §3.  "Linear generation mechanism of candidate solution": the decision vector is the
fly's position itself (``S = X``), no Y axis, no distance.  Parameters (the paper's §4.1):
``omega0 = 1``, ``alpha = 0.95``, ``n = 0.005``.

* Initialisation: ``X_axis = n * (L + (U - L) * r)``, ``r ~ U(0, 1)^D``; with
  ``start="incumbent"`` (default) it is evaluated and kept as the incumbent ``f*``.
* Generation ``t = 0 .. T``: ``omega_t = omega0 * alpha^t``;
  ``X_i = bound(X_axis + omega_t * (L + (U - L) * r_i))``, ``F_i = f(X_i)``;
  ``b = argmin F``; if ``F_b < f*`` (strict) the swarm moves to fly b.

Choices, each labelled:

* [NUM] the exponent of alpha is the iteration index t (LGMSFOA.m uses the evaluation count,
  which collapses omega after one generation and does not match the paper).
* [NUM] ``start="incumbent"`` keeps the near-origin start as the incumbent and reproduces the
  paper's numbers; ``start="best-fly"`` is LGMSFOA.m's: the start point is not evaluated and
  the swarm jumps unconditionally to the best fly of generation 0 [INTERP: no evaluation of
  the start point, so that mode costs ``m (T + 1)``].
* [INTERP] per-dimension ``r`` (LGMSFOA.m draws one scalar).
* [INTERP] the original has no bounds: ``bound="clip"`` (default) or ``"rule21"`` (eq. 21),
  applied to the flies and, [INTERP], to the start point (which lies outside a box that
  does not contain the origin region ``n * [L, U]``).

``x0`` (optional) replaces the random start point (evaluated as the incumbent with
``start="incumbent"``; the swarm location without evaluation with ``"best-fly"``).

Evaluations: ``1 + m (T + 1)`` with the incumbent start (the incumbent and generation 0 are
iteration 0).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .._jit import call
from .._optional import importable
from ..errors import ArgumentValueError, check_choice, check_real
from ._bounds import check_bound, clip, rule21
from .base import Algorithm, StateField

__all__ = ["LGMSFOA", "STARTS", "IncumbentSwarm"]

STARTS = ("incumbent", "best-fly")


class IncumbentSwarm(Algorithm):
    """Shared machinery of LGMS-FOA and AE-LGMS-FOA (not registered).

    State: the swarm location ``X_axis`` (the incumbent) and its value ``f*`` per run, the
    index of the next generation, and the pending generation while it is being evaluated.
    Subclasses define :meth:`_omega` and the name of the start-scale parameter.
    """

    _scale_param: ClassVar[str] = "n"
    supports_x0: ClassVar[bool] = True
    state_fields: ClassVar[tuple[StateField, ...]] = (
        StateField.array("_xa", "runs", "dim"),  # X_axis, the incumbent
        StateField.array("_fstar", "runs"),  # f*
        StateField.scalar("_gen", "int"),  # -1: the start point is asked next; then 0..T
        StateField.scalar("_phase", "str", choices=("start", "flies", "average")),
    )

    def check_params(self, params: dict[str, Any]) -> None:
        params["bound"] = check_bound(params["bound"])
        check_choice("start", params["start"], STARTS)
        scale = self._scale_param
        params[scale] = check_real(
            scale, params[scale], positive=True, expected="a positive finite number"
        )
        params["omega0"] = check_real(
            "omega0", params["omega0"], positive=True, expected="a positive finite number"
        )

    def _omega(self, t: int) -> float:
        raise NotImplementedError

    def setup(self) -> None:
        incumbent = self.params["start"] == "incumbent"
        self.init_tells = self._init_tells_for(incumbent)
        self._xa = np.zeros((self.runs, self.dim))
        self._fstar = np.full(self.runs, np.inf)
        # _gen = -1: the start point is asked next; then generations 0..T
        self._gen = -1
        self._phase = "start"

    def _init_tells_for(self, incumbent: bool) -> int:
        return 2 if incumbent else 1

    def iterations_for(self, max_evals: int) -> int:
        """``1 + m (T + 1)`` evaluations: the largest ``T`` within ``max_evals``."""
        return max(1, (max_evals - 1) // self.pop_size - 1)

    def _bound(self, X: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        if u is None:
            return clip(X, self.lower, self.upper, out=X)
        return rule21(X, self.lower, self.upper, u.reshape(X.shape))

    def _start_point(self) -> np.ndarray:
        """``X_axis = scale * (L + (U - L) * r)``, bounded: shape (R, D); or ``x0`` if given."""
        if self.x0 is not None:
            return self.x0.copy()
        D = self.dim
        u = self.random(2 * D if self.params["bound"] == "rule21" else D)
        X = self.params[self._scale_param] * (self.lower + (self.upper - self.lower) * u[:, :D])
        return self._bound(X, u[:, D:] if u.shape[1] > D else None)

    def _flies(self, k: int) -> np.ndarray:
        """Generation ``self._gen``: k flies ``bound(X_axis + omega_t (L + (U - L) r))``."""
        D = self.dim
        rule = self.params["bound"] == "rule21"
        u = self.random(2 * k * D if rule else k * D)
        r = u[:, : k * D].reshape(self.runs, k, D)
        r *= self.upper - self.lower
        r += self.lower
        r *= self._omega(self._gen)
        r += self._xa[:, None, :]
        return self._bound(r, u[:, k * D :] if rule else None)

    def propose(self) -> np.ndarray:
        if self._phase == "start":
            self._xa = self._start_point()
            if self.params["start"] == "incumbent":
                return self._xa[:, None, :]
            self._phase, self._gen = "flies", 0  # best-fly start: the point is not evaluated
        return self._flies(self.pop_size)

    def _fused_ready(self, cls: type) -> bool:
        """Whether a compiled generation may stand for this class's asks and tells: the
        methods it mirrors are ``cls``'s own, the run is between generations, numba imports."""
        own = type(self)
        for name in ("propose", "observe", "_flies", "_bound", "_accept", "_end_generation"):
            if getattr(own, name) is not getattr(cls, name):
                return False
        return self._phase == "flies" and self._gen > 0 and importable("numba")

    def fused_iteration(self, fitness: Any) -> list[tuple[np.ndarray, np.ndarray]] | None:
        """The generation in one compiled kernel (:mod:`._foa_compiled`) and one call of
        the problem's compiled fitness: the same bits as its ask and tell.
        Offered with numba installed (AE-LGMS-FOA offers its own)."""
        if not self._fused_ready(IncumbentSwarm):
            return None
        from . import _foa_compiled

        k, D, R = self.pop_size, self.dim, self.runs
        rule = self.params["bound"] == "rule21"
        u = self.random(2 * k * D if rule else k * D)  # what _flies() draws
        X, F = np.empty((R, k, D)), np.empty((R, k))
        lo, up = self.lower, self.upper
        omega = float(self._omega(self._gen))
        call(_foa_compiled.flies, self._xa, u, omega, rule, lo, up, up - lo, X)
        call(fitness.kernel, X.reshape(R * k, D), F.reshape(R * k), fitness.args)
        call(_foa_compiled.vision, self._fstar, F, X, self._xa)
        self._end_generation()
        return [(X, F)]

    def _accept(self, X: np.ndarray, F: np.ndarray) -> None:
        """Vision: move to the best of ``X`` (R, n, D) if it is strictly better than f*."""
        r = np.arange(self.runs)
        b = F.argmin(axis=1)
        fb = F[r, b]
        if self._gen == 0 and self.params["start"] == "best-fly":
            move = np.ones(self.runs, dtype=bool)
        else:
            move = fb < self._fstar
        self._xa[move] = X[move, b[move]]
        self._fstar[move] = fb[move]

    def _end_generation(self) -> None:
        self._gen += 1  # generation 0 ends the initialisation; each later one an iteration
        self._phase = "flies"

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool:
        if self._phase == "start":  # the incumbent start point (part of the initialisation)
            self._fstar = F[:, 0].copy()
            self._phase, self._gen = "flies", 0
            return False
        self._accept(X, F)
        self._end_generation()
        return True


class LGMSFOA(IncumbentSwarm):
    """LGMS-FOA (docs/spec.md §3); ``omega0``, ``alpha``, ``n``, ``bound``, ``start``."""

    name: ClassVar[str] = "lgms-foa"
    display_name: ClassVar[str] = "LGMS-FOA"
    description: ClassVar[str] = (
        "FOA with a linear generation mechanism: S = X, step omega0 alpha^t"
    )
    paper: ClassVar[str | None] = (
        "D. Shan, G. Cao, H. Dong, LGMS-FOA: an improved fruit fly optimization algorithm for "
        "solving optimization problems, Math. Probl. Eng. 2013, Article ID 108768"
    )
    defaults: ClassVar[dict[str, Any]] = {
        "omega0": 1.0,
        "alpha": 0.95,
        "n": 0.005,
        "bound": "clip",
        "start": "incumbent",
    }

    def check_params(self, params: dict[str, Any]) -> None:
        super().check_params(params)
        decay = "in (0, 1) (a decay)"
        params["alpha"] = check_real("alpha", params["alpha"], positive=True, expected=decay)
        if params["alpha"] >= 1:
            raise ArgumentValueError(f"alpha must be {decay}, got {params['alpha']!r}")

    def _omega(self, t: int) -> float:
        """``omega_t = omega0 * alpha^t`` (t = the iteration index)."""
        return self.params["omega0"] * self.params["alpha"] ** t
