"""The paper's headline experiment at a glance (``fofly demo``, the README's main job).

HMFOA and scipy's DE on the inverse kinematics of the built-in YuMi left arm at the paper's
target pose (eq. 25), with the paper's IK settings (``SETTINGS["ik"]``: population 100,
1000 iterations) and a few seeds, printed as Tables 4, 5 and 6 beside the paper's numbers.
The full 50-run reproduction is ``fofly bench --preset paper``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from ..bench.execute import run_grid
from ..bench.grid import preset_grid
from ..bench.report import build_sections, fmt
from ..bench.results import read_results
from ..bench.stats import DEFAULT_SR_THRESHOLD
from . import IK_TARGET, TABLE4
from .checks import ik_floor
from .presets import ORDER
from .presets import TABLE4 as TABLE4_PRESET
from .reference import PaperReference

__all__ = ["DEMO_ALGORITHMS", "FULL_COMMAND", "run_demo"]

DEMO_ALGORITHMS = ("hmfoa", "scipy-de")
FULL_COMMAND = "fofly bench --preset paper --report report/"


def floor_line(best: float) -> str:
    """Why HMFOA's best is about 1.4e-10 here and 4.8e-16 in the paper, in one line."""
    floor, _ = ik_floor()
    return (
        f"HMFOA's best here: {fmt(best)}, not the paper's {TABLE4['HMFOA']['Best']:.2g}: eq. 25 "
        f"is printed to 10 decimals, so its rotation is orthonormal only to ~1e-10 and no pose "
        f"scores below {floor:.2e} against it (the L1 floor of eq. 24)."
    )


def solver_line(seed: int = 0) -> str:
    """The same target with :func:`fofly.ik.solve` (+ eq. 24 polish), timed, in one line."""
    from ..envs.kinematics import IKProblem
    from ..ik import refine_paper_fitness, solve
    from ..robots import make

    arm = make("yumi-left")
    t0 = time.perf_counter()
    first = solve(arm, IK_TARGET, pos_tol=1e-3, rot_tol=1e-6, seed=seed + 1)
    warm = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = solve(arm, IK_TARGET, pos_tol=1e-3, rot_tol=1e-6, seed=seed)
    q = refine_paper_fitness(arm, res.joints[0, 0], IK_TARGET)
    dt = time.perf_counter() - t0
    f = float(IKProblem(arm, IK_TARGET).evaluate(q))
    engine = first.settings["engine"]
    return (
        f"The same target with fofly.ik.solve (Levenberg-Marquardt, {engine} engine) and the "
        f"eq. 24 polish: fitness {fmt(f)} in {dt * 1e3:.0f} ms (the first call took {warm:.1f} s"
        f"{': numba compiled the engine and cached it' if engine == 'numba' and warm > 1 else ''})."
    )


def run_demo(
    *,
    seeds: int = 5,
    max_iter: int | None = None,
    algorithms: Sequence[str] = DEMO_ALGORITHMS,
    results: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    quiet: bool = False,
    out: TextIO | None = None,
) -> Path | None:
    """Run the demo and print its tables; returns the results path if one was given."""
    out = sys.stdout if out is None else out
    grid = preset_grid(TABLE4_PRESET, algorithms=list(algorithms), runs=seeds, max_iter=max_iter)
    with tempfile.TemporaryDirectory(prefix="fofly-demo-") as tmp:
        path = Path(results) if results is not None else Path(tmp) / "demo.jsonl"
        summary = run_grid(grid, path, workers=workers, quiet=quiet)
        records = read_results(path)
        keys = {c.key(s) for c in grid.cells for s in c.seeds}
        records = [r for r in records if r.key in keys]
        (section,) = build_sections(
            records, DEFAULT_SR_THRESHOLD, reference=PaperReference(), order=ORDER
        )
    print(
        "HMFOA paper (Shi et al. 2020), Section 4.3: inverse kinematics of the YuMi left arm "
        "at the target pose of eq. 25",
        file=out,
    )
    print(
        f"{len(records)} runs (seeds 0-{seeds - 1}; the paper: 50), {summary.wall_s:.1f} s.\n",
        file=out,
    )
    for t in section.tables:
        print(t.markdown(), file=out)
    best = min((r.best_f for r in records if r.algorithm == "hmfoa"), default=None)
    if best is not None:
        print(f"{floor_line(best)}\n", file=out)
    print(f"{solver_line()}\n", file=out)
    print(f"Full reproduction (Tables 3-6, Figures 5-6, 50 runs): {FULL_COMMAND}", file=out)
    return None if results is None else Path(results)
