"""Qualitative behaviour at the paper's settings (D = 30, m = 60, T = 1000), docs/spec.md §2-§10.

Each test runs a few batched runs (one ask/tell loop for all of them).  The expected
magnitudes are the spec's [NUM] checks and the paper's Table 3, copied here (tests do not read
the shared spec): they are bands around the recorded behaviour, not fitted results.
"""

from __future__ import annotations

import numpy as np
import pytest

import fofly

D, M, T = 30, 60, 1000

# The paper's Table 3 means (HMFOA paper) for the rows checked below.
PAPER_F1 = {
    "FOA": 4.623815e-4,
    "LGMS-FOA": 5.019091e-40,
    "AE-LGMS-FOA": 3.351138e-18,
    "IFOA": 1.387048e-4,
    "SFOA": 3.721975e-5,
    "HMFOA": 0.0,
}


def run(name, problem, runs=4, seed=2020, target=None, **hyper):
    """The final best of ``runs`` batched runs, plus the algorithm (paper settings).

    With ``target``, the runs stop once every one of them reached it (within the paper's
    ``T`` iterations): the check "reaches exactly 0" without the iterations after it."""
    if isinstance(problem, str):
        problem = fofly.make(problem, dim=D)
    res = fofly.minimize(
        problem, name, pop_size=M, max_iter=T, seed=seed, runs=runs, target=target, **hyper
    )
    assert res.success and (res.nit <= T).all()
    assert target is not None or (res.nit == T).all()
    return res


# -- HMFOA (docs/spec.md §7) ----------------------------------------------------------------
@pytest.mark.parametrize("function", ["Sphere", "Rastrigin"])
def test_hmfoa_reaches_exactly_zero_on_origin_optimum_functions(function):
    res = run("hmfoa", function, runs=3, target=0.0)
    assert (res.fun == 0.0).all()  # the paper's "0" rows: an exact floating-point 0
    assert res.history[:, 0].min() > 1.0  # ... from a random start far from it


@pytest.mark.slow
def test_hmfoa_reproduces_the_papers_rosenbrock_zero_only_with_a_scalar_rand5():
    """docs/spec.md §7, §10.2: the paper reports 0 (std 0): the scalar rand5 restarts search
    the box diagonal, which holds (1, ..., 1); the translation-fair vectors end near 28."""
    paper = run("hmfoa", "Rosenbrock", runs=3, target=0.0)
    assert (paper.fun == 0.0).all()
    fair = run("hmfoa", "Rosenbrock", runs=3, rand3="vector", rand5="vector")
    assert ((fair.fun > 20.0) & (fair.fun < 29.0)).all()  # f(0) = 29, f(1, ..., 1) = 0


@pytest.mark.slow
def test_hmfoa_stalls_far_from_zero_on_the_shifted_sphere():
    """docs/spec.md §7: the personal bests collapse, Delta = 0, and nothing moves any more."""
    problem = fofly.make("ShiftedSphere", dim=D)
    res = run("hmfoa", problem, runs=3)
    assert (res.fun > 100.0).all()
    pb = res.algorithm._pb
    assert np.ptp(pb, axis=1).max() < 1e-6  # all m personal bests are one point
    h = res.history
    assert ((h[:, 700] - h[:, -1]) <= 1e-9 * h[:, -1]).all()  # no progress after t = 700


@pytest.mark.slow  # two full HMFOA batches on f8: ~2 x 60 000 sequential fly-steps
def test_hmfoa_scalar_readings_reproduce_the_papers_schaffer_zero_the_vectors_do_not():
    """docs/spec.md §7: the readings differ on f8 (the paper: 0 in all 50 runs)."""
    scalar = run("hmfoa", "Schaffer", runs=3, target=0.0)
    vector = run("hmfoa", "Schaffer", runs=3, rand3="vector", rand5="vector")
    assert (scalar.fun == 0.0).all()
    assert (vector.fun > 1.0).all()


def test_hmfoa_realtime_and_generation_updates_differ():
    problem = fofly.make("Sphere", dim=5)
    rt = fofly.minimize(problem, "hmfoa", pop_size=10, max_iter=30, seed=1, runs=2)
    gen = fofly.minimize(
        problem, "hmfoa", pop_size=10, max_iter=30, seed=1, runs=2, update="generation"
    )
    assert rt.nfev.tolist() == gen.nfev.tolist() == [310, 310]
    assert not np.array_equal(rt.history, gen.history)
    assert np.array_equal(rt.history[:, 0], gen.history[:, 0])  # the same Step 1


# -- FOA (docs/spec.md §2) ------------------------------------------------------------------
def test_foa_matches_the_papers_drift_limited_rows_and_stays_positive_under_clip():
    res = run("foa", "Sphere")
    assert 0.8 * PAPER_F1["FOA"] < res.fun.min() <= res.fun.max() < 1.25 * PAPER_F1["FOA"]
    assert np.ptp(res.fun) < 0.1 * res.fun.mean()  # the paper's tiny spread
    assert (res.x > 0).all()  # S = 1/Dist > 0: never a coordinate <= 0 under clip
    # the drift bound: after T generations S_j >= 1 / (sqrt(2) (T + 11))
    assert (res.x >= 1.0 / (np.sqrt(2.0) * (T + 11))).all()


def test_foa_shared_step_does_not_match_the_seed():
    res = run("foa", "Sphere", runs=2, step="shared")
    assert (res.fun < 0.2 * PAPER_F1["FOA"]).all()  # spec: ~2e-5, far below the paper's 4.6e-4


def test_foa_rule21_can_produce_values_below_zero_clip_cannot():
    """docs/spec.md §2, §10.4: only a repair such as rule21 reaches the negative half of the box."""
    box = [(-0.05, 0.05)] * 5  # S = 1/Dist ~ 0.1 lies above the box
    for bound, negative in (("clip", False), ("rule21", True)):
        algo = fofly.algorithms.make(
            "foa", bounds=box, pop_size=20, max_iter=10, seed=0, runs=2, bound=bound
        )
        seen = []
        while not algo.stop:
            X = algo.ask()
            seen.append(X)
            algo.tell(X, (X * X).sum(-1))
        assert (np.concatenate(seen, axis=1) <= 0).any() == negative


def test_foa_fails_when_the_optimum_is_not_near_zero_plus():
    """docs/spec.md §2: not translation-invariant; on the shifted sphere it makes no progress."""
    res = run("foa", fofly.make("ShiftedSphere", dim=D), runs=2)
    assert (res.fun > 1e3).all()


# -- LGMS-FOA, AE-LGMS-FOA (docs/spec.md §3, §4) --------------------------------------------
def test_lgms_incumbent_start_reproduces_the_seeds_1e_40():
    res = run("lgms-foa", "Sphere")
    assert ((res.fun > 1e-41) & (res.fun < 1e-38)).all()  # the paper's mean 5.0e-40


def test_lgms_best_fly_start_is_far_from_the_seed():
    """docs/spec.md §3: LGMSFOA.m's unconditional jump gives f3 ~ 2e3-3e3 (seed mean 0.92)."""
    inc = run("lgms-foa", "Schwefel12", runs=2)
    jump = run("lgms-foa", "Schwefel12", runs=2, start="best-fly")
    assert (inc.fun < 5.0).all()
    assert (jump.fun > 100.0).all()


def test_ae_lgms_reconstruction_matches_the_papers_1e_18():
    res = run("ae-lgms-foa", "Sphere")
    assert ((res.fun > 1e-20) & (res.fun < 1e-16)).all()  # the paper: 1.9e-19 .. 1.8e-17


# -- IFOA, SFOA (docs/spec.md §5, §6) -------------------------------------------------------
def test_ifoa_default_drifts_slower_than_foa_and_h2_matches_the_paper():
    foa = run("foa", "Sphere", runs=2)
    ifoa = run("ifoa", "Sphere", runs=2)
    ifoa2 = run("ifoa", "Sphere", runs=2, h=2.0)
    assert (ifoa.fun > foa.fun.max()).all()  # spec: ~6.2e-4 vs FOA's ~4.8e-4
    paper = PAPER_F1["IFOA"]
    assert ((ifoa2.fun > 0.8 * paper) & (ifoa2.fun < 1.4 * paper)).all()


def test_sfoa_quadrant_signs_reach_negative_values_and_h35_matches_the_paper():
    res = run("sfoa", "Sphere", runs=2, h=3.5)
    paper = PAPER_F1["SFOA"]
    assert ((res.fun > 0.8 * paper) & (res.fun < 1.4 * paper)).all()  # spec: ~4.0e-5
    assert (res.x < 0).any()  # the sign lives in the swarm location
    f3 = run("sfoa", "Schwefel12", runs=2, h=3.5)
    assert (f3.fun < res.fun).all()  # the paper's f3/f1 ~ 0.57: an optimised sign pattern
