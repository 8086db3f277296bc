"""What the bench reads from an algorithm class and a problem: names, defaults, kinds, styles.

Nothing here knows an algorithm, a problem or a paper by name: an algorithm's display
name, default population, one-line description and paper come from its class
(``display_name``, ``default_pop_size``, ``description``, ``paper``; a class without them
gets its registry name, the base class's default population and no description), and a
problem's kind (``"function"``, ``"shifted"``, ``"ik"``, ``"bbob"``, ``"custom"``) from
``problem.kind``.  Line styles are handed out from :data:`STYLE_CYCLE` in table order.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from typing import Any

__all__ = [
    "DIM_KINDS",
    "STYLE_CYCLE",
    "AlgorithmMeta",
    "ProblemMeta",
    "algorithm_meta",
    "problem_meta",
    "styles",
]

#: Problem kinds whose size is the grid's ``dim`` unless the problem's kwargs give one.
DIM_KINDS = frozenset({"function", "shifted", "bbob"})

#: (colour, line style) handed out in table order: ten colours solid, then dashed.
STYLE_CYCLE: tuple[tuple[str, str], ...] = tuple(
    (f"C{i}", ls) for ls in ("-", "--", ":") for i in range(10)
)


@dataclass(frozen=True)
class AlgorithmMeta:
    """An algorithm class's metadata as the bench shows it."""

    name: str
    display_name: str
    default_pop_size: int
    description: str = ""
    paper: str = ""


def _base_pop_size() -> int:
    from ..algorithms.base import Algorithm

    return int(Algorithm.default_pop_size)


@cache
def _meta(name: str) -> AlgorithmMeta:
    from .. import algorithms

    try:
        cls = algorithms.get(name)
    except Exception:  # not installed any more (a report of old results): its name only
        return AlgorithmMeta(name, name, _base_pop_size())
    return AlgorithmMeta(
        name=name,
        display_name=str(getattr(cls, "display_name", None) or name),
        default_pop_size=int(getattr(cls, "default_pop_size", None) or _base_pop_size()),
        description=str(getattr(cls, "description", None) or ""),
        paper=str(getattr(cls, "paper", None) or ""),
    )


def algorithm_meta(name: str) -> AlgorithmMeta:
    """The metadata of registered algorithm ``name`` (read once per process and class)."""
    from .. import algorithms

    info = algorithms.available().get(name)
    # an in-process registration may replace a class: key the cache on what is registered
    if info is not None and info.dist == "<runtime>":
        _meta.cache_clear()
    return _meta(name)


@dataclass(frozen=True)
class ProblemMeta:
    """What the report groups and orders problems by, read from one made problem.

    ``family`` pairs a shifted problem with its plain twin: ``problem.family`` if the
    problem states one, else the name of its ``definition`` (the benchmark functions),
    else its name.  ``order`` is the id's position among the registered problem ids.
    """

    kind: str
    name: str
    family: str
    order: int
    optimum: float | None


@cache
def _problem_meta(problem_id: str, kwargs_json: str) -> ProblemMeta:
    import fofly

    from ..envs import problem_ids

    problem = fofly.make(problem_id, **json.loads(kwargs_json))
    name = str(getattr(problem, "name", problem_id))
    definition = getattr(problem, "definition", None)
    family = getattr(problem, "family", None) or getattr(definition, "name", None) or name
    ids = list(problem_ids())
    return ProblemMeta(
        kind=str(getattr(problem, "kind", "custom")),
        name=name,
        family=str(family),
        order=ids.index(problem_id) if problem_id in ids else len(ids),
        optimum=getattr(problem, "optimum", None),
    )


def problem_meta(problem_id: str, kwargs: dict[str, Any]) -> ProblemMeta:
    """The :class:`ProblemMeta` of ``fofly.make(problem_id, **kwargs)`` (made once)."""
    return _problem_meta(problem_id, json.dumps(kwargs, sort_keys=True))


def styles(labels: list[str]) -> dict[str, tuple[str, str]]:
    """``{label: (colour, line style)}``: the next style of :data:`STYLE_CYCLE` for each."""
    return {lb: STYLE_CYCLE[i % len(STYLE_CYCLE)] for i, lb in enumerate(labels)}
