"""Benchmarks: grids of algorithms x problems x seeds, results files, reports and plots.

>>> from fofly import bench
>>> grid = bench.preset_grid("table3", runs=5, max_iter=100)      # the paper's Table 3, small
>>> bench.run_grid(grid, "results.jsonl")                          # doctest: +SKIP
>>> bench.write_report(bench.read_results("results.jsonl"), "report/")  # doctest: +SKIP

The same from the shell: ``fofly bench --preset table3`` and ``fofly report``.
"""

from .execute import EXECUTORS, BenchSummary, run_cell, run_grid
from .grid import (
    ALGORITHMS,
    PRESETS,
    AlgorithmSpec,
    Cell,
    Grid,
    GridError,
    ProblemSpec,
    build_grid,
    preset_grid,
    preset_names,
)
from .progress import Progress
from .report import write_report
from .results import ResultsError, ResultsFile, RunRecord, read_results

__all__ = [
    "ALGORITHMS",
    "EXECUTORS",
    "PRESETS",
    "AlgorithmSpec",
    "BenchSummary",
    "Cell",
    "Grid",
    "GridError",
    "ProblemSpec",
    "Progress",
    "ResultsError",
    "ResultsFile",
    "RunRecord",
    "build_grid",
    "preset_grid",
    "preset_names",
    "read_results",
    "run_cell",
    "run_grid",
    "write_report",
]
