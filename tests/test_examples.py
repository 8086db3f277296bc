"""The examples run as a user runs them (``python examples/...`` from the project root, in
this process: :func:`helpers.scripts.run_script`)."""

from __future__ import annotations

import re

import pytest
from helpers.scripts import ROOT, run_script


def _run(script: str, *args: str) -> str:
    code, out, err = run_script(ROOT / script, *args)
    assert code == 0, err
    return out


@pytest.mark.slow
def test_ask_tell_example_reaches_its_target_and_resumes():
    out = _run("examples/ask_tell.py")
    m = re.search(r"all runs below 1e-08 after (\d+) iterations", out)
    assert m and 0 < int(m.group(1)) < 1000
    evals = re.search(r"evaluations per run: \[([\d, ]+)\]", out).group(1).split(", ")
    assert len(evals) == 8 and len(set(evals)) == 1  # the runs share one loop
    # m (T + 1) for the T completed iterations, plus the flies of the one it stopped in
    nit = int(m.group(1))
    assert 60 * (nit + 1) <= int(evals[0]) < 60 * (nit + 2)
    resumed = re.search(r"resumed from iteration 50: best per run \[([^\]]+)\]", out).group(1)
    assert all(float(v) < 1e-8 for v in resumed.split())
    again = re.search(r"the resumed run stopped after (\d+) iterations", out)
    assert int(again.group(1)) == nit  # the checkpoint continued bit for bit


def test_ik_example_solves_one_and_many_targets():
    out = _run("examples/ik.py", "--runs", "2", "--targets", "3", "--max-iter", "30")
    assert "eq. 25 target, 2 runs of HMFOA x 30 iterations" in out
    assert "3 random reachable targets, one HMFOA run each" in out
    best = float(re.search(r"best fitness ([0-9.e+-]+)", out).group(1))
    assert 0 < best < 5.0  # 30 iterations improve far on a random joint vector (f ~ 5-10)
