"""ToyAlgo itself: batched runs equal single runs."""

from __future__ import annotations

import fofly


def test_toy_batched_runs_equal_single_runs(toy):
    p = fofly.make("Sphere", dim=4)

    def run(seeds):
        a = fofly.algorithms.make("toy", p, pop_size=5, max_iter=6, seed=seeds, runs=len(seeds))
        while not a.stop:
            X = a.ask()
            a.tell(X, p.evaluate(X))
        return a.best_f

    both = run([3, 4])
    assert both[0] == run([3])[0] and both[1] == run([4])[0]
    assert both[0] != both[1]
