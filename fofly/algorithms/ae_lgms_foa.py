"""AE-LGMS-FOA: Darvish & Ebrahimzadeh, IEEE Trans. Antennas Propag. 66(4) (2018) 1756-1766.

docs/spec.md §4.  [RECON]: only the abstract was available ("a new search engine to enhance the
efficiency ... during high-dimensional problems"); "AE" = average engine.  Parameters (seed
§4.1): ``p = 0.005``, ``omega0 = 1``, ``n = 10``, and 80 % of the best population builds
``X_Av``.  The reconstruction below matches the paper's Table 3 on all eight functions within
a factor of about 3 [NUM].

* [INTERP] ``p`` is LGMS's start scale renamed; ``n`` is the exponent of a new schedule
  replacing ``alpha^t``.
* Start (as LGMS-FOA, incumbent): ``X_axis = bound(p * (L + (U - L) * r))``, ``f* = f(X_axis)``.
* [RECON] generation ``t = 0 .. T``: ``omega_t = omega0 * (1 - t / T)^n`` (``omega_T = 0``);
  flies ``X_i = bound(X_axis + omega_t * (L + (U - L) * r_i))``; then the average engine:
  ``X_Av`` = mean of the ``k = round(elite * flies)`` best flies (48 for m = 60), evaluated
  as one extra candidate (a second ask of one point per run); the generation's candidate is
  the best fly if ``F_best <= F_Av``, else ``X_Av``; it replaces the incumbent if strictly
  better than ``f*``.
* ``X_Av`` is a mean of in-box points, hence in the box; a clip guards round-off only.
* ``match_budget=True`` generates ``m - 1`` flies so that a generation costs exactly ``m``
  evaluations (the spec's budget-matched variant); default ``False`` (``m`` flies + ``X_Av``).
* ``start="best-fly"`` (as LGMS-FOA's option) is offered for symmetry [INTERP]; ``x0``
  (optional) replaces the random start point, as in LGMS-FOA.

Evaluations: ``1 + (m + 1)(T + 1)`` (``1 + m (T + 1)`` with ``match_budget=True``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .._jit import call
from ..errors import ArgumentValueError, check_bool, check_real
from ._bounds import clip
from .base import StateField
from .lgms_foa import IncumbentSwarm

__all__ = ["AELGMSFOA"]


class AELGMSFOA(IncumbentSwarm):
    """AE-LGMS-FOA, reconstructed (docs/spec.md §4); ``p``, ``omega0``, ``n``, ``elite``, ..."""

    name: ClassVar[str] = "ae-lgms-foa"
    display_name: ClassVar[str] = "AE-LGMS-FOA"
    description: ClassVar[str] = (
        "LGMS-FOA with an average engine over the elite flies (reconstructed)"
    )
    paper: ClassVar[str | None] = (
        "A. Darvish, A. Ebrahimzadeh, Improved fruit-fly optimization algorithm and its "
        "applications in antenna arrays synthesis, IEEE Trans. Antennas Propag. 66(4) (2018) "
        "1756-1766"
    )
    defaults: ClassVar[dict[str, Any]] = {
        "p": 0.005,
        "omega0": 1.0,
        "n": 10.0,
        "elite": 0.8,
        "bound": "clip",
        "start": "incumbent",
        "match_budget": False,
    }
    _scale_param: ClassVar[str] = "p"
    state_fields = (
        *IncumbentSwarm.state_fields,
        StateField.array("_gx", "runs", "dim", optional=True),  # the generation's best fly
        StateField.array("_gf", "runs", optional=True),  # ... and its value
        StateField.array("_avg", "runs", "dim", optional=True),  # the pending X_Av
    )

    def check_params(self, params: dict[str, Any]) -> None:
        super().check_params(params)
        params["n"] = check_real(
            "n", params["n"], positive=True, expected="a positive finite number"
        )
        params["elite"] = check_real(
            "elite", params["elite"], positive=True, maximum=1.0, expected="a fraction in (0, 1]"
        )
        params["match_budget"] = check_bool("match_budget", params["match_budget"])
        if params["match_budget"] and self.pop_size < 2:
            raise ArgumentValueError("match_budget=True needs pop_size >= 2 (m - 1 flies + X_Av)")

    def setup(self) -> None:
        super().setup()
        self._gx: np.ndarray | None = None  # the pending generation's best fly (R, D)
        self._gf: np.ndarray | None = None  # ... and its value (R,)
        self._avg: np.ndarray | None = None  # the pending X_Av (R, D)

    def _init_tells_for(self, incumbent: bool) -> int:
        return 3 if incumbent else 2  # (start,) flies of generation 0, X_Av of generation 0

    def iterations_for(self, max_evals: int) -> int:
        """``1 + (m + 1)(T + 1)`` evaluations (``1 + m (T + 1)`` with ``match_budget``): the
        largest ``T`` within ``max_evals``."""
        per = self.pop_size if self.params["match_budget"] else self.pop_size + 1
        return max(1, (max_evals - 1) // per - 1)

    def derive(self) -> None:
        self._nflies = self.pop_size - 1 if self.params["match_budget"] else self.pop_size
        self._k = max(1, round(self.params["elite"] * self._nflies))

    def _omega(self, t: int) -> float:
        """``omega_t = omega0 * (1 - t / T)^n`` [RECON]."""
        return self.params["omega0"] * (1.0 - t / self.max_iter) ** self.params["n"]

    def propose(self) -> np.ndarray:
        if self._phase == "average":
            assert self._avg is not None  # set when the flies were told
            return self._avg[:, None, :]
        if self._phase == "start":
            return super().propose()
        return self._flies(self._nflies)

    def fused_iteration(self, fitness: Any) -> list[tuple[np.ndarray, np.ndarray]] | None:
        """The generation in one compiled kernel (:mod:`._foa_compiled`): the
        flies, their fitness, ``X_Av`` and its fitness, the candidate and the vision -- the
        same bits as its two asks and tells.  Offered with numba installed."""
        if not self._fused_ready(AELGMSFOA) or self._avg is not None:
            return None
        from . import _foa_compiled

        k, D, R = self._nflies, self.dim, self.runs
        rule = self.params["bound"] == "rule21"
        u = self.random(2 * k * D if rule else k * D)  # what _flies() draws
        X, F = np.empty((R, k, D)), np.empty((R, k))
        Xa, Fa = np.empty((R, D)), np.empty(R)
        lo, up, fc = self.lower, self.upper, _foa_compiled
        call(fc.flies, self._xa, u, float(self._omega(self._gen)), rule, lo, up, up - lo, X)
        call(fitness.kernel, X.reshape(R * k, D), F.reshape(R * k), fitness.args)
        best = np.empty(R, dtype=np.intp)
        call(fc.elite_mean, F, X, self._k, lo, up, Xa, best)
        call(fitness.kernel, Xa, Fa, fitness.args)
        call(fc.averaged_vision, self._fstar, F, X, best, Fa, Xa, self._xa)
        self._end_generation()
        return [(X, F), (Xa[:, None, :], Fa[:, None])]

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool:
        if self._phase == "start":
            return super().observe(X, F)
        r = np.arange(self.runs)
        if self._phase == "flies":
            order = np.argsort(F, axis=1, kind="stable")
            best = order[:, 0]
            self._gx = X[r, best].copy()
            self._gf = F[r, best].copy()
            elite = np.take_along_axis(X, order[:, : self._k, None], axis=1)
            self._avg = clip(elite.mean(axis=1), self.lower, self.upper)
            self._phase = "average"
            return False  # the generation ends with X_Av's evaluation
        # the average engine's point has been evaluated: pick the generation's candidate
        assert self._gx is not None and self._gf is not None  # set in the flies phase
        fav = F[:, 0]
        use_fly = self._gf <= fav
        cand = np.where(use_fly[:, None], self._gx, X[:, 0])
        fc = np.where(use_fly, self._gf, fav)
        self._accept(cand[:, None, :], fc[:, None])
        self._gx = self._gf = self._avg = None
        self._end_generation()
        return True
