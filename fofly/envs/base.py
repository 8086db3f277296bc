"""The problem base class: a Gymnasium env with a batched ``evaluate()``, and its vector env.

A :class:`Problem` is a box-constrained minimisation problem ``min f(x), lower <= x <= upper``.

* ``evaluate(X)``: ``X`` of shape ``(..., dim)``, numpy or torch, gives float64 fitness of
  shape ``(...)`` in the same library (and, for torch, on the same device), in one vectorised
  call.  Every call counts ``X.size // dim`` evaluations and updates the best-so-far.
* The Gymnasium face: ``action_space = Box(lower, upper, (dim,), float64)``; ``step(x)``
  evaluates one candidate and returns ``reward = -fitness``; ``info`` holds ``fitness``,
  ``best_fitness``, ``best_x`` and ``nfev``.  The observation is the best-so-far point (the
  box centre before the first evaluation).  Episodes never terminate on their own: wrap with
  ``max_episode_steps`` in ``gymnasium.make`` for a budget.
* :class:`ProblemVectorEnv` is the ``vector_entry_point`` of every registered problem: one
  problem instance evaluates the actions of all sub-envs in one batched call.

Subclasses implement the public hook :meth:`Problem.fitness` on validated float64 input
(0.1's ``_fitness`` still works until 0.3, mapped by :mod:`fofly._compat`); a plain
function becomes a problem with :meth:`Problem.from_function`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _compat
from .._arrays import is_torch
from .._box import read_bounds
from .._inbox import all_inside
from ..errors import ArgumentTypeError, ArgumentValueError

__all__ = ["CompiledFitness", "FunctionProblem", "Problem", "ProblemVectorEnv"]


class CompiledFitness(NamedTuple):
    """A problem's fitness as a compiled kernel, for an algorithm's compiled iteration.

    ``kernel(X, out, args)`` is a numba ``@njit`` function (nopython mode) that writes the
    fitness of the rows of ``X`` (``(n, dim)``, C-contiguous float64, inside the box) into
    ``out`` (``(n,)`` float64): **the same bits** as :meth:`Problem.fitness` gives for those
    rows, whatever ``n`` (a row's value must not depend on its batch), and a number (not
    NaN) for every point of the box.  ``args`` is the tuple of arrays and numbers it needs,
    passed as one argument.  See :meth:`Problem.compiled_fitness`.
    """

    kernel: Any
    args: tuple[Any, ...]


class Problem(gym.Env):
    """Base class of every fofly problem (benchmark functions, inverse kinematics).

    Parameters
    ----------
    lower, upper:
        Box bounds, float64 arrays of shape ``(dim,)`` with ``lower < upper``, finite.
    optimum:
        The known optimal value ``f*``, or ``None`` when it is unknown.
    name:
        A short human-readable name (defaults to the class name).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - Gymnasium's (instance) attribute
    #: What kind of problem this is, stated by the problem (the bench and report group and
    #: label by it; they never parse names): ``"function"`` (an unshifted benchmark function),
    #: ``"shifted"``, ``"ik"``, ``"bbob"`` or ``"custom"`` (a user's own objective).
    kind: ClassVar[str] = "custom"
    #: keyword arguments accepted by ``__init__`` (beyond ``dim``); used for clear errors
    #: on unknown ``gymnasium.make`` kwargs.
    optimum: float | None

    def __init__(
        self,
        lower: Any,
        upper: Any,
        *,
        optimum: float | None = None,
        name: str | None = None,
    ) -> None:
        lower = np.array(lower, dtype=np.float64, copy=True)
        upper = np.array(upper, dtype=np.float64, copy=True)
        if lower.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
            raise ValueError(
                f"lower and upper must be 1-D arrays of equal length, "
                f"got shapes {lower.shape} and {upper.shape}"
            )
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError("lower and upper bounds must be finite")
        if np.any(lower >= upper):
            j = int(np.argmax(lower >= upper))
            raise ValueError(
                f"lower must be < upper in every dimension; dimension {j} has "
                f"lower={float(lower[j])!r} >= upper={float(upper[j])!r}"
            )
        lower.flags.writeable = False
        upper.flags.writeable = False
        self._lower, self._upper = lower, upper
        self.optimum = None if optimum is None else float(optimum)
        self.name = name or type(self).__name__
        self.action_space = spaces.Box(lower, upper, shape=lower.shape, dtype=np.float64)
        self.observation_space = spaces.Box(lower, upper, shape=lower.shape, dtype=np.float64)
        self._torch_bounds: dict[Any, tuple[Any, Any]] = {}
        self._clear_counters()

    # -- the problem ---------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """Number of decision variables."""
        return self._lower.shape[0]

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds (read-only float64 array of shape ``(dim,)``)."""
        return self._lower

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds (read-only float64 array of shape ``(dim,)``)."""
        return self._upper

    @property
    def nfev(self) -> int:
        """Evaluations since the last ``reset()``."""
        return self._nfev

    @property
    def best_x(self) -> np.ndarray | None:
        """Best point evaluated since the last ``reset()`` (``None`` before any)."""
        return None if self._best_x is None else self._best_x.copy()

    @property
    def best_fitness(self) -> float:
        """Best fitness since the last ``reset()`` (``inf`` before any)."""
        return self._best_f

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _compat.adapt_problem(cls)  # 0.1's _fitness -> fitness, on the class itself

    def fitness(self, X: Any) -> Any:
        """The hook a subclass implements: fitness of ``X``, shape ``(..., dim)`` -> ``(...)``.

        ``X`` is already validated: float64, the right last axis, finite and inside the box;
        numpy, or a torch tensor (then return a float64 tensor on the same device).
        :meth:`evaluate` calls it and does the book-keeping.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement fitness(X)")

    def compiled_fitness(self) -> CompiledFitness | None:
        """The fitness as a compiled kernel (:class:`CompiledFitness`), or ``None``.

        The hook a problem implements to run *fused*: when an algorithm offers a compiled
        iteration (:meth:`fofly.algorithms.Algorithm.fused_iteration`),
        :func:`fofly.minimize` and the bench run whole iterations in compiled code, calling
        this kernel instead of :meth:`evaluate`; the evaluations are still counted here and
        the best-so-far kept, and the results are the same bits as the ask/tell path.
        ``None`` (the default) keeps the ask/tell path.  Return ``None`` too when the
        kernel cannot give :meth:`fitness`'s bits (another device, numba not installed, a
        subclass that changed ``fitness``).
        """
        return None

    def report_rows(self, x: Any) -> list[tuple[str, str, str, list[tuple[str, str, float]]]]:
        """What a bench report shows of a best solution ``x`` (one point, ``(dim,)``).

        Returns blocks ``(name, title, caption, [(key, label, value), ...])``, each a table
        of the report.  The default is the solution vector, labelled ``x1 .. xD``; a
        problem with a domain of its own overrides it (the IK problems report joint angles
        and pose errors).
        """
        q = np.asarray(x, dtype=np.float64).reshape(-1)
        rows = [(f"x{j + 1}", f"x{j + 1}", float(v)) for j, v in enumerate(q)]
        return [("solutions", "Best solutions", "The solution of each algorithm's best run", rows)]

    @staticmethod
    def from_function(
        f: Callable[[Any], Any],
        bounds: Any,
        *,
        vectorize: bool = True,
        optimum: float | None = None,
        name: str | None = None,
    ) -> FunctionProblem:
        """A problem (kind ``"custom"``) minimising the plain function ``f`` over ``bounds``.

        ``bounds`` is read as scipy reads it (docs/bounds.md): a
        :class:`scipy.optimize.Bounds`, or a sequence of ``(min, max)`` pairs, one per
        dimension (``[(-1, 1), (0, 2)]``: ``x0`` in ``[-1, 1]``, ``x1`` in ``[0, 2]``); the
        deprecated ``(lower, upper)`` pair of arrays is accepted where ``dim != 2``.  With
        ``vectorize=True`` (the default) ``f`` takes a batch ``X`` of shape ``(..., dim)``
        and returns ``(...)``; with ``vectorize=False`` it takes one point ``(dim,)`` and
        returns a number, and is called once per point.  ``f`` gets numpy float64 input.
        """
        return FunctionProblem(f, bounds, vectorize=vectorize, optimum=optimum, name=name)

    def evaluate(self, X: Any) -> Any:
        """Fitness of every candidate in ``X`` (shape ``(..., dim)``) in one vectorised call.

        numpy (or array-like) input gives a numpy float64 array of shape ``X.shape[:-1]``;
        a torch tensor gives a float64 tensor on the same device.  Raises ``ValueError``
        for a wrong last axis, non-numeric or non-finite input, or candidates outside the box.
        """
        X = self._validate(X)
        F = self.fitness(X)
        self._record(X, F)
        return F

    # -- validation ----------------------------------------------------------------------
    def _validate(self, X: Any) -> Any:
        if type(X) is np.ndarray and X.dtype == np.float64:  # what an algorithm asks
            self._check_shape(X)
            if not all_inside(X, self._lower, self._upper):  # one pass (fofly._inbox)
                self._raise_bad_value(X)
            return X
        if is_torch(X):
            import torch

            if X.dtype == torch.bool or X.is_complex():
                raise ValueError(f"X must be real numeric, got a tensor of dtype {X.dtype}")
            X = X.detach().to(torch.float64)
            lo, up = self._bounds_like(X)
        else:
            X = np.asarray(X)
            if X.dtype.kind not in "fiu":
                raise ValueError(
                    f"X must be a real numeric array, got dtype {X.dtype} (kind {X.dtype.kind!r})"
                )
            X = X.astype(np.float64, copy=False)
            self._check_shape(X)
            if not all_inside(X, self._lower, self._upper):  # one pass (fofly._inbox)
                self._raise_bad_value(X)
            return X
        self._check_shape(X)
        # NaN and inf fail these comparisons too; two short-circuited tests beat one `&`
        if not (bool((X >= lo).all()) and bool((X <= up).all())):
            self._raise_bad_value(X)
        return X

    def _check_shape(self, X: Any) -> None:
        if X.ndim == 0 or X.shape[-1] != self.dim:
            raise ValueError(
                f"X must have shape (..., {self.dim}) for this {self.dim}-D problem, "
                f"got shape {tuple(X.shape)}"
            )

    def _bounds_like(self, X: Any) -> tuple[Any, Any]:
        key = X.device
        if key not in self._torch_bounds:
            import torch

            self._torch_bounds[key] = (
                torch.tensor(self._lower.copy(), dtype=torch.float64, device=key),
                torch.tensor(self._upper.copy(), dtype=torch.float64, device=key),
            )
        return self._torch_bounds[key]

    def _raise_bad_value(self, X: Any) -> None:
        Xn = X.detach().cpu().numpy() if is_torch(X) else X
        bad = ~np.isfinite(Xn)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise ValueError(f"X must be finite; X{list(idx)} = {float(Xn[idx])!r}")
        out = (Xn < self._lower) | (Xn > self._upper)
        idx = tuple(int(i) for i in np.argwhere(out)[0])
        j = idx[-1]
        raise ValueError(
            f"candidate outside the box: X{list(idx)} = {float(Xn[idx])!r} is not in "
            f"[{float(self._lower[j])!r}, {float(self._upper[j])!r}] (dimension {j})"
        )

    # -- book-keeping --------------------------------------------------------------------
    def _clear_counters(self) -> None:
        self._nfev = 0
        self._best_x: np.ndarray | None = None
        self._best_f = float("inf")

    def _record(self, X: Any, F: Any) -> None:
        n = math.prod(F.shape)
        if n == 0:
            return
        self._nfev += n
        flat = F.reshape(-1)
        k = int(flat.argmin())
        fk = float(flat[k])
        if fk < self._best_f:
            self._best_f = fk
            xk = X.reshape(-1, self.dim)[k]
            self._best_x = (xk.detach().cpu().numpy() if is_torch(xk) else xk).astype(
                np.float64, copy=True
            )

    # -- the Gymnasium face --------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        if self._best_x is None:
            return (self._lower + self._upper) / 2.0
        return self._best_x.copy()

    def _info(self, fitness: float | None = None) -> dict[str, Any]:
        info: dict[str, Any] = {
            "best_fitness": self._best_f,
            "best_x": self._observation(),
            "nfev": self._nfev,
        }
        if fitness is not None:
            info["fitness"] = fitness
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Clear the evaluation counter and best-so-far; ``seed`` seeds ``np_random``."""
        super().reset(seed=seed)
        if options:
            self._apply_options(dict(options))
        self._clear_counters()
        return self._observation(), self._info()

    def _apply_options(self, options: dict[str, Any]) -> None:
        raise ValueError(f"{self.name} takes no reset options, got {sorted(options)}")

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Evaluate one candidate; reward is ``-fitness``."""
        x = np.asarray(action)
        if x.shape != (self.dim,):
            raise ValueError(f"action must have shape ({self.dim},), got {x.shape}")
        f = float(self.evaluate(x))
        return self._observation(), -f, False, False, self._info(f)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name} dim={self.dim}>"


class FunctionProblem(Problem):
    """A plain function as a problem (see :meth:`Problem.from_function`); kind ``"custom"``."""

    kind: ClassVar[str] = "custom"

    def __init__(
        self,
        f: Callable[[Any], Any],
        bounds: Any,
        *,
        vectorize: bool = True,
        optimum: float | None = None,
        name: str | None = None,
    ) -> None:
        if not callable(f):
            raise ArgumentTypeError(f"f must be callable, got {type(f).__name__}")
        if not isinstance(vectorize, bool):
            raise ArgumentTypeError(f"vectorize must be True or False, got {vectorize!r}")
        lower, upper = read_bounds(bounds, stacklevel=3)
        super().__init__(
            lower, upper, optimum=optimum, name=name or getattr(f, "__name__", "function")
        )
        self.function = f
        self.vectorize = vectorize

    def fitness(self, X: Any) -> Any:
        if is_torch(X):  # f gets numpy; the caller gets torch back, on X's device
            import torch

            return torch.as_tensor(self.fitness(X.cpu().numpy()), device=X.device)
        if self.vectorize:
            F = np.asarray(self.function(X))
        else:
            rows = X.reshape(-1, self.dim)
            F = np.array([_number(self.function(x)) for x in rows]).reshape(X.shape[:-1])
        if F.dtype.kind not in "fiu":
            raise ArgumentValueError(
                f"{self.name}: f must return real numbers, got dtype {F.dtype}"
            )
        if F.shape != X.shape[:-1]:
            raise ArgumentValueError(
                f"{self.name}: f returned shape {F.shape} for X of shape {X.shape}; a vectorised "
                f"f maps (..., dim) to (...) (pass vectorize=False for f(x) of one point)"
            )
        return F.astype(np.float64, copy=False)


def _number(v: Any) -> Any:
    a = np.asarray(v)
    if a.ndim != 0:
        raise ArgumentValueError(
            f"f must return one number per point (vectorize=False), got shape {a.shape}"
        )
    return a.item() if a.dtype.kind in "fiu" else a


class ProblemVectorEnv(VectorEnv):
    """``num_envs`` copies of one problem whose actions are evaluated in one batched call.

    Each sub-env keeps its own evaluation counter and best-so-far; ``reset()`` clears them
    (all of them, or those picked by ``options={"reset_mask": mask}``).
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}  # noqa: RUF012 - Gymnasium's

    def __init__(self, problem: Problem, num_envs: int) -> None:
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.problem = problem
        self.num_envs = int(num_envs)
        self.single_action_space = problem.action_space
        self.single_observation_space = problem.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._clear(np.ones(self.num_envs, dtype=bool))

    def _clear(self, mask: np.ndarray) -> None:
        if not hasattr(self, "_nfev"):
            self._nfev = np.zeros(self.num_envs, dtype=np.int64)
            self._best_f = np.full(self.num_envs, np.inf)
            self._best_x = np.tile(
                (self.problem.lower + self.problem.upper) / 2.0, (self.num_envs, 1)
            )
        self._nfev[mask] = 0
        self._best_f[mask] = np.inf
        self._best_x[mask] = (self.problem.lower + self.problem.upper) / 2.0

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)  # type: ignore[arg-type]  # Gymnasium takes a list too
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, bool)), dtype=bool)
        first = seed[0] if isinstance(seed, (list, tuple)) else seed
        self.problem.reset(seed=first, options=options or None)
        self._clear(mask)
        return self._best_x.copy(), self._infos()

    def step(self, actions: Any):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs, self.problem.dim):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, {self.problem.dim}), "
                f"got {actions.shape}"
            )
        F = np.asarray(self.problem.evaluate(actions), dtype=np.float64)
        self._nfev += 1
        better = F < self._best_f
        self._best_f[better] = F[better]
        self._best_x[better] = actions[better]
        infos = self._infos()
        infos["fitness"] = F
        false = np.zeros(self.num_envs, dtype=bool)
        return self._best_x.copy(), -F, false, false.copy(), infos

    def _infos(self) -> dict[str, Any]:
        return {
            "best_fitness": self._best_f.copy(),
            "best_x": self._best_x.copy(),
            "nfev": self._nfev.copy(),
        }
