"""The paper's numbers checked against each other (fofly.paper.checks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fofly
from fofly import paper
from fofly.paper import checks


def test_std_bounds_by_hand():
    # values 0, x, ..., 1 (n = 4, mean 0.5): least when the middle two sit at 0.5
    lo, hi = checks.std_bounds(0.0, 1.0, 0.5, 4, ddof=0)
    assert lo == pytest.approx(math.sqrt(0.5 / 4)) and hi == pytest.approx(0.5)
    lo1, _ = checks.std_bounds(0.0, 1.0, 0.5, 4, ddof=1)
    assert lo1 == pytest.approx(math.sqrt(0.5 / 3))
    assert math.isnan(checks.std_bounds(1.0, 2.0, 3.0, 4, ddof=0)[0])  # mean outside
    assert checks.std_bounds(2.0, 2.0, 2.0, 5, ddof=0) == (0.0, 0.0)


def test_table3s_inconsistent_row_is_foas_f1():
    (row,) = checks.inconsistent_rows(ddof=0)
    assert (row.algorithm, row.function) == ("FOA", "f1")
    assert row.std == paper.TABLE3["f1"]["FOA"]["Std"] < row.least
    ddof1 = {(c.algorithm, c.function) for c in checks.inconsistent_rows(ddof=1)}
    assert ("FOA", "f1") in ddof1 and len(ddof1) > 1  # ddof = 1 rules out more rows
    assert ("IFOA", "f1") not in ddof1


def test_the_ik_floor_is_the_l1_floor_not_the_polar_distance():
    floor, polar = checks.ik_floor()
    assert floor == pytest.approx(1.40e-10, rel=2e-3)
    assert polar == pytest.approx(1.534e-10, rel=1e-3) and floor < polar


def test_table6_from_the_kinematics_and_the_misprint():
    p = fofly.make("YuMiIK")
    fk = checks.table6_from_fk(p, "FOA")
    fix = paper.CORRECTIONS["table6"]["FOA"]["oy"]
    assert fk["oy"] == pytest.approx(fix["corrected"], abs=1e-9)
    assert paper.TABLE6["FOA"]["oy"] == pytest.approx(fix["corrected"] / 10)  # as printed
    assert fk["px"] == pytest.approx(paper.TABLE6["FOA"]["px"], abs=1e-6)
    scores = checks.table5_scores(p)
    assert scores["LGMS-FOA"] == pytest.approx(paper.TABLE4["LGMS-FOA"]["Best"], rel=1e-3)


def test_diagonal_best_of_a_shifted_sphere_is_its_centred_shift():
    p = fofly.make("ShiftedSphere", dim=5, shift_seed=3)
    o = p.shift
    assert checks.diagonal_best(p) == pytest.approx(float(((o - o.mean()) ** 2).sum()), rel=1e-9)


def test_recurring_value():
    vals = [1e-10, 2e-10, 0.27912, 0.27895, 0.5, 0.2791]
    assert checks.recurring_value(vals, above=1e-9) == (0.279, 3)
    v, n = checks.recurring_value(np.zeros(3), above=1e-9)
    assert math.isnan(v) and n == 0
