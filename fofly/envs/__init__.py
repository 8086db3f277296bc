"""Problems: Gymnasium envs with a batched ``evaluate()``, registered as ``fofly/<Name>-v0``
(see :mod:`fofly.envs._registration`: :func:`register_problem`, :func:`resolve_id`)."""

from ._registration import (
    BUILTIN_PROBLEMS,
    ProblemEntry,
    check_make_kwargs,
    make,
    problem_ids,
    register_all,
    register_problem,
    resolve_id,
)
from .base import Problem, ProblemVectorEnv
from .functions import FUNCTIONS, BenchmarkFunction, ShiftedFunction

register_all()

__all__ = [
    "BUILTIN_PROBLEMS",
    "FUNCTIONS",
    "BenchmarkFunction",
    "Problem",
    "ProblemEntry",
    "ProblemVectorEnv",
    "ShiftedFunction",
    "check_make_kwargs",
    "make",
    "problem_ids",
    "register_problem",
    "resolve_id",
]
