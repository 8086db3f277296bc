"""The cma-es and nevergrad baselines: adapters over the real libraries' ask/tell."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fofly
from fofly import bench
from fofly.algorithms.cma_es import pycma_options
from fofly.cli import main
from fofly.testing import CheckProblem, check_algorithm


def _sphere(X):
    return ((np.asarray(X) - 0.7) ** 2).sum(axis=-1)


def test_cma_es_equals_a_plain_pycma_loop_with_the_same_seed():
    import cma  # here, not at collection (1.3 s in every worker)

    lower, upper = np.full(4, -5.0), np.full(4, 5.0)
    algo = fofly.algorithms.make(
        "cma-es",
        bounds=list(zip(lower, upper, strict=True)),
        max_iter=15,
        seed=np.random.default_rng(11),
    )
    rng = np.random.default_rng(11)  # the plain loop, as the adapter documents it
    x0 = rng.uniform(lower, upper)
    es = cma.CMAEvolutionStrategy(x0, 0.25, pycma_options(lower, upper, 4 + 4, rng))
    assert algo.pop_size == 4 + int(3 * math.log(4)) == 8
    for _ in range(16):
        X = algo.ask()
        solutions = es.ask()
        assert np.array_equal(X, np.array(solutions))
        F = _sphere(X)
        algo.tell(X, F)
        es.tell(solutions, F.tolist())
    assert algo.stop and algo.nit == 15
    assert algo.best_f == es.result.fbest
    assert np.array_equal(algo.best_x, es.result.xbest)


def _run(algo):
    sizes = []
    while not algo.stop:
        X = algo.ask()
        sizes.append(X.shape[1])
        algo.tell(X, _sphere(X))
    return sizes


def test_cma_es_ipop_restarts_double_the_population():
    algo = fofly.algorithms.make(
        "cma-es", bounds=[(-1.0, 1.0)] * 2, max_iter=2000, seed=[3], runs=1, restarts=2
    )
    sizes = _run(algo)
    assert list(dict.fromkeys(sizes)) == [6, 12, 24]  # pycma's 4 + 3 ln 2, then x2, x2
    assert algo.nit < 2000  # the third strategy stopped by pycma's own rules
    assert int(algo.nfev[0]) == sum(sizes)
    assert algo.best_f[0] < 1e-10


def test_padding_is_not_counted_when_runs_restart_apart():
    box = [(-1.0, 1.0)] * 2
    kw = {"bounds": box, "max_iter": 400, "restarts": 1}
    both = fofly.algorithms.make("cma-es", seed=[3, 4], runs=2, **kw)
    sizes = _run(both)
    assert len(set(sizes)) > 1  # the runs restarted at different generations: padded asks
    for r, s in enumerate((3, 4)):
        alone = fofly.algorithms.make("cma-es", seed=[s], runs=1, **kw)
        alone_sizes = _run(alone)
        assert int(alone.nfev[0]) == sum(alone_sizes)
        assert both.nfev[r] == alone.nfev[0] and both.best_f[r] == alone.best_f[0]


def test_the_global_numpy_generator_is_never_touched():
    import nevergrad  # imported first: its import is not the adapters' doing

    assert nevergrad.optimizers.registry
    before = np.random.get_state()[1].copy()  # noqa: NPY002 (checking the legacy global)
    for name, hyper in (("cma-es", {"restarts": 1}), ("nevergrad", {"optimizer": "DE"})):
        fofly.minimize(CheckProblem(), name, max_iter=5, seed=0, **hyper)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002


@pytest.mark.parametrize(
    ("name", "hyper"),
    [("cma-es", {}), ("cma-es", {"restarts": 2, "sigma0": 0.05}), ("nevergrad", {})],
)
def test_check_algorithm(name, hyper):
    check_algorithm(name, **hyper)


def test_nevergrad_runs_any_optimiser_by_name():
    p = fofly.make("Sphere", dim=3)
    for optimizer in ("DE", "OnePlusOne"):
        res = fofly.minimize(p, "nevergrad", optimizer=optimizer, pop_size=6, max_iter=20, seed=1)
        assert res.nfev == 6 * 21 and res.nit == 20 and res.fun < 60.0
    a = fofly.minimize(p, "nevergrad", optimizer="PSO", pop_size=5, max_iter=8, seed=[1, 2], runs=2)
    b = fofly.minimize(p, "nevergrad", optimizer="PSO", pop_size=5, max_iter=8, seed=[2])
    assert a.fun[1] == b.fun


@pytest.mark.parametrize(
    ("name", "hyper", "error", "message"),
    [
        ("cma-es", {"sigma0": 0.0}, ValueError, "sigma0 must be > 0"),
        ("cma-es", {"sigma0": 2.0}, ValueError, "fraction of the box width, at most 1"),
        ("cma-es", {"restarts": -1}, ValueError, "restarts must be an integer >= 0"),
        ("cma-es", {"restarts": 1.5}, TypeError, "restarts must be an integer"),
        ("cma-es", {"incpopsize": 0.5}, ValueError, "incpopsize must be >= 1"),
        ("nevergrad", {"optimizer": 3}, TypeError, "optimizer must be a str"),
        ("nevergrad", {"optimizer": "Nope"}, LookupError, "unknown nevergrad optimizer 'Nope'"),
    ],
)
def test_bad_hyper_parameters(name, hyper, error, message):
    with pytest.raises(error, match=message):
        fofly.algorithms.make(name, CheckProblem(), **hyper)


def test_both_appear_in_fofly_bench(tmp_path):
    out = tmp_path / "r.jsonl"
    argv = ["bench", "-a", "cma-es", "nevergrad:optimizer=DE", "-p", "Sphere:dim=3"]
    argv += ["--runs", "2", "--max-iter", "5", "--pop-size", "6", "--in-process", "-q"]
    assert main([*argv, "-o", str(out)]) == 0
    records = bench.read_results(out)
    assert sorted({r.algorithm for r in records}) == ["cma-es", "nevergrad"]
    assert len(records) == 4
    assert all(r.nfev == 6 * 6 for r in records)
