"""Benchmark: the search planner's planning time on the tight slots and the TPCAP cases, beside
the planner of a baseline revision (checked out into a temporary folder and timed in a
subprocess of this run).

Cases: the paper car in the ISO 16787 slot (L + 0.25 L, depth W + 0.2 m) and in L + 0.8 m,
both with the kerb, at the matrix's three start gaps; the Apollo kit at L + 0.399 m (the
construction's smallest in 8 gear changes); and every TPCAP case file in ``--tpcap DIR``, with
its slot class (``parksuite.models.slot_class.classify``). For each: the median and worst of
``--repeats`` runs (the planner's cache cleared), the gear changes and the method; then the
baseline's time on the same case and the ratio. Targets: the tight slots median <= 1 s and
worst <= 3 s; the TPCAP cases that park, median <= 0.2 s and worst <= 1 s.

    python benchmarks/bench_search.py [--tpcap DIR] [--baseline REV] [--repeats N]

The TPCAP case files are not in this repository: fetch them from
https://github.com/libai1943/TPCAP_benchmarks (``--tpcap`` points at the folder of
``Case1.csv`` ...; its default is the environment's ``TPCAP_CASES``, so that ``make bench``
times them where that names a folder). ``--baseline none`` skips the baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

from baseline_tree import checkout, run_in
from cli_args import positive_int

from parksuite.experiments.matrix import cell_scenario
from parksuite.models import get_scenario
from parksuite.models.slot_class import classify
from parksuite.models.tpcap import read_case
from parksuite.planner.planners import cached_search, plan_search

BASELINE_REV = "9ea1bb8"  # main before the TPCAP run (issue 39): its planner as it was

# run inside the baseline's checkout: the old planner on each case, its time and outcome
_BASELINE_SCRIPT = r"""
import json, sys, time
from parksuite.experiments.matrix import cell_scenario
from parksuite.models import get_scenario
from parksuite.models.tpcap import read_case
from parksuite.planner.planners import cached_search, plan_search
out = []
for spec in json.loads(sys.argv[1]):
    if spec["kind"] == "cell":
        sc = cell_scenario(get_scenario(spec["car"]), spec["d"], "iso", spec["gap"], "right",
                           "with")
    else:
        sc = read_case(spec["file"])
    cached_search.cache_clear()
    t0 = time.perf_counter()
    p = plan_search(sc)
    out.append({"time_s": time.perf_counter() - t0, "feasible": bool(p.feasible),
                "gear_changes": p.gear_changes if p.segments else None})
print(json.dumps(out))
"""


def cases(tpcap: Path | None) -> list[tuple[str, dict]]:
    """(label, spec) of every case; a spec builds the scenario here and in the baseline."""
    out = []
    paper, kit = get_scenario("paper"), get_scenario("apollo-kit")
    L = paper.vehicle.length
    for label, d in (("ISO 16787", 0.25 * L), ("L + 0.8 m", 0.8)):
        for gap in (0.5, 1.0, 1.5):
            out.append((f"paper, {label}, kerb, gap {gap} m",
                        {"kind": "cell", "car": "paper", "d": d, "gap": gap}))
    k = kit.vehicle.length / L
    out.append(("apollo kit, L + 0.399 m, kerb, gap 0.33 m",
                {"kind": "cell", "car": "apollo-kit", "d": 1.2 * k, "gap": 1.0 * k}))
    if tpcap is not None:
        files = sorted(tpcap.glob("Case*.csv"), key=lambda p: int(p.stem[4:]))
        for f in files:
            out.append((f"TPCAP {f.stem} ({classify(read_case(f)).value})",
                        {"kind": "tpcap", "file": str(f)}))
    return out


def scenario_of(spec: dict):
    if spec["kind"] == "cell":
        return cell_scenario(get_scenario(spec["car"]), spec["d"], "iso", spec["gap"],
                             "right", "with")
    return read_case(spec["file"])


def baseline_times(rev: str, specs: list[dict]) -> list[dict] | None:
    """The baseline revision's planner on ``specs``, run from a temporary checkout."""
    with checkout(rev, "bench_search") as tree:
        if tree is None:
            return None
        run = run_in(tree, _BASELINE_SCRIPT, json.dumps(specs))
        return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    env = os.environ.get("TPCAP_CASES")
    ap.add_argument("--tpcap", type=Path, default=Path(env) if env else None,
                    help="folder of TPCAP Case*.csv (default: $TPCAP_CASES)")
    ap.add_argument("--baseline", default=BASELINE_REV, help="revision to compare (or none)")
    ap.add_argument("--repeats", type=positive_int, default=3, help="runs per case (>= 1)")
    args = ap.parse_args()
    if args.tpcap is not None and not any(args.tpcap.glob("Case*.csv")):
        given = "--tpcap" if "--tpcap" in sys.argv else "TPCAP_CASES"
        ap.error(f"{given} {args.tpcap}: no Case*.csv there; fetch them from "
                 "https://github.com/libai1943/TPCAP_benchmarks")
    todo = cases(args.tpcap)
    base = None if args.baseline == "none" else baseline_times(args.baseline,
                                                                [s for _, s in todo])
    medians, worsts, tp_med, tp_worst = [], [], [], []
    print(f"{'case':44s} {'median s':>9s} {'worst s':>8s} {'gears':>5s} {'method':24s}"
          f"{'baseline s':>11s} {'ratio':>7s}")
    for k, (label, spec) in enumerate(todo):
        sc = scenario_of(spec)
        times, plan = [], None
        for _ in range(args.repeats):
            cached_search.cache_clear()  # time the planner itself, not its cache
            t0 = time.perf_counter()
            plan = plan_search(sc)
            times.append(time.perf_counter() - t0)
        med, worst = statistics.median(times), max(times)
        if spec["kind"] == "tpcap":
            if plan.feasible:
                tp_med.append(med)
                tp_worst.append(worst)
        else:
            medians.append(med)
            worsts.append(worst)
        gears = str(plan.gear_changes) if plan.feasible else "-"
        line = f"{label:44s} {med:9.3f} {worst:8.3f} {gears:>5s} {plan.search.method:24s}"
        if base is not None:
            b = base[k]
            bg = b["gear_changes"] if b["feasible"] else "-"
            line += f"{b['time_s']:9.3f} ({bg}) {b['time_s'] / med:6.1f}x"
        print(line)
    print(f"tight slots ({len(medians)}): median of medians {statistics.median(medians):.3f} s, "
          f"worst {max(worsts):.3f} s (target: median <= 1 s, worst <= 3 s)")
    if tp_med:
        print(f"TPCAP cases that park ({len(tp_med)}): median of medians "
              f"{statistics.median(tp_med):.3f} s, worst {max(tp_worst):.3f} s (target: median "
              "<= 0.2 s, worst <= 1 s)")


if __name__ == "__main__":
    main()
