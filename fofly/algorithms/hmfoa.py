"""HMFOA: hybrid mutation FOA, Shi et al., Math. Probl. Eng. 2020 (the paper), §3.

docs/spec.md §7.  State per run: the personal bests ``Pb_1..Pb_m`` with their values and the index
``g`` of the global best.  Parameters: ``m`` and ``T`` only (``omega`` is a schedule).

* Step 1 (iteration 0): ``X_i = L + r_i * (U - L)``; ``Pb_i = X_i``; ``g = argmin``.
* Eq. 18: ``omega(t) = (1 + cos(pi (t - 1) / T)) / 2``, ``t = 1 .. T``.
* Steps 2-5, fly ``i = 1 .. m`` one after another; ``r1 != r2`` uniform from
  ``{1..m} \\ {i, g}`` (just ``\\ {i}`` when ``i = g``), ``Delta = omega (Pb_r1 - Pb_r2)``:

  - eq. 15: ``rand1 < 1 - omega`` -> eq. 16 (``X'``), else eq. 17 (``X''``);
  - eq. 16: ``rand2 < 0.5``: ``X = Pb_g + Delta``; else ``X = Pb_g * rand3 + Delta``;
  - eq. 17: ``rand4 < 0.5``: ``X = Pb_i + Delta``; else ``X = L + rand5 * (U - L)``;
  - eq. 21 (``rule21``, per component with its own ``rand6``); ``F = f(X)``;
  - eqs. 19-20, immediately: ``F <= f(Pb_g)`` -> ``g = i``; ``F <= f(Pb_i)`` -> ``Pb_i = X``
    (a ``Pb_g`` update always updates ``Pb_i`` too, so ``g`` is held as an index; on a tie
    the latest fly takes ``g``).

``update="realtime"`` (default) is the paper's per-fly update: ``ask()`` hands out one fly
per run (shape ``(runs, 1, dim)``), vectorised over runs, and the next fly sees the new
bests.  ``update="generation"`` is a generation-synchronous variant (named as such, not the
paper's): all m flies are generated from the bests at the start of the iteration and
eqs. 19-20 are applied afterwards in fly order.

Choices, each labelled:

* ``rand3`` and ``rand5`` (``"scalar"`` | ``"vector"``): **the paper's reading is the
  default, both scalar** -- one number per fly, what a bare MATLAB ``rand`` gives (the paper
  lists "rand1, rand2, rand3, rand4 and rand6" among the scalar draws and never defines
  rand5) [NUM, docs/spec.md §7].  Only this reading gives back the paper's whole Table 3
  column, f2 = 0 included (docs/spec.md §10.2): a scalar rand5 puts every restart
  ``L + rand5 (U - L)`` on the box diagonal, which holds every Table 2 optimum, and with a
  scalar rand3 as well every personal best ends on that diagonal.  This is not translation
  invariant: on a shifted function the runs end at the diagonal's best point.
  ``rand3="vector", rand5="vector"`` (a D-vector each) is the **translation-fair variant**
  (the reading of fofly 0.1): its restarts are uniform in the box; it ends near 28 on f2 and
  leaves some Ackley / Schaffer runs stalled (docs/spec.md §7's table).  In every reading
  ``Pb_g * rand3`` remains a contraction towards the origin (docs/spec.md §7, known flaws).
  The readings do *not* behave alike; the IK problem does not tell them apart.
* [INTERP] Step 1's ``g`` is the first minimiser.
* ``bound="rule21"`` (eq. 21, the paper's) by default; ``"clip"`` is an option.  A final
  clip guards floating-point round-off only.
* Randomness: all uniforms an iteration needs are drawn per run at its start, in one call
  (per fly: rand1, rand2, rand4, two for r1/r2, one D-vector serving as rand3 or rand5 --
  the two cases exclude each other; a scalar reading uses its first entry -- and the D
  rand6 of eq. 21).  ``r1, r2`` are mapped at use time, with ``g`` as it is then:
  ``a = floor(u1 K)``, ``b = floor(u2 (K - 1))``, ``b += (b >= a)`` over the ``K`` allowed
  indices in increasing order, so the pair is exactly uniform with a real-time ``g``.
* ``x0`` (optional) replaces fly 1 of Step 1 (the other flies are drawn as usual).

Evaluations: ``m (T + 1)``; needs ``m >= 4``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, cast

import numpy as np

from .._jit import call
from ..errors import check_choice
from ._bounds import check_bound, clip, rule21
from .base import Algorithm, CheckpointError, StateField

__all__ = ["HMFOA"]

UPDATES = ("realtime", "generation")
READINGS = ("scalar", "vector")
_TABLE_LIMIT = 4_000_000  # entries of the (i, g, position) -> index table (m <= 158)


def _index_table(m: int) -> np.ndarray:
    """``tab[i, g, p]``: for ``p < m - 1`` the p-th smallest index of ``{0..m-1} \\ {i, g}``
    (``m - 2`` entries when ``i != g``, ``m - 1`` when ``i == g``; padded), then ``g`` at
    ``p = m - 1`` and ``i`` at ``p = m`` (the base vector of eqs. 16-17).
    """
    i = np.arange(m)[:, None, None]
    g = np.arange(m)[None, :, None]
    p = np.arange(m - 1)[None, None, :]
    idx = _map_allowed(p, i, g, m)
    tab = np.empty((m, m, m + 1), dtype=np.int32)
    tab[..., : m - 1] = np.minimum(idx, m - 1)
    tab[..., m - 1] = np.broadcast_to(g[..., 0], (m, m))
    tab[..., m] = np.broadcast_to(i[..., 0], (m, m))
    return tab


def _map_allowed(pos: np.ndarray, i: Any, g: Any, m: int) -> np.ndarray:
    """The index at position ``pos`` of ``{0..m-1} \\ {i, g}`` (broadcasting)."""
    e1 = np.minimum(i, g)
    e2 = np.where(i == g, m, np.maximum(i, g))
    idx = pos + (pos >= e1)
    return idx + (idx >= e2)


class HMFOA(Algorithm):
    """HMFOA (docs/spec.md §7, the paper's §3); ``update``, ``rand3``, ``rand5``, ``bound``.

    Defaults are the paper's reading (``rand3="scalar"``, ``rand5="scalar"``);
    ``rand3="vector", rand5="vector"`` is the translation-fair variant.
    """

    name: ClassVar[str] = "hmfoa"
    relative_cost: ClassVar[float] = 4.0
    display_name: ClassVar[str] = "HMFOA"
    description: ClassVar[str] = "Hybrid mutation FOA: per-fly real-time bests, cosine schedule"
    paper: ClassVar[str | None] = (
        "J. Shi, Y. Mao, P. Li, G. Liu, P. Liu, X. Yang, D. Wang, Hybrid mutation fruit fly "
        "optimization algorithm for solving the inverse kinematics of a redundant robot "
        "manipulator, Math. Probl. Eng. 2020"
    )
    defaults: ClassVar[dict[str, Any]] = {
        "bound": "rule21",
        "update": "realtime",
        "rand3": "scalar",
        "rand5": "scalar",
    }
    min_pop_size: ClassVar[int] = 4
    supports_x0: ClassVar[bool] = True
    state_fields = (
        StateField.array("_pb", "runs", "pop_size", "dim"),  # personal bests
        StateField.array("_pbf", "runs", "pop_size"),  # ... and their values
        StateField.array("_g", "runs", dtype="intp"),  # index of the global best
        StateField.array("_fg", "runs"),  # its value
        StateField.scalar("_t", "int"),  # 0: Step 1 pending; then the iteration, 1..T
        StateField.scalar("_i", "int"),  # next fly of the iteration
        StateField.array("_u", "runs", "pop_size", None, optional=True),  # the uniforms
    )

    def check_params(self, params: dict[str, Any]) -> None:
        params["bound"] = check_bound(params["bound"])
        check_choice("update", params["update"], UPDATES)
        check_choice("rand3", params["rand3"], READINGS)
        check_choice("rand5", params["rand5"], READINGS)

    # -- set-up ----------------------------------------------------------------------
    def setup(self) -> None:
        R, m, D = self.runs, self.pop_size, self.dim
        self._pb = np.zeros((R, m, D))  # personal bests
        self._pbf = np.full((R, m), np.inf)
        self._g = np.zeros(R, dtype=np.intp)  # index of the global best
        self._fg = np.full(R, np.inf)
        self._t = 0  # 0: Step 1 pending; then the iteration in progress, 1..T
        self._i = 0  # next fly of the iteration
        self._u: np.ndarray | None = None  # this iteration's uniforms, (R, m, K)

    def derive(self) -> None:
        R, m, D = self.runs, self.pop_size, self.dim
        if self._u is not None and self._u.shape[2] != self._uniforms_per_fly():
            raise CheckpointError(f"state['_u'] must hold {self._uniforms_per_fly()} per fly")
        self._n3 = D if self.params["rand3"] == "vector" else 1  # width of rand3
        self._n5 = D if self.params["rand5"] == "vector" else 1  # width of rand5
        self._rule21 = self.params["bound"] == "rule21"
        self._ar = np.arange(R)
        self._off = (self._ar * m).astype(np.int32 if R * m < 2**31 else np.intp)
        self._tab = _index_table(m) if m * m * (m + 1) <= _TABLE_LIMIT else None
        self._width = self.upper - self.lower
        lo, up = self.lower, self.upper
        same = lo.min() == lo.max() and up.min() == up.max()
        self._box = (float(lo[0]), float(up[0])) if same else None
        self._entry: tuple[Any, Any] | None = None  # (fitness, its compiled iteration)
        if self._u is not None:  # a state restored mid-iteration
            self._derive()

    def _uniforms_per_fly(self) -> int:
        D = self.dim
        return 5 + D + (D if self.params["bound"] == "rule21" else 0)

    @staticmethod
    def omega(t: int, T: int) -> float:
        """Eq. 18: ``(1 + cos(pi (t - 1) / T)) / 2``."""
        return (1.0 + math.cos(math.pi * (t - 1) / T)) / 2.0

    # -- the iteration's random numbers ----------------------------------------------
    def _start_iteration(self) -> None:
        """Draw every uniform of the iteration: one call per run; ``_u`` is (R, m, K).

        Per fly: rand1, rand2, rand4, u_r1, u_r2, one D-vector ``v`` and, for rule21, the
        D rand6.  ``v`` is rand3 when eq. 16's second case is taken and rand5 when eq. 17's
        second case is taken; the two cases exclude each other, so each fly that needs one
        of them gets a fresh vector.
        """
        self._u = self.random(self.pop_size, self._uniforms_per_fly())
        self._derive()

    def _derive(self) -> None:
        """Everything the iteration needs that does not depend on the evolving bests."""
        m, R, D = self.pop_size, self.runs, self.dim
        assert self._u is not None  # drawn by the caller (_draw or a restored state)
        u = self._u.transpose(1, 0, 2)  # (m, R, K): fly-major views
        w = self.omega(self._t, self.max_iter)
        exploit = u[..., 0] < 1.0 - w  # eq. 15: eq. 16 (X') rather than eq. 17 (X'')
        contract = exploit & (u[..., 1] >= 0.5)  # eq. 16, second case: Pb_g * rand3
        restart = ~exploit & (u[..., 2] >= 0.5)  # eq. 17, second case: L + rand5 (U - L)
        v = u[..., 5 : 5 + D]
        # X = Pb_base * A + (Pb_r1 - Pb_r2) * W + C covers the four cases of eqs. 16-17
        A = np.ones((m, R, D))
        A[contract] = v[contract] if self._n3 == D else v[contract][:, :1]
        A[restart] = 0.0
        C = np.zeros((m, R, D))
        C[restart] = self.lower + (v[restart] if self._n5 == D else v[restart][:, :1]) * self._width
        self._A, self._C = A, C
        self._W = np.where(restart, 0.0, w)[..., None]
        self._rand6 = u[..., 5 + D :] if self._rule21 else None
        # table positions of (r1, r2, base): r1 != r2 among the K allowed indices (K = m - 2
        # when i != g, m - 1 when i == g), then the base Pb_g (eq. 16) or Pb_i (eq. 17)
        ua, ub = u[..., 3], u[..., 4]
        base = np.where(exploit, m - 1, m)[:, None, :]
        # (m, 3, R): per fly, the table positions of r1, r2 and the base vector
        self._pos = np.concatenate([self._pair(ua, ub, m - 2), base], axis=1)  # i != g
        self._pos_eq = np.concatenate([self._pair(ua, ub, m - 1), base], axis=1)  # i == g
        self._any_restart: list[bool] = cast(list[bool], restart.any(axis=1).tolist())

    @staticmethod
    def _pair(ua: np.ndarray, ub: np.ndarray, K: int) -> np.ndarray:
        """Uniform ordered pair of distinct positions in ``0..K-1``: (m, 2, R) from (m, R)."""
        a = np.minimum((ua * K).astype(np.intp), K - 1)
        b = np.minimum((ub * (K - 1)).astype(np.intp), K - 2)
        b += b >= a
        return np.stack([a, b], axis=1)

    # -- ask / tell ------------------------------------------------------------------
    def propose(self) -> np.ndarray:
        if self._t == 0:  # Step 1
            u = self.random(self.pop_size, self.dim)
            X = clip(self.lower + u * self._width, self.lower, self.upper)  # round-off
            if self.x0 is not None:
                X[:, 0] = self.x0
            return X
        if self._u is None:
            self._start_iteration()
        if self.params["update"] == "generation":
            return self._generation()
        return self._fly(self._i)[:, None, :]

    def _fly(self, i: int) -> np.ndarray:
        """Candidate of fly i in every run (R, D), from the bests as they are now."""
        m, g = self.pop_size, self._g
        pos = self._pos[i]
        eq = g == i
        if eq.any():  # fly i holds the global best: only i is excluded, K = m - 1
            pos = np.where(eq, self._pos_eq[i], pos)
        if self._tab is not None:
            r = self._tab[i][g, pos]  # (3, R): r1, r2, base
        else:
            r = np.where(pos < m - 1, _map_allowed(pos, i, g, m), np.where(pos == m, i, g))
        r += self._off
        T = np.take(self._pb.reshape(-1, self.dim), r, axis=0)  # (3, R, D)
        X = np.subtract(T[0], T[1])
        X *= self._W[i]  # Delta = omega (Pb_r1 - Pb_r2), or 0 for a restart
        T[2] *= self._A[i]  # Pb_g, Pb_g * rand3, Pb_i, or 0 for a restart
        X += T[2]
        if self._any_restart[i]:
            X += self._C[i]  # L + rand5 (U - L) for a restart, else 0
        return self._bound(X, i)

    def _bound(self, X: np.ndarray, i: int) -> np.ndarray:
        """Eq. 21 (or clip) on the (R, D) rows, with fly i's rand6."""
        if self._box is not None and X.min() >= self._box[0] and X.max() <= self._box[1]:
            return X  # all inside (a cheap test when every dimension has the same bounds)
        if self._rand6 is None:
            return clip(X, self.lower, self.upper, out=X)
        return rule21(X, self.lower, self.upper, self._rand6[i], self._width)

    def fused_iteration(self, fitness: Any) -> tuple[np.ndarray, np.ndarray] | None:
        """The real-time iteration in one compiled kernel (:mod:`._hmfoa_compiled`), calling
        the problem's compiled fitness fly after fly: the same bits as its 60 asks and tells.
        Offered with ``update="realtime"``, numba installed and ``pop_size <= 158``."""
        from . import _hmfoa_compiled

        run = _hmfoa_compiled.kernel()
        if run is None or self.params["update"] != "realtime" or self._tab is None:
            return None
        if self._t == 0 or self._i != 0 or self._u is not None:
            return None  # not at the start of an iteration
        m, R, D = self.pop_size, self.runs, self.dim
        u = self.random(m, self._uniforms_per_fly())  # what _start_iteration() draws
        X, F = np.empty((m, R, D)), np.empty((m, R))
        w = self.omega(self._t, self.max_iter)
        args = (
            self._pb, self._pbf, self._g, self._fg, self._tab, u, w, self._n3 == D,
            self._n5 == D, self.lower, self.upper, self._width, self._rule21,
            fitness.kernel, fitness.args, np.empty((R, D)), np.empty(R), X, F,
        )  # fmt: skip
        if self._entry is None or self._entry[0] is not fitness:  # the same types after
            self._entry = (fitness, _hmfoa_compiled.entry(args))
        call(self._entry[1], *args)
        self._t += 1  # Step 5: the iteration is complete
        self._i = 0
        self._u = None
        return X, F

    def _generation(self) -> np.ndarray:
        """All flies of the iteration from the bests at its start (update="generation")."""
        m = self.pop_size
        return np.stack([self._fly(i) for i in range(m)], axis=1)

    def observe(self, X: np.ndarray, F: np.ndarray) -> bool:
        if self._t == 0:  # Step 1 (the initialisation)
            self._pb[:] = X
            self._pbf[:] = F
            self._g = F.argmin(axis=1)
            self._fg = F[self._ar, self._g]
            self._t = 1
            return False
        if self.params["update"] == "generation":
            for i in range(self.pop_size):
                self._update(i, X[:, i], F[:, i])
            self._i = self.pop_size
        else:
            self._update(self._i, X[:, 0], F[:, 0])
            self._i += 1
        if self._i < self.pop_size:
            return False
        self._t += 1  # Step 5: the iteration is complete
        self._i = 0
        self._u = None
        return True

    def _update(self, i: int, x: np.ndarray, f: np.ndarray) -> None:
        """Eqs. 19-20 for fly i in every run."""
        to_g = f <= self._fg  # eq. 19
        if to_g.any():
            np.copyto(self._g, i, where=to_g)
            np.copyto(self._fg, f, where=to_g)
        pbf = self._pbf[:, i]
        better = f <= pbf  # eq. 20
        if better.any():
            np.copyto(self._pb[:, i], x, where=better[:, None])
            np.copyto(pbf, f, where=better)
