"""PaperReference: the paper's values beside the default settings of its own algorithms."""

from __future__ import annotations

import math

import pytest

from fofly import paper
from fofly.bench import AlgorithmSpec, ProblemSpec
from fofly.bench.stats import Experiment
from fofly.paper.reference import PaperReference, table6_entry

REF = PaperReference()
F1 = Experiment(ProblemSpec("fofly/Sphere-v0", {"dim": 30}), 60, 1000)
IK = Experiment(ProblemSpec("fofly/YuMiIK-v0", {}), 100, 1000)


def test_table3_and_table4_values_for_the_papers_algorithms_only():
    foa = AlgorithmSpec("foa")
    assert REF.value(F1, foa, "Mean") == paper.TABLE3["f1"]["FOA"]["Mean"]
    assert REF.value(F1, foa, "SR") is None  # Table 3 has no SR
    assert REF.problem_label(F1) == "f1"
    assert REF.value(F1, AlgorithmSpec("foa", {"bound": "clip"}), "Mean") is None
    assert REF.value(F1, AlgorithmSpec("scipy-de"), "Mean") is None
    shifted = Experiment(ProblemSpec("fofly/ShiftedSphere-v0", {"dim": 30}), 60, 1000)
    assert REF.value(shifted, foa, "Mean") is None and REF.problem_label(shifted) is None
    hmfoa = AlgorithmSpec("hmfoa")
    assert REF.value(IK, hmfoa, "SR") == 94 and REF.value(IK, hmfoa, "Best") == pytest.approx(
        4.8294701571e-16
    )
    assert REF.solution(IK, hmfoa) == paper.TABLE5["HMFOA"]
    other_target = Experiment(ProblemSpec("fofly/YuMiIK-v0", {"seed": 1}), 100, 1000)
    assert REF.value(other_target, hmfoa, "SR") is None


def test_table6_is_shown_with_its_misprint_corrected():
    foa = AlgorithmSpec("foa")
    assert REF.pose_error(IK, foa, "oy") == paper.CORRECTIONS["table6"]["FOA"]["oy"]["corrected"]
    assert REF.pose_error(IK, foa, "px") == paper.TABLE6["FOA"]["px"]
    row = paper.TABLE6["HMFOA"]
    assert table6_entry("HMFOA", "position") == pytest.approx(
        math.hypot(row["px"], row["py"], row["pz"]), rel=1e-15
    )
    assert "corrected" in REF.caption(IK)
