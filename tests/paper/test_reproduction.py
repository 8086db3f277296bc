"""REPRODUCTION.md: its structured numbers, and one golden file from a small synthetic set.

Regenerate the golden file after an intended change of the template or the writer with
``FOFLY_UPDATE_GOLDEN=1 python -m pytest tests/paper/test_reproduction.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import fisher_exact

import fofly
from fofly import paper
from fofly.bench import RunRecord
from fofly.paper import checks
from fofly.paper.reproduction import compute_numbers, render_reproduction, verdict

GOLDEN = Path(__file__).parent / "golden" / "reproduction_short.md"
VECTOR = {"rand3": "vector", "rand5": "vector"}
SHIFTED_SPHERE = fofly.make("ShiftedSphere", dim=30)
DIAGONAL = checks.diagonal_best(SHIFTED_SPHERE)
IK_HMFOA = [1.4e-10, 1.5e-10, 0.2791, 0.2789, 1.45e-10]
IK_VECTOR = [1.41e-10, 0.2790, 0.5, 1.42e-10]


def _rec(best_f, seed, algorithm="foa", problem="fofly/Sphere-v0", **kw):
    kwargs = kw.pop("kwargs", {"dim": 30} if "YuMiIK" not in problem else {})
    ik = "YuMiIK" in problem
    return RunRecord(
        algorithm=algorithm,
        problem={"id": problem, "kwargs": kwargs},
        pop_size=100 if ik else 60,
        max_iter=10,
        seed=seed,
        best_f=float(best_f),
        best_x=list(paper.TABLE5["HMFOA"]) if ik else [0.0] * 30,
        nfev=660,
        nit=10,
        curve=np.array([10.0, 1.0, best_f]),
        hyper=kw.pop("hyper", {}),
        optimum=0.0,
        wall_s=0.25,
        batch=2,
    )


def _records():
    recs = []
    for s in range(2):
        recs.append(_rec(4.6e-4, s))  # FOA f1: the paper's mean 4.62e-4
        recs.append(_rec(0.0, s, "hmfoa", "fofly/Rosenbrock-v0"))
        recs.append(_rec([28.0, 27.0][s], s, "hmfoa", "fofly/Rosenbrock-v0", hyper=VECTOR))
        recs.append(_rec(5.0, s, "foa", "fofly/ShiftedSphere-v0"))
        recs.append(_rec(DIAGONAL, s, "hmfoa", "fofly/ShiftedSphere-v0"))
        recs.append(_rec([100.0, 200.0][s], s, "hmfoa", "fofly/ShiftedSphere-v0", hyper=VECTOR))
        recs.append(_rec([0.5, 0.6][s], s, "scipy-de", "fofly/YuMiIK-v0"))
    recs += [_rec(f, s, "hmfoa", "fofly/YuMiIK-v0") for s, f in enumerate(IK_HMFOA)]
    recs += [_rec(f, s, "hmfoa", "fofly/YuMiIK-v0", hyper=VECTOR) for s, f in enumerate(IK_VECTOR)]
    return recs


@pytest.fixture(scope="module")
def numbers():
    return compute_numbers(_records())


def test_verdicts_by_hand():
    assert verdict(4.8e-4, 4.6e-4) == ("✓", "×1")
    assert verdict(2.0, 0.25) == ("✓", "×8")
    assert verdict(28.0, 0.0) == ("✗", "28 vs 0")
    assert verdict(0.0, 3e-13) == ("≈0", "0 vs 3.000e-13")
    assert verdict(1e-20, 1e-13) == ("≈0", "1.000e-20 vs 1.000e-13")
    assert verdict(1e-10, 2e-3) == ("✗", "×5e-08")
    assert verdict(1.0, None) == ("", "")


def test_table3_verdicts_and_counts(numbers):
    g = numbers["glance"]
    assert g["f1"]["foa"]["mark"] == "✓" and g["f1"]["foa"]["measured"] == 4.6e-4
    assert g["f2"]["hmfoa"]["mark"] == "≈0"  # the paper's reading: 0 on f2 like the paper
    assert numbers["table3_counts"] == {"means": 2, "match": 1, "zero": 1, "miss": 0}


def test_both_readings_of_hmfoa(numbers):
    f2 = numbers["readings"]["f2"]
    assert f2["default"] == {"n": 2, "mean": 0.0, "near_zero": 2, "zeros": 2}
    assert f2["vector"]["mean"] == 27.5 and f2["vector"]["zeros"] == 0


def test_the_shifted_evidence_the_diagonals_best_point(numbers):
    d = numbers["diagonal"]["f1"]
    assert d["diagonal_best"] == pytest.approx(DIAGONAL)
    assert (d["hits"], d["n"], d["vector_hits"], d["vector_n"]) == (2, 2, 0, 2)


def test_ik_success_rate_and_the_recurring_local_minimum(numbers):
    ik = numbers["ik"]["default"]
    assert ik["n"] == 5 and ik["sr"] == 60.0
    assert (ik["local_min"], ik["local_min_runs"]) == (0.279, 2)
    assert ik["mean"] == pytest.approx(np.mean(IK_HMFOA))
    assert ik["ratio"] == pytest.approx(np.mean(IK_HMFOA) / paper.TABLE4["HMFOA"]["Mean"])
    assert ik["fisher_p"] == pytest.approx(fisher_exact([[3, 2], [47, 3]]).pvalue)
    v = numbers["ik"]["vector"]
    assert (v["n"], v["sr"], v["local_min"], v["local_min_runs"]) == (4, 50.0, 0.279, 1)


def test_the_papers_own_numbers(numbers):
    assert numbers["ik_floor_l1"] == pytest.approx(1.40e-10, rel=2e-3)
    assert numbers["ik_floor_polar"] == pytest.approx(1.534e-10, rel=1e-3)
    assert numbers["std_inconsistent"][0] == ["FOA f1"]
    assert numbers["oy"]["fk"] == pytest.approx(-0.2393223149, abs=1e-9)
    assert numbers["oy"]["corrected"] == -0.2393223149
    assert set(numbers["table5_match"]) == {"LGMS-FOA", "AE-LGMS-FOA"}


def test_golden_document(tmp_path):
    text, figures, _ = render_reproduction(_records(), tmp_path / "R.md", figures=False)
    assert figures == []
    if os.environ.get("FOFLY_UPDATE_GOLDEN"):
        GOLDEN.write_text(text)
    assert text == GOLDEN.read_text()
