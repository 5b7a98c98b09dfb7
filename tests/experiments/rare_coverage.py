"""The rare-event estimators' coverage on the flat-with-jump cases (tests/experiments/
flat_cases.py): per method, shape and p, over repeated seeds, how often the 95 % interval holds
the truth, how often the estimate is flagged unreliable, and how often it is a confident wrong
number (not flagged, interval missing p). Cross-entropy that spends its budget without reaching
the failure domain gives no estimate ("spent").

    python tests/experiments/rare_coverage.py [--reps 200] [--ce-reps 40] [--methods subset,ce]

Prints a Markdown table. About 1 min for subset simulation at 200 repetitions, 3 min for
cross-entropy at 40, on two cores.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from flat_cases import PROBABILITIES, SHAPES, case  # beside this script

from parksuite.experiments.rare.cross_entropy import cross_entropy
from parksuite.experiments.rare.estimate import BudgetSpent
from parksuite.experiments.rare.subset import subset_simulation

N = 1000  # runs per level or iteration
CE_BUDGET = 20_000
SUBSET_LEVELS = 19  # 20 levels of 1000: at most 18,100 runs


def run(method: str, g, dim: int, seed: int):
    if method == "subset":
        return subset_simulation(g, dim, N, np.random.default_rng(seed),
                                 max_levels=SUBSET_LEVELS)
    try:
        return cross_entropy(g, dim, N, seed, budget=CE_BUDGET)
    except BudgetSpent:
        return None


def row(method: str, shape: str, p: float, reps: int) -> list[str]:
    dim, g = case(shape, p)
    est = [run(method, g, dim, k) for k in range(reps)]
    done = [e for e in est if e is not None]
    held = [e.ci95[0] <= p <= e.ci95[1] for e in done]
    flagged = [not e.reliable for e in done]
    wrong = sum(h is False and f is False for h, f in zip(held, flagged, strict=True))
    trusted = [h for h, f in zip(held, flagged, strict=True) if not f]
    med = np.median([e.p for e in done]) / p if done else float("nan")

    def pct(x: float) -> str:
        return f"{100 * x:.1f}"
    return [method, shape, f"{p:.0e}", str(reps), str(reps - len(done)),
            pct(np.mean(held)) if done else "-", pct(np.mean(flagged)) if done else "-",
            pct(np.mean(trusted)) if trusted else "-", pct(wrong / reps), f"{med:.3g}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--ce-reps", type=int, default=40)
    ap.add_argument("--methods", default="subset,ce")
    args = ap.parse_args(argv)
    out = ["| method | shape | p | seeds | spent | interval holds % | flagged % | holds when "
           "not flagged % | confident and wrong % | median estimate / p |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for method in args.methods.split(","):
        reps = args.reps if method == "subset" else args.ce_reps
        for shape in SHAPES:
            for p in PROBABILITIES:
                out.append("| " + " | ".join(row(method, shape, p, reps)) + " |")
                sys.stdout.write(out[-1] + "\n")
                sys.stdout.flush()
    sys.stdout.write("\n" + "\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
