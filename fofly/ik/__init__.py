"""Inverse kinematics: :func:`solve` (batched Levenberg-Marquardt, limits by construction).

>>> import fofly.ik, fofly.robots as robots
>>> arm = robots.make("yumi-left")
>>> res = fofly.ik.solve(arm, arm.pose([0.1] * 7), pos_tol=1e-2, seed=0)   # mm robot
>>> bool(res.success[0])
True

Modules by job: :mod:`~fofly.ik.solver` (:func:`solve`: arguments, the result),
:mod:`~fofly.ik.engine` (what an engine gets and gives, the ``engine=`` choice),
:mod:`~fofly.ik.lm` (the iteration), :mod:`~fofly.ik.array` (the array engine: numpy or
torch rows), :mod:`~fofly.ik.compiled` (the compiled engine: numba, ``fofly[fast]``),
:mod:`~fofly.ik.sampling` (restart streams), :mod:`~fofly.ik.selection` (which attempts
become solutions), :mod:`~fofly.ik.mask` (partial-pose targets, per-axis tolerances),
:mod:`~fofly.ik.posture` (a redundant arm's preferred posture), :mod:`~fofly.ik.result`
(:class:`IKResult`), :mod:`~fofly.ik.polish`
(eq. 24 refinement).  The paper's route,
one HMFOA run per target on the eq. 24 fitness, is :class:`fofly.envs.kinematics.IKProblem`
with :func:`fofly.minimize`; ``solve(..., global_stage="hmfoa")`` uses it as a first stage.
"""

from __future__ import annotations

from .polish import refine_paper_fitness
from .result import IKResult
from .solver import solve

__all__ = ["IKResult", "refine_paper_fitness", "solve"]
