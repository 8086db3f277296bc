"""Benchmark grids: algorithms x problems x seeds, the paper's presets, and their cells.

A *cell* is one (algorithm + hyper-parameters, problem + make kwargs, pop_size, max_iter)
with a list of seeds; its seeds run as one batched call (the algorithms' ``runs`` axis).
Run ``k`` (``k = 0 .. runs - 1``) of every cell uses the seed ``seed + k`` (``seed`` defaults
to 0), handed to the algorithm as a per-run seed list, so a record's seed alone determines
its numbers, whatever batch or executor ran it (see :mod:`fofly._seeding`).

Presets (the paper's Section 4.1 settings; scipy-de is in every preset):

* ``table3``: the 8 functions of Table 2, D = 30, pop 60, 1000 iterations, 50 runs;
* ``table4``: YuMi IK (``fofly/YuMiIK-v0``, the paper's target), pop 100, 1000 iterations,
  50 runs;
* ``shifted``: the 8 functions shifted off the origin (``fofly/Shifted<Name>-v0``,
  ``shift_seed`` 0), otherwise as ``table3`` (spec §10.1: the origin bias);
* ``paper``: all three.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..envs.functions import FUNCTIONS

__all__ = [
    "ALGORITHMS",
    "DISPLAY_NAMES",
    "PRESETS",
    "AlgorithmSpec",
    "Cell",
    "Grid",
    "GridError",
    "ProblemSpec",
    "build_grid",
    "check_grid",
    "display_name",
    "parse_spec",
    "preset_grid",
]

#: The paper's six algorithms (registry names, Table 3 order) plus the scipy DE baseline.
ALGORITHMS = ("foa", "lgms-foa", "ae-lgms-foa", "ifoa", "sfoa", "hmfoa", "scipy-de")

#: Registry name -> the paper's display name.
DISPLAY_NAMES = {
    "foa": "FOA",
    "lgms-foa": "LGMS-FOA",
    "ae-lgms-foa": "AE-LGMS-FOA",
    "ifoa": "IFOA",
    "sfoa": "SFOA",
    "hmfoa": "HMFOA",
    "scipy-de": "scipy-DE",
}

_PAPER_FUNCTIONS = tuple(FUNCTIONS)  # Sphere .. Schaffer = f1 .. f8
_IK_PROBLEMS = ("YuMiIK", "IK")


class GridError(ValueError):
    """A bad grid: unknown algorithm, problem or preset, or a bad setting."""


def display_name(algorithm: str) -> str:
    """The paper's name of a registry name (``"hmfoa"`` -> ``"HMFOA"``), else the name."""
    return DISPLAY_NAMES.get(algorithm, algorithm)


def _kwargs_key(kwargs: dict[str, Any]) -> str:
    return json.dumps(kwargs, sort_keys=True, separators=(",", ":"))


def _label(name: str, kwargs: dict[str, Any]) -> str:
    if not kwargs:
        return name
    return f"{name}[{','.join(f'{k}={v}' for k, v in sorted(kwargs.items()))}]"


@dataclass(frozen=True)
class ProblemSpec:
    """A problem id (``fofly/Sphere-v0``) and the kwargs it is made with."""

    id: str
    kwargs: dict[str, Any] = field(default_factory=dict)

    def __hash__(self) -> int:
        return hash((self.id, _kwargs_key(self.kwargs)))

    @property
    def name(self) -> str:
        """The id without namespace and version: ``"Sphere"``, ``"ShiftedSphere"``."""
        return self.id.split("/", 1)[-1].rsplit("-v", 1)[0]

    @property
    def label(self) -> str:
        """Name plus the non-default-looking kwargs, for tables: ``"Sphere[dim=30]"``."""
        return _label(self.name, self.kwargs)

    @property
    def is_ik(self) -> bool:
        """True for the inverse-kinematics problems."""
        return self.name in _IK_PROBLEMS

    @property
    def function(self) -> str | None:
        """The Table 2 function behind a plain or shifted benchmark, else ``None``."""
        base = self.name.removeprefix("Shifted")
        return base if base in FUNCTIONS else None

    @property
    def paper_key(self) -> str | None:
        """``"f1"`` .. ``"f8"`` for the plain Table 2 functions, else ``None``."""
        return FUNCTIONS[self.name].key if self.name in FUNCTIONS else None

    def make(self) -> Any:
        """The bare problem (``fofly.make(id, **kwargs)``)."""
        import fofly

        return fofly.make(self.id, **self.kwargs)

    def to_json(self) -> dict[str, Any]:
        """``{"id", "kwargs"}``, plus ``"digests"`` (kwarg -> SHA-256 of the file's bytes)
        when a kwarg names a file (e.g. ``urdf=``): a run is keyed by the file's content."""
        out: dict[str, Any] = {"id": self.id, "kwargs": dict(self.kwargs)}
        digests = file_digests(self.kwargs)
        if digests:
            out["digests"] = digests
        return out


def file_digests(kwargs: dict[str, Any]) -> dict[str, str]:
    """``{kwarg: "sha256:<hex>"}`` for every kwarg whose value names an existing file."""
    out = {}
    for k, v in kwargs.items():
        if not isinstance(v, str) or "\n" in v or "<" in v:  # URDF text is its own content
            continue
        try:
            if not os.path.isfile(v):
                continue
            out[k] = "sha256:" + hashlib.sha256(Path(v).read_bytes()).hexdigest()
        except (OSError, ValueError):  # unreadable or not a usable path: keyed by its name
            continue
    return out


@dataclass(frozen=True)
class AlgorithmSpec:
    """A registry name and the hyper-parameters it runs with (``{}``: the paper's)."""

    name: str
    hyper: dict[str, Any] = field(default_factory=dict)

    def __hash__(self) -> int:
        return hash((self.name, _kwargs_key(self.hyper)))

    @property
    def label(self) -> str:
        """Display name plus hyper-parameters: ``"HMFOA"``, ``"HMFOA[bound=clip]"``."""
        return _label(display_name(self.name), self.hyper)


@dataclass(frozen=True)
class Cell:
    """One batched call: an algorithm on a problem with its settings and a tuple of seeds."""

    algorithm: AlgorithmSpec
    problem: ProblemSpec
    pop_size: int
    max_iter: int
    seeds: tuple[int, ...]

    @property
    def settings(self) -> dict[str, Any]:
        """Everything but the seed that determines a run."""
        return {
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            "hyper": dict(self.algorithm.hyper),
        }

    def key(self, seed: int) -> str:
        """The identity of one run: algorithm, problem + kwargs, settings and seed."""
        return run_key(self.algorithm.name, self.problem.to_json(), self.settings, seed)

    def with_seeds(self, seeds: Iterable[int]) -> Cell:
        return Cell(self.algorithm, self.problem, self.pop_size, self.max_iter, tuple(seeds))


def run_key(algorithm: str, problem: dict[str, Any], settings: dict[str, Any], seed: int) -> str:
    """Canonical JSON key of one run (used to skip finished runs on a rerun); a problem
    naming a file is keyed by the file's content too (``problem["digests"]``)."""
    settings = {**settings, "hyper": canonical_hyper(algorithm, settings.get("hyper", {}))}
    key = [algorithm, problem["id"], problem["kwargs"], settings, int(seed)]
    if problem.get("digests"):
        key.append(problem["digests"])
    return json.dumps(key, sort_keys=True, separators=(",", ":"))


def canonical_hyper(algorithm: str, hyper: dict[str, Any]) -> dict[str, Any]:
    """``hyper`` without the settings equal to the algorithm's defaults, so that
    ``hmfoa:bound=rule21`` is the run ``hmfoa`` (unchanged if the algorithm cannot be loaded)."""
    from .. import algorithms

    try:
        defaults = getattr(algorithms.get(algorithm), "defaults", None)
    except Exception:  # unknown here, or a broken plugin: keep what was given
        return dict(hyper)
    if not isinstance(defaults, dict):
        return dict(hyper)

    def is_default(k: str, v: Any) -> bool:
        if k not in defaults or isinstance(v, bool) != isinstance(defaults[k], bool):
            return False
        try:
            return bool(v == defaults[k])
        except (TypeError, ValueError):  # e.g. an array default
            return False

    return {k: v for k, v in hyper.items() if not is_default(k, v)}


@dataclass
class Grid:
    """A list of cells; ``runs`` is the number of runs they hold together."""

    cells: list[Cell]

    @property
    def runs(self) -> int:
        return sum(len(c.seeds) for c in self.cells)

    def __add__(self, other: Grid) -> Grid:
        seen = {(c.algorithm, c.problem, c.pop_size, c.max_iter, c.seeds) for c in self.cells}
        extra = [
            c
            for c in other.cells
            if (c.algorithm, c.problem, c.pop_size, c.max_iter, c.seeds) not in seen
        ]
        return Grid(self.cells + extra)


# -- parsing -------------------------------------------------------------------------------
def _value(text: str) -> Any:
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    try:
        v = json.loads(text)
    except ValueError:
        return text.strip()
    if isinstance(v, float) and not math.isfinite(v):
        raise GridError(f"setting value {text!r} is not finite")
    return v


def parse_spec(text: str) -> tuple[str, dict[str, Any]]:
    """``"name:key=value,key=value"`` -> ``(name, {key: value})``; values parsed as JSON.

    >>> parse_spec("ShiftedSphere:dim=10,shift_seed=3")
    ('ShiftedSphere', {'dim': 10, 'shift_seed': 3})
    """
    if not isinstance(text, str) or not text.strip():
        raise GridError(f"expected a name, optionally followed by :key=value,...; got {text!r}")
    name, _, rest = text.strip().partition(":")
    kwargs: dict[str, Any] = {}
    if rest:
        for item in rest.split(","):
            k, eq, v = item.partition("=")
            if not eq or not k.strip():
                raise GridError(f"bad setting {item!r} in {text!r}: expected key=value")
            kwargs[k.strip()] = _value(v)
    return name.strip(), kwargs


def _problem_id(name: str) -> str:
    from ..envs import problem_ids

    full = name if "/" in name else f"fofly/{name}"
    if not full.rsplit("-v", 1)[-1].isdigit():
        full += "-v0"
    ids = problem_ids()
    if full not in ids:
        known = ", ".join(k.split("/", 1)[1].removesuffix("-v0") for k in ids)
        raise GridError(f"unknown problem {name!r}; known: {known}")
    return full


def _check_algorithm(name: str) -> str:
    from .. import algorithms

    infos = algorithms.available()
    key = name.lower()
    if key not in infos:
        raise GridError(f"unknown algorithm {name!r}; known: {', '.join(infos) or 'none'}")
    return key


def _as_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise GridError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def problem_spec(text: str | ProblemSpec, dim: int | None = None) -> ProblemSpec:
    """A :class:`ProblemSpec` from ``"Name:key=value"``; ``dim`` fills a function's D."""
    if isinstance(text, ProblemSpec):
        return text
    name, kwargs = parse_spec(text)
    pid = _problem_id(name)
    spec = ProblemSpec(pid, kwargs)
    if spec.function is not None and dim is not None:
        kwargs.setdefault("dim", dim)
    return ProblemSpec(pid, kwargs)


def algorithm_spec(text: str | AlgorithmSpec) -> AlgorithmSpec:
    """An :class:`AlgorithmSpec` from ``"name:key=value"`` (checked against the registry)."""
    if isinstance(text, AlgorithmSpec):
        return text
    name, hyper = parse_spec(text)
    name = _check_algorithm(name)
    return AlgorithmSpec(name, canonical_hyper(name, hyper))


# -- building ------------------------------------------------------------------------------
def build_grid(
    algorithms: Sequence[str | AlgorithmSpec],
    problems: Sequence[str | ProblemSpec],
    *,
    runs: int = 50,
    seed: int = 0,
    pop_size: int | None = None,
    max_iter: int = 1000,
    dim: int = 30,
    batch: int | None = None,
) -> Grid:
    """Every algorithm on every problem with seeds ``seed .. seed + runs - 1``.

    ``pop_size=None`` takes the paper's population: 100 for IK, 60 otherwise.  ``dim`` is
    the default D of the benchmark functions (a problem's own ``dim=`` wins).  ``batch``
    splits each cell's seeds into batched calls of at most that many runs (default: all).
    """
    if not algorithms:
        raise GridError("no algorithms given")
    if not problems:
        raise GridError("no problems given")
    runs = _as_int("runs", runs, 1)
    seed = _as_int("seed", seed, 0)
    max_iter = _as_int("max_iter", max_iter, 1)
    dim = _as_int("dim", dim, 2)
    if pop_size is not None:
        pop_size = _as_int("pop_size", pop_size, 1)
    batch = runs if batch is None else _as_int("batch", batch, 1)
    algos = list(dict.fromkeys(algorithm_spec(a) for a in algorithms))
    probs = list(dict.fromkeys(problem_spec(p, dim) for p in problems))
    seeds = list(range(seed, seed + runs))
    chunks = [tuple(seeds[i : i + batch]) for i in range(0, runs, batch)]
    cells = []
    for p in probs:
        m = pop_size if pop_size is not None else (100 if p.is_ik else 60)
        for a in algos:
            cells += [Cell(a, p, m, max_iter, c) for c in chunks]
    return Grid(cells)


def _functions(prefix: str = "") -> list[str]:
    return [f"{prefix}{name}" for name in _PAPER_FUNCTIONS]


#: name -> (problems, pop_size, description); all presets: every algorithm, 1000 iterations.
PRESETS: dict[str, tuple[list[str], int, str]] = {
    "table3": (_functions(), 60, "Table 3: the 8 Table 2 functions, D = 30, pop 60"),
    "table4": (["YuMiIK"], 100, "Table 4: YuMi IK at the paper's target (eq. 25), pop 100"),
    "shifted": (_functions("Shifted"), 60, "Table 3 on the shifted functions f(x - o)"),
}
_UNIONS = {"paper": ("table3", "table4", "shifted")}


def preset_names() -> list[str]:
    """Every preset name, the union ``paper`` last."""
    return [*PRESETS, *_UNIONS]


def preset_grid(
    name: str,
    *,
    algorithms: Sequence[str | AlgorithmSpec] | None = None,
    runs: int = 50,
    seed: int = 0,
    max_iter: int = 1000,
    pop_size: int | None = None,
    batch: int | None = None,
) -> Grid:
    """The grid of a preset (``table3``, ``table4``, ``shifted``, ``paper``).

    Defaults are the paper's (50 runs, 1000 iterations, its population, all seven
    algorithms); every one can be overridden, e.g. for a quick look.
    """
    if name in _UNIONS:
        grid = Grid([])
        for part in _UNIONS[name]:
            grid = grid + preset_grid(
                part,
                algorithms=algorithms,
                runs=runs,
                seed=seed,
                max_iter=max_iter,
                pop_size=pop_size,
                batch=batch,
            )
        return grid
    if name not in PRESETS:
        raise GridError(f"unknown preset {name!r}; known: {', '.join(preset_names())}")
    problems, m, _ = PRESETS[name]
    return build_grid(
        list(algorithms or ALGORITHMS),
        problems,
        runs=runs,
        seed=seed,
        pop_size=m if pop_size is None else pop_size,
        max_iter=max_iter,
        dim=30,
        batch=batch,
    )


def check_grid(grid: Grid) -> None:
    """Build every problem and every (algorithm, problem) pair once: a plugin that fails to
    import, bad kwargs, bad hyper-parameters or a pop_size an algorithm cannot use fail
    here, before any run."""
    from .. import algorithms
    from ..registry import PluginError

    problems: dict[ProblemSpec, Any] = {}
    seen = set()
    for c in grid.cells:
        if c.problem not in problems:
            try:
                problems[c.problem] = c.problem.make()
            except (TypeError, ValueError, OSError) as exc:  # OSError: e.g. a missing URDF
                raise GridError(f"problem {c.problem.label}: {exc}") from None
            if getattr(problems[c.problem], "random_target", False) and (
                c.problem.kwargs.get("seed") is None
            ):
                raise GridError(
                    f"problem {c.problem.label} draws a random target: give it a seed "
                    f"(e.g. {c.problem.name}:seed=0) so that every run and every worker "
                    "solves the same target"
                )
        k = (c.algorithm, c.problem, c.pop_size, c.max_iter)
        if k in seen:
            continue
        seen.add(k)
        try:
            algo = algorithms.make(
                c.algorithm.name,
                problems[c.problem],
                pop_size=c.pop_size,
                max_iter=c.max_iter,
                seed=[0],
                runs=1,
                **c.algorithm.hyper,
            )
            close = getattr(algo, "close", None)  # e.g. scipy-de's solver threads
            if close is not None:
                close()
        except PluginError as exc:
            raise GridError(f"algorithm {c.algorithm.name!r} cannot be used: {exc}") from None
        except (TypeError, ValueError) as exc:
            raise GridError(f"{c.algorithm.label} on {c.problem.label}: {exc}") from None
