"""Your own optimisation loop over a fofly problem: ask, evaluate, tell.

    python examples/ask_tell.py

Eight independent HMFOA runs on the 30-D Rastrigin function share one loop: every ``ask()``
hands out the candidates of all runs at once (shape ``(runs, n, dim)``) and the problem
evaluates them in one batched call.  The loop stops early once every run is below a target
(``minimize(..., target=...)`` does the same), and shows a checkpoint file: ``algo.save()``
writes the state without pickle, ``Algorithm.load()`` rebuilds the run, which continues
bit for bit.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import fofly
from fofly.algorithms import Algorithm


def main() -> None:
    problem = fofly.make("Rastrigin", dim=30)
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=60, max_iter=1000, seed=7, runs=8)
    target = 1e-8
    with tempfile.TemporaryDirectory() as tmp:
        checkpoint, printed, seen = None, 0, 0
        while not algo.stop:
            X = algo.ask()  # (8, n, 30): n = 60 for Step 1, then one fly per run
            F = problem.evaluate(X)  # (8, n), one vectorised call
            algo.tell(X, F)
            if algo.nit == 50 and checkpoint is None:
                checkpoint = algo.save(Path(tmp) / "hmfoa.npz")  # JSON + arrays, no pickle
            if algo.nit % 25 == 0 and algo.nit > printed:  # nit counts completed iterations
                printed = algo.nit
                best = np.array2string(algo.best_f, precision=2)
                print(f"iteration {printed:4d}: best per run {best}")
            if algo.nit > seen and (algo.best_f <= target).all():  # at an iteration's end
                print(f"all runs below {target:g} after {algo.nit} iterations")
                break
            seen = algo.nit
        print(f"evaluations per run: {algo.nfev.tolist()}")

        # resume the checkpoint: a fresh instance continues exactly as the first did
        again = Algorithm.load(checkpoint)
        res = fofly.minimize(problem, again, target=target)  # or your own ask/tell loop
        print(f"resumed from iteration 50: best per run {np.array2string(res.fun, precision=2)}")
        print(f"the resumed run stopped after {res.nit[0]} iterations, as the first did")


if __name__ == "__main__":
    main()
