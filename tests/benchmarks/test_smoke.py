# Every benchmarks/*.py takes `--smoke`: each step of the script at its smallest size (tiny
# batches, 1 round, few iterations), peers that are not installed skipped with a printed line,
# installed ones run at that size too. A new benchmark needs the flag and an entry in HEADLINES.
"""Smoke test of the benchmark scripts: each runs with ``--smoke`` and prints its figures."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from helpers.scripts import ROOT, run_script

BENCHMARKS = sorted((ROOT / "benchmarks").glob("*.py"))

#: Per script: (pattern, least number of matching lines); every group of every match is a
#: figure that must read as a positive number (thousands separators allowed).  Ratios printed
#: to 1 or 2 decimals are matched as numbers but not captured: one stall of a loaded machine
#: in a 3-call measurement can round them to 0.0.
HEADLINES: dict[str, list[tuple[str, int]]] = {
    "bench_algorithms.py": [
        (r"^[a-z-]+ +(\d+\.\d+) +(\d+)(?:  = ([\d.]+) us per fly-step.*)?$", 7),
        (r"^fofly hmfoa, \d+ batched runs: +([\d.]+) s", 1),
    ],
    "bench_bbob.py": [],  # all of its figures are cocoex's (PEERS)
    "bench_cma_es.py": [
        (r"^fofly cma-es: ([\d.]+) us per evaluation$", 1),
        (r"^pycma direct: ([\d.]+) us per evaluation$", 1),
        (r"^ratio fofly/pycma: [\d.]+x", 1),
    ],
    "bench_fused.py": [  # Sphere's fused | ask/tell ratios for the five FOA-family algorithms
        (r"^Sphere +(?:[\d.]+ \| +[\d.]+ +){4}[\d.]+ \| +[\d.]+$", 1),
        (r"^   [a-z-]+ +(?:fused|ask/tell) +[\d.]+$", 20),
    ],
    "bench_functions.py": [
        (r"^[A-Za-z0-9]+ +([\d,]+) +([\d,]+) +[\d.]+x  True$", 8),
        (r"^worst env/bare time ratio: ([\d.]+)x", 1),
    ],
    "bench_ik.py": [
        (
            r"^ +\d+ (?:pk fk|fofly fk|fk numpy|fofly jac|eval np|eval torch) +([\d.]+) +(\S+) "
            r"+[\d.]+x$",
            12,
        ),
        (
            r"HMFOA table4 run .*: ([\d.]+) s of fitness per algorithm \(pk fk alone: ([\d.]+) s\)",
            1,
        ),
    ],
    "bench_ik_env_fitness.py": [
        (r"^ +\d+ +([\d.]+) +([\d.]+) +[\d.]+$", 1),  # batch, fused us, public us, ratio
    ],
    "bench_ik_solvers.py": [
        (r"^(?:uniform|hard) +fofly +\S+% +\S+% +\d+ +(\d+)$", 6),
        (r"^(?:uniform|hard) +pk PseudoInverseIK\[\d+\] +\S+% +\S+% +\d+ +(\d+)$", 6),
        (r"^hard +fofly\+hmfoa\[\d+\] +\S+% +\S+% +\d+ +(\d+)$", 3),
        (r"^(?:uniform|hard) +fofly throughput: x[\d.]+ fofly\[array\]", 6),
        (r"^position +fofly mask=position\[\d+\] +\S+% +\d+ +(\d+)$", 3),
        (r"^fofly one target: median ([\d.]+) ms, p99 ([\d.]+) ms$", 3),
        (r"^fofly one target, CPU time: median ([\d.]+) ms, p99 ([\d.]+) ms$", 3),
        (r"^num_solutions=8 on \d+: FK evaluations x([\d.]+), wall x([\d.]+) of one solution", 5),
        (r"^num_solutions=8 on \d+: .*; branches ([\d.]+) per target of ([\d.]+) that 6 seeds", 2),
        (
            r"^unreachable 10% of \d+ \(FK evaluations / wall, of the reachable batch\): "
            r"inside the reach ball x([\d.]+) / x([\d.]+) with the position probe, "
            r"x([\d.]+) / x([\d.]+) without; around the arm x([\d.]+) / x([\d.]+);",
            5,
        ),
        (
            r"^probe margin: (\d+) reachable solved without the probe; given up with "
            r"20 / 14 / 10 / 6 probe attempts: \d+ / \d+ / \d+ / \d+$",
            5,
        ),
        (r"^eq\. 25 target: fitness <= 1\.5e-10 in (\d+)/\d+ seeds .* median ([\d.]+) ms", 1),
    ],
    "bench_lean_asks.py": [
        (r"^step \(minimize's lean tell\): +([\d.]+) us per ask$", 1),
        (r"^step \(public tell\): +([\d.]+) us per ask$", 1),
        (r"^checks share of a step: -?[\d.]+ % \(limit 5 %\)$", 1),  # a difference: noisy
        (r"^cost per evaluation: ([\d.]+) us; the limit \(batches of 3,000\): ([\d.]+) us", 1),
        (r"^(?:fused: ([\d.]+) us per evaluation|fused path skipped: numba)", 1),
    ],
    "bench_scipy_de.py": [
        (r"^fofly scipy-de: ([\d.]+) us per evaluation$", 1),
        (r"^scipy direct: +([\d.]+) us per evaluation$", 1),
        (r"^limit \(batches of 3,000\): ([\d.]+) us per evaluation$", 1),
        (r"^ratio fofly/scipy: [\d.]+x \(limit 1\.1x\); threaded/scipy [\d.]+x$", 1),
    ],
    "bench_presets.py": [
        (r"^--preset table[34]: (\d+) runs, .*, ([\d,]+) evaluations/s$", 2),
        (r"^ +fofly foa, 50 runs batched: +([\d,]+) evaluations/s", 1),
    ],
}

#: Per script: (module, pattern of a figure printed when it is installed, the line printed
#: when it is not); the figure's groups must read as positive numbers, as above.
PEERS: dict[str, list[tuple[str, str, str]]] = {
    "bench_algorithms.py": [
        (
            "mealpy",
            r"^ratio: fofly's \d+-run batch takes [\d.]+x the time of mealpy's single run",
            "mealpy is not installed",
        ),
    ],
    "bench_bbob.py": [
        ("cocoex", r"^fofly plain \(batched cocoex call\) +([\d.]+) us/eval$", "cocoex is not"),
        ("cocoex", r"^fofly observed \(one call per row\) +([\d.]+) us/eval$", "cocoex is not"),
        ("cocoex", r"^cocoex problem, Python loop +([\d.]+) us/eval$", "cocoex is not"),
    ],
    "bench_ik_solvers.py": [
        (
            "roboticstoolbox",
            r"^(?:uniform|hard) +rtb ik_LM +\S+% +\S+% +\d+ +(\d+)$",
            "roboticstoolbox-python is not installed",
        ),
        ("roboticstoolbox", r"^rtb  one target: median ([\d.]+) ms", "rtb latency skipped"),
        (
            "roboticstoolbox",
            r"^one target, fofly / rtb ik_LM: median x[\d.]+, p99 x[\d.]+; CPU median x",
            "rtb latency skipped",
        ),
        (
            "roboticstoolbox",
            r"^position +rtb ik_LM mask\[\d+\] +\S+% +\d+ +(\d+)$",
            "rtb position-only skipped",
        ),
    ],
    "bench_presets.py": [
        (
            "mealpy",
            r"^ +mealpy OriginalFOA, one run: +([\d,]+) evaluations/s",
            "mealpy is not installed",
        ),
    ],
}


def _positive_figures(output: str, pattern: str, least: int) -> None:
    matches = list(re.finditer(pattern, output, re.MULTILINE))
    assert len(matches) >= least, f"{least} line(s) matching {pattern!r} expected"
    for m in matches:
        for figure in m.groups():
            if figure is not None:
                assert float(figure.replace(",", "")) > 0, f"{m.group(0)!r}: {figure} <= 0"


def test_every_benchmark_is_found() -> None:
    assert len(BENCHMARKS) >= 7, BENCHMARKS


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.name)
def test_smoke(path: Path) -> None:
    assert path.name in HEADLINES, f"add {path.name}'s headline figures to HEADLINES"
    code, out, err = run_script(path, "--smoke")
    assert code == 0, f"exit {code}\n{out}\n{err}"
    for pattern, least in HEADLINES[path.name]:
        _positive_figures(out, pattern, least)
    for module, figure, missing in PEERS.get(path.name, []):
        if importlib.util.find_spec(module) is None:
            assert missing in out, f"{module} is not installed: {missing!r} expected"
        else:
            _positive_figures(out, figure, 1)
