"""The 8 benchmark functions of the HMFOA paper's Table 2, plus shifted/rotated forms.

Each function is written once against the array-API namespace ``xp`` (numpy itself, or
``array_api_compat.torch``), so numpy and torch inputs run the same expression; torch
stays on its device.  Search spaces and optima are Table 2's; any ``dim >= 2`` works
(default 30, the paper's D).

Notes on the printed formulas (Table 2 of the paper; docs/problems.md):

* f4 is Schwefel 2.22, ``sum|x_i| + prod|x_i|``: the absolute-value bars were lost in print.
  Where the product could leave float64's normal range (large D: ``10^1000`` overflowed to
  inf at D = 1000, and NaN with a zero factor), it is computed in log space and saturates at
  the largest float64; elsewhere it is the plain product (values at D = 30 are unchanged).
* f8 is the expanded Schaffer F6 over the cyclic pairs (x1,x2), ..., (xD,x1) with
  ``g(x, y) = 0.5 + (sin^2(sqrt(x^2+y^2)) - 0.5) / (1 + 0.001 (x^2+y^2))^2``; the paper prints
  the square over the whole fraction, for which the value at the origin is not 0.

The shifted form ``f(R (x - o))`` (``Shifted<Name>-v0``) moves the optimum off the origin so
that an optimiser's bias towards 0 shows (docs/spec.md §10.1): ``o_j ~ U(0.2 L_j,
0.2 U_j)`` drawn from ``shift_seed`` and stored on the env as ``shift``; ``rotate=True``
adds a random rotation ``R`` (Haar-distributed, from the same seed) stored as ``rotation``.
``rotate`` must be a bool, and a ``shift`` whose minimiser ``x_opt`` leaves the box is refused
(the optimum 0 would be unreachable).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._optional import importable
from .._seeding import data_generator
from ..errors import (
    ArgumentTypeError,
    ArgumentValueError,
    check_bool,
    check_int,
    refuse_unknown_kwargs,
)
from .base import CompiledFitness, Problem, is_torch

__all__ = [
    "FUNCTIONS",
    "Ackley",
    "BenchmarkFunction",
    "Griewank",
    "Rastrigin",
    "Rosenbrock",
    "Schaffer",
    "Schwefel12",
    "Schwefel222",
    "ShiftedFunction",
    "Sphere",
]


def _namespace(X: Any) -> Any:
    if is_torch(X):
        from array_api_compat import torch as xp_torch

        return xp_torch
    return np


# -- the formulas (X: float64, shape (..., D)) -----------------------------------------------
def _sphere(X, xp):
    return xp.sum(X * X, axis=-1)


def _rosenbrock(X, xp):
    a, b = X[..., :-1], X[..., 1:]
    return xp.sum(100.0 * (b - a * a) ** 2 + (1.0 - a) ** 2, axis=-1)


def _schwefel12(X, xp):
    c = xp.cumulative_sum(X, axis=-1)
    return xp.sum(c * c, axis=-1)


#: ``e^700``: a product whose factors' logs sum (positive ones, and negative ones, apart) to
#: less than this in magnitude never leaves float64's normal range (``e^±708``), whatever
#: order the reduction multiplies in.
_LOG_SAFE = 700.0
_LOG_MAX = math.log(np.finfo(np.float64).max)
_FLOAT_MAX = float(np.finfo(np.float64).max)


def _schwefel222(X, xp):
    """``sum|x_i| + prod|x_i|``; the product is taken in log space, saturated at the largest
    float64, for the rows whose running product could overflow or underflow (e.g. D = 1000,
    where ``10^1000`` overflowed to inf, and inf times a zero gave NaN); elsewhere it is the
    plain product (so D <= 30 values are unchanged, bit for bit)."""
    A = xp.abs(X)
    # numpy: log 0 = -inf (a zero factor: the product is 0) and an overflowing plain product
    # (replaced below) are expected, not warned about
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        logA = xp.log(A)
        up = xp.sum(xp.where(logA > 0.0, logA, 0.0), axis=-1)
        down = xp.sum(xp.where(logA < 0.0, logA, 0.0), axis=-1)
        L = up + down
        via_logs = xp.where(L > _LOG_MAX, _FLOAT_MAX, xp.exp(xp.minimum(L, _LOG_MAX)))
        risky = (up > _LOG_SAFE) | (down < -_LOG_SAFE)
        P = xp.where(risky, via_logs, xp.prod(A, axis=-1))
    return xp.sum(A, axis=-1) + P


def _griewank(X, xp):
    d = X.shape[-1]
    i = xp.arange(1, d + 1, dtype=xp.float64, **_device_kw(X))
    return xp.sum(X * X, axis=-1) / 4000.0 - xp.prod(xp.cos(X / xp.sqrt(i)), axis=-1) + 1.0


def _rastrigin(X, xp):
    return xp.sum(X * X - 10.0 * xp.cos(2.0 * math.pi * X) + 10.0, axis=-1)


def _ackley(X, xp):
    d = X.shape[-1]
    a = -20.0 * xp.exp(-0.2 * xp.sqrt(xp.sum(X * X, axis=-1) / d))
    b = xp.exp(xp.sum(xp.cos(2.0 * math.pi * X), axis=-1) / d)
    return a - b + 20.0 + math.e


def _schaffer(X, xp):
    Y = xp.roll(X, -1, axis=-1)
    r2 = X * X + Y * Y
    s = xp.sin(xp.sqrt(r2))
    return xp.sum(0.5 + (s * s - 0.5) / (1.0 + 0.001 * r2) ** 2, axis=-1)


def _device_kw(X: Any) -> dict[str, Any]:
    return {"device": X.device} if is_torch(X) else {}


@dataclass(frozen=True)
class _Spec:
    key: str  # f1..f8 in the paper
    name: str
    formula: Callable[[Any, Any], Any]
    bound: float  # search space [-bound, bound]^D
    argmin: float  # every coordinate of the minimiser


FUNCTIONS: dict[str, _Spec] = {
    s.name: s
    for s in (
        _Spec("f1", "Sphere", _sphere, 100.0, 0.0),
        _Spec("f2", "Rosenbrock", _rosenbrock, 30.0, 1.0),
        _Spec("f3", "Schwefel12", _schwefel12, 100.0, 0.0),
        _Spec("f4", "Schwefel222", _schwefel222, 10.0, 0.0),
        _Spec("f5", "Griewank", _griewank, 600.0, 0.0),
        _Spec("f6", "Rastrigin", _rastrigin, 5.12, 0.0),
        _Spec("f7", "Ackley", _ackley, 100.0, 0.0),
        _Spec("f8", "Schaffer", _schaffer, 100.0, 0.0),
    )
}
"""Table 2 of the paper, by env name: paper key, formula, search space, minimiser."""


def _compiled(spec: _Spec, problem: Problem, shift: np.ndarray | None) -> CompiledFitness | None:
    """The compiled kernel of ``spec`` on ``problem``'s box (:mod:`._functions_compiled`),
    offset by ``shift`` if given, or ``None`` (no numba, no kernel for this function, or
    the kernel does not give the formula's bits on this machine)."""
    if not importable("numba"):
        return None
    from . import _functions_compiled as fc

    if spec.name not in fc.CODES:
        return None
    code = fc.CODES.index(spec.name)
    if not fc.offered(code, spec.formula, problem.lower, problem.upper):
        return None
    o = np.zeros(problem.dim) if shift is None else np.array(shift, dtype=np.float64)
    return CompiledFitness(fc.fitness, (code, o, shift is not None))


def _check_function(function: Any) -> _Spec:
    if not isinstance(function, str):
        raise ArgumentTypeError(
            f"function must be a str, one of {', '.join(FUNCTIONS)}; got {function!r:.80}"
        )
    if function not in FUNCTIONS:
        raise ArgumentValueError(
            f"unknown function {function!r:.80}; known: {', '.join(FUNCTIONS)}"
        )
    return FUNCTIONS[function]


def _check_render_mode(name: str, render_mode: Any) -> None:
    if render_mode is not None:
        raise ArgumentValueError(f"{name} does not render: render_mode must be None")


class BenchmarkFunction(Problem):
    """One of Table 2's functions on its search space ``[-b, b]^dim``; optimum 0.

    ``BenchmarkFunction(function="Sphere", dim=30)`` (the entry point of every
    ``fofly/<Name>-v0``, with ``function`` in the spec's kwargs), or one of the named
    subclasses, ``Sphere(dim=30)``, which fix ``function``.
    """

    #: the Table 2 entry: set by a named subclass, else chosen by ``function=``
    definition: _Spec
    kind: ClassVar[str] = "function"

    def __new__(cls, *args: Any, **kwargs: Any) -> BenchmarkFunction:
        # an env's entry point: an unknown make kwarg is refused naming the accepted ones
        refuse_unknown_kwargs(cls.__name__, cls.__init__, kwargs)
        return super().__new__(cls)

    def __init__(
        self, dim: int = 30, *, function: str | None = None, render_mode: str | None = None
    ) -> None:
        fixed = getattr(type(self), "definition", None)
        if function is not None:
            spec = _check_function(function)
            if fixed is not None and fixed is not spec:
                raise ArgumentValueError(f"{type(self).__name__} is {fixed.name}, not {function}")
            self.definition = spec
        elif fixed is None:
            raise ArgumentTypeError(
                f"{type(self).__name__} needs function=, one of {', '.join(FUNCTIONS)}"
            )
        _check_render_mode(self.definition.name, render_mode)
        dim = check_int("dim", dim, minimum=2, expected=">= 2")
        b = self.definition.bound
        super().__init__(np.full(dim, -b), np.full(dim, b), optimum=0.0, name=self.definition.name)

    @property
    def paper_key(self) -> str:
        """The function's label in the paper (``"f1"`` ... ``"f8"``)."""
        return self.definition.key

    @property
    def x_opt(self) -> np.ndarray:
        """The minimiser (``optimum == evaluate(x_opt)``)."""
        return np.full(self.dim, self.definition.argmin)

    def fitness(self, X: Any) -> Any:
        return self.definition.formula(X, _namespace(X))

    def compiled_fitness(self) -> CompiledFitness | None:
        """The function as a compiled kernel with :meth:`fitness`'s bits (a fused run), or
        ``None``: offered with numba installed for Sphere, Rosenbrock, Schwefel 1.2,
        Griewank, Rastrigin and Schaffer; Schwefel 2.22 and Ackley stay on the numpy path
        (numpy's own SIMD ``exp``/``log`` give other bits than the C library's)."""
        if type(self).fitness is not BenchmarkFunction.fitness:
            return None  # a subclass that changed the formula
        return _compiled(self.definition, self, None)


class Sphere(BenchmarkFunction):
    """f1: sum x_i^2 on [-100, 100]^D."""

    definition = FUNCTIONS["Sphere"]


class Rosenbrock(BenchmarkFunction):
    """f2: sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2 on [-30, 30]^D; minimiser (1, ..., 1)."""

    definition = FUNCTIONS["Rosenbrock"]


class Schwefel12(BenchmarkFunction):
    """f3 (Schwefel 1.2): sum_i (sum_{k<=i} x_k)^2 on [-100, 100]^D."""

    definition = FUNCTIONS["Schwefel12"]


class Schwefel222(BenchmarkFunction):
    """f4 (Schwefel 2.22): sum |x_i| + prod |x_i| on [-10, 10]^D."""

    definition = FUNCTIONS["Schwefel222"]


class Griewank(BenchmarkFunction):
    """f5: sum x_i^2 / 4000 - prod cos(x_i / sqrt(i)) + 1 on [-600, 600]^D."""

    definition = FUNCTIONS["Griewank"]


class Rastrigin(BenchmarkFunction):
    """f6: sum x_i^2 - 10 cos(2 pi x_i) + 10 on [-5.12, 5.12]^D."""

    definition = FUNCTIONS["Rastrigin"]


class Ackley(BenchmarkFunction):
    """f7: -20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos(2 pi x)) + 20 + e on [-100, 100]^D."""

    definition = FUNCTIONS["Ackley"]


class Schaffer(BenchmarkFunction):
    """f8: expanded Schaffer F6 over cyclic pairs on [-100, 100]^D (denominator squared)."""

    definition = FUNCTIONS["Schaffer"]


class ShiftedFunction(BenchmarkFunction):
    """``f(R (x - o))`` for one of Table 2's functions, on the same box; optimum 0.

    ``o_j ~ U(0.2 L_j, 0.2 U_j)`` from ``shift_seed`` unless ``shift`` is given;
    ``rotate=True`` draws a Haar-random rotation ``R`` from the same seed.
    """

    kind: ClassVar[str] = "shifted"

    def __init__(
        self,
        function: str,
        dim: int = 30,
        *,
        shift_seed: int = 0,
        shift: Any = None,
        rotate: bool = False,
        render_mode: str | None = None,
    ) -> None:
        _check_function(function)
        rotate = check_bool("rotate", rotate)
        shift_seed = check_int("shift_seed", shift_seed, minimum=0)
        super().__init__(dim, function=function, render_mode=render_mode)
        self.name = f"Shifted{'Rotated' if rotate else ''}{function}"
        rng = data_generator(shift_seed)
        if shift is None:
            o = rng.uniform(0.2 * self.lower, 0.2 * self.upper)
        else:
            try:
                o = np.array(shift, dtype=np.float64)
            except (TypeError, ValueError):
                raise ArgumentTypeError(
                    f"shift must be a finite array of shape ({self.dim},), got {shift!r:.80}"
                ) from None
            if o.shape != (self.dim,) or not np.all(np.isfinite(o)):
                raise ArgumentValueError(f"shift must be a finite array of shape ({self.dim},)")
        R = None
        if rotate:
            from scipy.stats import special_ortho_group

            R = special_ortho_group.rvs(self.dim, random_state=rng)
        z = np.full(self.dim, self.definition.argmin)
        x_opt = o + (z if R is None else R.T @ z)
        outside = (x_opt < self.lower) | (x_opt > self.upper)
        if outside.any():
            j = int(np.argmax(outside))
            raise ArgumentValueError(
                f"shift puts the minimiser outside the box: coordinate {j} of x_opt is "
                f"{x_opt[j]!r}, the box is [{self.lower[j]!r}, {self.upper[j]!r}]; the optimum "
                "0 would be unreachable (give a shift inside the box)"
            )
        o.flags.writeable = False
        self.shift = o
        self.rotation = R
        self._torch_cache: dict[Any, tuple[Any, Any]] = {}

    @property
    def x_opt(self) -> np.ndarray:
        z = np.full(self.dim, self.definition.argmin)
        return self.shift + (z if self.rotation is None else self.rotation.T @ z)

    def fitness(self, X: Any) -> Any:
        xp = _namespace(X)
        o, R = self.shift, self.rotation
        if is_torch(X):
            if X.device not in self._torch_cache:
                import torch

                def as_t(a: Any) -> Any:
                    return None if a is None else torch.tensor(a, device=X.device)

                self._torch_cache[X.device] = (as_t(o), as_t(R))
            o, R = self._torch_cache[X.device]
        Z = X - o
        if R is not None:
            Z = xp.matmul(Z, R.T if not is_torch(R) else R.mT)
        return self.definition.formula(Z, xp)

    def compiled_fitness(self) -> CompiledFitness | None:
        """The shifted function as a compiled kernel (:meth:`BenchmarkFunction.compiled_fitness`),
        or ``None``; never for a rotated form (its rotation is a BLAS product, whose order of
        summation depends on the batch)."""
        if type(self).fitness is not ShiftedFunction.fitness or self.rotation is not None:
            return None
        return _compiled(self.definition, self, self.shift)
