"""Presets: named grids stated as data, found through the ``fofly.presets`` entry points.

A preset is a :class:`Preset` object: problems, algorithms (optional ones skipped with a
note when not installed), population, budget, runs and D, or the union of other presets
(``parts``).  A package offers presets the way it offers algorithms::

    [project.entry-points."fofly.presets"]
    my-suite = "my_package.presets:MY_SUITE"

and :func:`register_preset` does the same in a script.  The bench itself ships none:
fofly's paper application (``fofly.paper.presets``) registers the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..registry import Registry

__all__ = [
    "REGISTRY",
    "Preset",
    "default_order",
    "get_preset",
    "preset_names",
    "register_preset",
    "unregister_preset",
]

REGISTRY = Registry("fofly.presets", "preset")


@dataclass(frozen=True)
class Preset:
    """A named grid.

    ``algorithms``: spec strings (``"name"`` or ``"name:key=value,..."``), in table order;
    ``optional``: algorithms included only when installed (skipped with a note otherwise);
    ``pop_size``: ``None`` takes each algorithm's ``default_pop_size``;
    ``parts``: other presets whose union this one is (then the other fields are unused).
    """

    name: str
    description: str
    problems: tuple[str, ...] = ()
    algorithms: tuple[str, ...] = ()
    optional: tuple[str, ...] = ()
    pop_size: int | None = None
    max_iter: int = 1000
    runs: int = 50
    dim: int = 30
    parts: tuple[str, ...] = ()


def preset_names() -> list[str]:
    """Every registered preset name (sorted)."""
    return REGISTRY.names()


def get_preset(name: str) -> Preset:
    """The preset registered as ``name`` (``UnknownNameError`` lists the known ones)."""
    obj = REGISTRY.load(name)
    if not isinstance(obj, Preset):
        raise TypeError(f"preset {name!r} is not a fofly.bench.Preset: {obj!r}")
    return obj


def register_preset(preset: Preset, *, replace: bool = False) -> None:
    """Register ``preset`` under its name for this process."""
    if not isinstance(preset, Preset):
        raise TypeError(f"expected a fofly.bench.Preset, got {preset!r}")
    REGISTRY.register(preset.name, preset, replace=replace)


def unregister_preset(name: str) -> None:
    """Remove a preset registered with :func:`register_preset`."""
    REGISTRY.unregister(name)


def default_order() -> list[str]:
    """Algorithm names in the order the registered presets list them (a report's default
    column order; algorithms in no preset come after, by display name)."""
    names: list[str] = []
    for name in preset_names():
        try:
            preset = get_preset(name)
        except Exception:  # a broken preset plugin: it orders nothing
            continue
        for spec in (*preset.algorithms, *preset.optional):
            names.append(spec.partition(":")[0].strip().lower())
    return list(dict.fromkeys(names))
