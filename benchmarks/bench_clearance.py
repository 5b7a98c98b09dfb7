"""Benchmark: the footprint clearance checks of a closed-loop run, beside a baseline revision
(checked out into a temporary folder and timed in a subprocess of this run, on the same
poses).

Three checks, each on the paper car and the Apollo kit with their kerbs and neighbours:

- a run's per-obstacle clearances over its control instants (``clearance(...,
  per_pose=False)``, what every run reports);
- a plan's clearance over its samples (the same call, what every plan and replan checks);
- the single-pose check at each control instant (``pose_clearance``, what the kinematic plant
  asks at every control instant and substep near the obstacles).

The poses are one MuJoCo MPC run's and the plan's, made once here and handed to both trees.
Medians of ``--repeats`` passes; the ratio is the baseline's time over this tree's.

    python benchmarks/bench_clearance.py [--baseline REV] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from baseline_tree import checkout, run_in
from cli_args import positive_int

from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import track
from parksuite.sim.request import TrackRequest

BASELINE_REV = "0b60c69"  # main before the clearance checks were trimmed (issue 26)
CARS = ("paper", "apollo-kit")

# run in either tree: each check's median time over the poses in the .npz files, in ms
_TIMING_SCRIPT = r"""
import json, statistics, sys, time
import numpy as np
from parksuite.models import get_scenario
from parksuite.planner import clearance, pose_clearance
out = {}
repeats = int(sys.argv[2])
for name, path in json.loads(sys.argv[1]).items():
    sc, poses = get_scenario(name), np.load(path)
    v, obs = sc.vehicle, sc.obstacles()
    def med(f):
        f()
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter(); f(); ts.append(time.perf_counter() - t0)
        return statistics.median(ts) * 1e3
    run = [poses[k] for k in ("run_x", "run_y", "run_yaw")]
    path_ = [poses[k] for k in ("plan_x", "plan_y", "plan_yaw")]
    pts = list(zip(*(a.tolist() for a in run)))
    out[name] = {
        "run": med(lambda: clearance(v, obs, *run, per_pose=False)),
        "plan": med(lambda: clearance(v, obs, *path_, per_pose=False)),
        "pose": med(lambda: [pose_clearance(v, obs, *p) for p in pts]) / len(pts) * 1e3,
    }
print(json.dumps(out))
"""
LABELS = {"run": "a run's clearances (ms)", "plan": "a plan's clearance (ms)",
          "pose": "one pose (us)"}


def _poses(folder: Path) -> dict[str, str]:
    """One MuJoCo MPC run and its plan per car, saved as .npz; {car: path}."""
    out = {}
    for name in CARS:
        sc = get_scenario(name)
        pr = plan(sc)
        s = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=pr)).series
        p = pr.path_segments[0].path
        path = folder / f"{name}.npz"
        np.savez(path, run_x=s["x"], run_y=s["y"], run_yaw=s["yaw"], plan_x=p.x, plan_y=p.y,
                 plan_yaw=p.yaw)
        out[name] = str(path)
    return out


def _time(tree: Path, poses: dict[str, str], repeats: int) -> dict | None:
    """The timings in ``tree``; None (and the error's last line on stderr) where its code
    cannot run them (a revision without these checks)."""
    r = run_in(tree, _TIMING_SCRIPT, json.dumps(poses), str(repeats), check=False)
    if r.returncode:
        last = (r.stderr.strip().splitlines() or ["no output"])[-1]
        sys.stderr.write(f"bench_clearance: the checks failed in {tree}: {last}\n")
        return None
    return json.loads(r.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_REV)
    ap.add_argument("--repeats", type=positive_int, default=30, help="passes per check (>= 1)")
    args = ap.parse_args()
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        poses = _poses(Path(tmp))
        with checkout(args.baseline, "bench_clearance") as tree:
            old = _time(tree, poses, args.repeats) if tree is not None else None
        new = _time(root, poses, args.repeats)
    if new is None:
        sys.exit(1)
    print(f"footprint clearance, medians of {args.repeats} passes; baseline {args.baseline}")
    for name in CARS:
        for key, label in LABELS.items():
            line = f"  {name:10s} {label:24s} {new[name][key]:8.3f}"
            if old is not None:
                line += (f"   baseline {old[name][key]:8.3f}   "
                         f"{old[name][key] / new[name][key]:.2f}x faster")
            print(line)


if __name__ == "__main__":
    main()
