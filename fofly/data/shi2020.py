"""The published data of Shi et al. (2020), the HMFOA paper, at the bottom of the package.

Read from the package data file ``shi2020.json`` (Tables 1-6, eq. 25, Section 4.1's
settings; kept as printed, with the known misprints listed under ``CORRECTIONS``).  Units:
Table 1 lengths in mm and angles in degrees; Table 5 joint values in radians; Table 6 entries
are desired minus actual (T* - T).  It imports nothing from fofly, so every layer may read it:
the YuMi robot (Table 1), the YuMi IK problem (eqs. 24-25) and :mod:`fofly.paper`, the
application on top of the bench that re-exports these names.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

__all__ = [
    "ALGORITHMS",
    "CORRECTIONS",
    "IK_LAMBDA",
    "IK_SUCCESS_THRESHOLD",
    "IK_TARGET",
    "REGISTRY_NAMES",
    "SETTINGS",
    "TABLE2_SEARCH_SPACE",
    "TABLE3",
    "TABLE4",
    "TABLE5",
    "TABLE6",
    "TABLE6_ENTRIES",
    "YUMI_LEFT_DH",
    "YUMI_LEFT_DH_COLUMNS",
]

_DATA: dict[str, Any] = json.loads(
    resources.files(__package__).joinpath("shi2020.json").read_text(encoding="utf-8")
)

#: The six algorithms in the order of the paper's tables.
ALGORITHMS: list[str] = list(_DATA["algorithms"])
#: fofly registry name -> the paper's column name.
REGISTRY_NAMES: dict[str, str] = dict(_DATA["registry_names"])
#: Columns of Table 1.
YUMI_LEFT_DH_COLUMNS = tuple(_DATA["yumi_left_dh_columns"])
#: Table 1: standard DH (eq. 1) of the YuMi left arm; theta is a constant joint offset.
YUMI_LEFT_DH = [tuple(r) for r in _DATA["yumi_left_dh"]]
#: Eq. 25: the desired end-effector pose (mm).
IK_TARGET: list[list[float]] = _DATA["ik_target"]
#: Eq. 24: the weight of the position error (per mm).
IK_LAMBDA: float = _DATA["ik_lambda"]
#: Table 4: a run succeeds when its best fitness is below this.
IK_SUCCESS_THRESHOLD: float = _DATA["ik_success_threshold"]
#: Section 4.1: experiment settings and the algorithms' parameters.
SETTINGS: dict[str, Any] = _DATA["settings"]
#: Table 2: the search space [lo, hi]^D of f1..f8.
TABLE2_SEARCH_SPACE = {k: tuple(v) for k, v in _DATA["table2_search_space"].items()}
#: Table 3: Best/Mean/Worst/Std of 50 runs, D = 30, m = 60, T = 1000.
TABLE3: dict[str, dict[str, dict[str, float]]] = _DATA["table3"]
#: Table 4: IK fitness over 50 runs (m = 100, T = 1000), SR in percent.
TABLE4: dict[str, dict[str, float]] = _DATA["table4"]
#: Table 5: one best joint solution per algorithm (radians).
TABLE5: dict[str, list[float]] = _DATA["table5"]
#: Table 6: pose errors (desired - actual) of the Table 5 solutions, as printed.
TABLE6: dict[str, dict[str, float]] = _DATA["table6"]
#: Table 6 entries: n, o, a are the columns of the rotation, p the position.
TABLE6_ENTRIES = tuple(_DATA["table6_entries"])
#: Misprints: ``{table: {algorithm: {entry: {"printed", "corrected", "reason"}}}}``.
CORRECTIONS: dict[str, Any] = _DATA["corrections"]
