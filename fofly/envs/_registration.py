"""Registers every fofly problem with Gymnasium as ``fofly/<Name>-v0`` (on ``import fofly``).

Gymnasium 1.x has no entry-point env plugins, so registration happens on import;
``gymnasium.make("fofly:fofly/Sphere-v0")`` imports ``fofly`` first and so works without it.
Creators are imported lazily: registering costs nothing until an env is made.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from typing import Any

import gymnasium as gym

NAMESPACE = "fofly"


def _resolve(target: str) -> Callable[..., Any]:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def _checked(target: str, env_id: str) -> Callable[..., Any]:
    """An env creator that names the accepted kwargs when given an unknown one."""

    def create(**kwargs: Any) -> Any:
        kwargs.pop("render_mode", None)  # fofly problems do not render
        factory = _resolve(target)
        params = inspect.signature(factory).parameters
        if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
            accepted = [n for n, p in params.items() if p.kind is not p.VAR_POSITIONAL]
            unknown = sorted(set(kwargs) - set(accepted))
            if unknown:
                raise TypeError(
                    f"{env_id} got unknown keyword argument(s) {unknown}; "
                    f"accepted: {', '.join(accepted) or 'none'}"
                )
        return factory(**kwargs)

    create.__name__ = f"make_{env_id.split('/')[-1].replace('-', '_')}"
    return create


def _vector(create: Callable[..., Any]) -> Callable[..., Any]:
    def create_vec(num_envs: int = 1, **kwargs: Any) -> Any:
        from .base import ProblemVectorEnv

        return ProblemVectorEnv(create(**kwargs), num_envs)

    return create_vec


def problem_ids() -> dict[str, str]:
    """Every fofly env id -> the creator it uses (``module:attr``)."""
    from .functions import FUNCTIONS  # light: numpy only

    ids = {f"{NAMESPACE}/{name}-v0": f"fofly.envs.functions:{name}" for name in FUNCTIONS}
    for name in FUNCTIONS:
        ids[f"{NAMESPACE}/Shifted{name}-v0"] = f"fofly.envs.functions:Shifted{name}"
    ids[f"{NAMESPACE}/YuMiIK-v0"] = "fofly.envs.kinematics:make_yumi_ik"
    ids[f"{NAMESPACE}/IK-v0"] = "fofly.envs.kinematics:make_ik"
    ids[f"{NAMESPACE}/BBOB-v0"] = "fofly.envs.bbob:BBOBProblem"
    return ids


def register_all() -> None:
    from . import bbob

    bbob.register()  # registers itself Gymnasium's way (entry_point string + kwargs)
    for env_id, target in problem_ids().items():
        if env_id in gym.registry:
            continue
        create = _checked(target, env_id)
        gym.register(
            id=env_id,
            entry_point=create,
            vector_entry_point=_vector(create),
            disable_env_checker=True,
            order_enforce=True,
        )
