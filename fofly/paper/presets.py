"""The paper's grids as bench presets, built from its Section 4.1 settings (``SETTINGS``).

* ``table3``: the 8 functions of Table 2 at the paper's benchmark settings;
* ``table4``: YuMi IK at the paper's target (eq. 25) at its IK settings;
* ``shifted``: the 8 functions shifted off the origin, otherwise as ``table3`` (the origin
  bias, docs/spec.md §10.1), with the optional baselines when installed;
* ``paper``: all three.

Every preset runs the paper's six algorithms in its table order, HMFOA also under the
vector reading of rand3 and rand5 (:data:`HMFOA_VECTOR`, the translation-fair variant),
and scipy's DE as a baseline.  They are registered with the bench through the
``fofly.presets`` entry points in fofly's ``pyproject.toml``.
"""

from __future__ import annotations

from ..bench.presets import Preset
from ..envs.functions import FUNCTIONS
from . import REGISTRY_NAMES, SETTINGS

__all__ = [
    "ALGORITHMS",
    "HMFOA_VECTOR",
    "OPTIONAL_BASELINES",
    "ORDER",
    "PAPER",
    "PRESETS",
    "SHIFTED",
    "TABLE3",
    "TABLE4",
]

#: HMFOA with rand3 and rand5 drawn as D-vectors (the paper's reading is one scalar each).
HMFOA_VECTOR = "hmfoa:rand3=vector,rand5=vector"
#: The paper's algorithms (its table order), HMFOA's vector reading, and the DE baseline.
ALGORITHMS = (*REGISTRY_NAMES, HMFOA_VECTOR, "scipy-de")
#: Baselines run on the shifted functions when their packages are installed.
OPTIONAL_BASELINES = ("cma-es",)
#: Table order of the report's columns.
ORDER = (*REGISTRY_NAMES, "scipy-de", *OPTIONAL_BASELINES)

#: Table 2's functions f1 .. f8 by their problem names.
_FUNCTIONS = tuple(sorted(FUNCTIONS, key=lambda name: int(FUNCTIONS[name].key[1:])))
_B, _IK = SETTINGS["benchmarks"], SETTINGS["ik"]


def _settings(section: dict) -> dict:
    """A preset's run settings from one section of the paper's Section 4.1 settings."""
    return {k: section[k] for k in ("pop_size", "max_iter", "runs", "dim")}


TABLE3 = Preset(
    name="table3",
    description=(
        f"Table 3: the 8 Table 2 functions, D = {_B['dim']}, pop {_B['pop_size']}, "
        f"{_B['max_iter']} iterations"
    ),
    problems=_FUNCTIONS,
    algorithms=ALGORITHMS,
    **_settings(_B),
)
TABLE4 = Preset(
    name="table4",
    description=(
        f"Table 4: YuMi IK at the paper's target (eq. 25), pop {_IK['pop_size']}, "
        f"{_IK['max_iter']} iterations"
    ),
    problems=("YuMiIK",),
    algorithms=ALGORITHMS,
    **_settings(_IK),
)
SHIFTED = Preset(
    name="shifted",
    description="Table 3 on the shifted functions f(x - o), plus the optional baselines",
    problems=tuple(f"Shifted{name}" for name in _FUNCTIONS),
    algorithms=ALGORITHMS,
    optional=OPTIONAL_BASELINES,
    **_settings(_B),
)
PAPER = Preset(
    name="paper",
    description="all three: table3, table4, shifted",
    parts=("table3", "table4", "shifted"),
)
#: Every preset of the paper by name.
PRESETS = {p.name: p for p in (TABLE3, TABLE4, SHIFTED, PAPER)}
