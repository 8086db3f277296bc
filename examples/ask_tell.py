"""Your own optimisation loop over a fofly problem: ask, evaluate, tell.

    python examples/ask_tell.py

Eight independent HMFOA runs on the 30-D Rastrigin function share one loop: every ``ask()``
hands out the candidates of all runs at once (shape ``(runs, n, dim)``) and the problem
evaluates them in one batched call.  The loop stops early once every run is below a target
(a rule ``minimize()`` does not have), and shows a checkpoint/resume with ``state_dict()``.
"""

from __future__ import annotations

import numpy as np

import fofly


def main() -> None:
    problem = fofly.make("Rastrigin", dim=30)
    algo = fofly.algorithms.make("hmfoa", problem, pop_size=60, max_iter=1000, seed=7, runs=8)
    target = 1e-8
    checkpoint, shown = None, 0
    while not algo.stop:
        X = algo.ask()  # (8, n, 30): n = 60 for Step 1, then one fly per run
        F = problem.evaluate(X)  # (8, n), one vectorised call
        algo.tell(X, F)
        if algo.nit == 200 and checkpoint is None:
            checkpoint = algo.state_dict()  # plain arrays and numbers, no pickle
        if algo.nit % 100 == 0 and algo.nit > shown:  # nit counts completed iterations
            shown = algo.nit
            print(f"iteration {shown:4d}: best per run {np.array2string(algo.best_f, precision=2)}")
        if (algo.best_f < target).all():
            print(f"all runs below {target:g} after {algo.nit} iterations")
            break
    print(f"evaluations per run: {algo.nfev.tolist()}")

    # resume the checkpoint in a fresh instance: it continues exactly as the first did
    again = fofly.algorithms.make("hmfoa", problem, pop_size=60, max_iter=1000, seed=0, runs=8)
    again.load_state_dict(checkpoint)
    res = fofly.minimize(problem, again)  # or continue with your own ask/tell loop
    print(f"resumed from iteration 200: best per run {np.array2string(res.fun, precision=2)}")


if __name__ == "__main__":
    main()
