"""The example plugin package (examples/plugin): discovered by entry point, run and checked."""

from __future__ import annotations

import numpy as np

import fofly
from fofly.testing import check_algorithm


def test_the_plugin_is_discovered_with_its_distribution(example_plugin):
    info = fofly.algorithms.available()["random-search"]
    assert info.dist == "fofly-example-plugin" == example_plugin["name"]
    assert info.value == "fofly_example_plugin.algorithm:RandomSearch"
    assert info.status == "available"


def test_the_plugin_is_made_by_name_and_runs_through_minimize(example_plugin):
    algo = fofly.algorithms.make("random-search", fofly.make("Sphere", dim=5), pop_size=8)
    assert type(algo).__module__ == "fofly_example_plugin.algorithm"
    res = fofly.minimize("Sphere", "random-search", pop_size=20, max_iter=30, seed=1, runs=2)
    assert res.nit.tolist() == [30, 30] and res.nfev.tolist() == [20 * 31] * 2
    assert res.history.shape == (2, 31) and (np.diff(res.history, axis=1) <= 0).all()
    assert (res.fun < res.history[:, 0]).all()  # 30 more samples improved on the first 20


def test_the_plugin_passes_check_algorithm(example_plugin):
    check_algorithm("random-search")


def test_the_plugin_is_gone_without_the_package():
    assert "random-search" not in fofly.algorithms.available()
