"""Problems: Gymnasium envs with a batched ``evaluate()``."""

from ._registration import problem_ids, register_all
from .base import Problem, ProblemVectorEnv
from .functions import FUNCTIONS, BenchmarkFunction, ShiftedFunction

register_all()

__all__ = [
    "FUNCTIONS",
    "BenchmarkFunction",
    "Problem",
    "ProblemVectorEnv",
    "ShiftedFunction",
    "problem_ids",
]
