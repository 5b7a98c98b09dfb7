"""Benchmark: simulated annealing on w1 with Table 1 settings (2,500 J1 evaluations).

Prints the median of several runs of the plan's annealing (``J1Objective.anneal``: one compiled
loop), of the Python loop (``annealing.anneal``) on the same objective, and of a naive baseline
run in the same process that recomputes f and g derivatives inside every J1 evaluation.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from parksuite.models import get_scenario
from parksuite.planner import anneal
from parksuite.planner.paper.curves import Hybrid, fit_curves
from parksuite.planner.paper.objective import N_GRID, W2, W3, J1Objective, load_kernel


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    sc = get_scenario("paper")
    start, goal = sc.start, sc.goal
    f, g = fit_curves(start, goal)
    load_kernel()  # the compiled J1 from the first objective on, as in a campaign's worker
    obj = J1Objective(f, g, start[0], goal[0])
    xs = np.linspace(goal[0], start[0], N_GRID)

    def naive_j1(w1: float) -> float:
        k = np.abs(Hybrid(f, g, w1).curvature(xs))
        return W2 * (k[0] + k[-1]) + W3 * k.max()

    res = obj.anneal((0.0, 1.0), seed=0)  # loads (or compiles) the kernels
    assert anneal(obj, (0.0, 1.0), seed=0) == res
    compiled = _median_time(lambda: obj.anneal((0.0, 1.0), seed=0), repeats=15)
    loop = _median_time(lambda: anneal(obj, (0.0, 1.0), seed=0), repeats=7)
    naive = _median_time(lambda: anneal(naive_j1, (0.0, 1.0), seed=0), repeats=3)
    print(f"SA on w1, Table 1 ({res.n_evaluations} J1 evaluations on {N_GRID} x samples)")
    print(f"  compiled loop (a plan)  : median {compiled * 1e3:8.1f} ms   (target <= 300 ms)")
    print(f"  Python loop, same J1    : median {loop * 1e3:8.1f} ms   "
          f"({loop / compiled:.2f}x the compiled loop)")
    print(f"  naive (re-derive f, g)  : median {naive * 1e3:8.1f} ms   "
          f"({naive / compiled:.2f}x the compiled loop)")
    print(f"  result w1 = {res.x:.4f}, J1 = {res.fun:.6f} (the same from both loops)")


if __name__ == "__main__":
    main()
