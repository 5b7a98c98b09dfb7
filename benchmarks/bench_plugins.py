"""Benchmark: what the plugin interface costs a run.

- One control step of pure pursuit and of MPC called directly against the same step through
  :class:`parksuite.sim.plugin_guard.GuardedController` (the fault isolation every run now has), on
  the observations of the paper's kinematic closed loop: medians and the ratio.
- The same step of pure pursuit in a plugin's own process (:mod:`parksuite.sim.plugin_process`, the
  isolation every plugin run has; the built-ins stay in the loop's process) against the direct
  call, and the cost of starting and ending that process once per run.
- The same step through an external program, the C example controller
  (``exec:examples/pp_controller``, the line protocol of docs/protocol.md; built with
  ``make -C examples``): the step's median and 99th percentile against the direct call.
- One kinematic run of the paper scenario with the built-in pure pursuit against the same
  class given as a plugin by module path (``parksuite.control.plugin:PP``), the Stanley example
  by file path and the C example as a program: medians of whole ``track()`` calls (plan
  given).
"""

from __future__ import annotations

import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from parksuite.control import Observation
from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import make_controller, track
from parksuite.sim.plugin_guard import GuardedController
from parksuite.sim.plugin_process import PluginProcess
from parksuite.sim.request import TrackRequest

ROUNDS = 7
STANLEY = "examples/stanley.py:Stanley"
ROOT = Path(__file__).resolve().parent.parent
C_PP = f"exec:{ROOT / 'examples' / 'pp_controller'}"


def _observations(sc, pr) -> list[Observation]:
    s = track(TrackRequest(sc, "mpc", plan_result=pr)).series
    return [Observation(t, x, y, th, v, d) for t, x, y, th, v, d in
            zip(s["t"], s["x"], s["y"], s["yaw"], s["v"], s["steer"], strict=True)]


def _step_us(ctrl, obs: list[Observation]) -> float:
    ctrl.reset()
    t0 = time.perf_counter()
    for o in obs:
        ctrl.step(o)
    return (time.perf_counter() - t0) / len(obs) * 1e6


def main() -> None:
    sc = get_scenario("paper")
    pr = plan(sc)
    obs = _observations(sc, pr)
    for kind in ("pp", "mpc"):
        bare, guarded = [], []
        for _ in range(ROUNDS):  # interleaved, so drift in the machine's speed hits both
            bare.append(_step_us(make_controller(kind, sc, pr), obs))
            guarded.append(_step_us(GuardedController(make_controller(kind, sc, pr), kind),
                                    obs))
        b, g = statistics.median(bare), statistics.median(guarded)
        print(f"{kind} step: direct {b:.1f} us, guarded {g:.1f} us median of {ROUNDS} x "
              f"{len(obs)} steps; guard overhead {g - b:+.1f} us ({g / b:.3f}x)")
    direct, isolated, start = [], [], []
    for _ in range(ROUNDS):
        direct.append(_step_us(make_controller("pp", sc, pr), obs))
        t0 = time.perf_counter()
        proc = PluginProcess(lambda: make_controller("pp", sc, pr))
        start.append(time.perf_counter() - t0)
        isolated.append(_step_us(proc, obs))
        t0 = time.perf_counter()
        proc.close()
        start[-1] += time.perf_counter() - t0
    b, i = statistics.median(direct), statistics.median(isolated)
    print(f"pp step in its own process: {i:.1f} us against {b:.1f} us direct, median of "
          f"{ROUNDS} x {len(obs)} steps ({i / b:.2f}x, {i - b:+.1f} us a step); process start "
          f"and end {statistics.median(start) * 1e3:.1f} ms a run")
    subprocess.run(["make", "-C", str(ROOT / "examples"), "--quiet"], check=True)
    each, direct = [], []
    for _ in range(ROUNDS):
        direct.append(_step_us(make_controller("pp", sc, pr), obs))
        ctrl = make_controller(C_PP, sc, pr)
        ctrl.reset()
        ctrl.step(obs[0])  # the segment's reference goes once, before the first step
        for o in obs[1:]:
            t0 = time.perf_counter()
            ctrl.step(o)
            each.append(time.perf_counter() - t0)
    us = np.array(each) * 1e6
    b = statistics.median(direct)
    print(f"pp step in the C program (exec:, JSON lines): median {np.median(us):.1f} us, 99th "
          f"percentile {np.percentile(us, 99):.1f} us over {len(us)} steps, against {b:.1f} us "
          f"direct ({np.median(us) / b:.2f}x)")
    runs: dict[str, list[float]] = {"pp": [], "parksuite.control.plugin:PP": [], STANLEY: [],
                                    C_PP: []}
    for _ in range(ROUNDS):
        for spec, times in runs.items():
            t0 = time.perf_counter()
            track(TrackRequest(sc, spec, plan_result=pr))
            times.append(time.perf_counter() - t0)
    base = statistics.median(runs["pp"])
    for spec, times in runs.items():
        m = statistics.median(times)
        name = "exec:examples/pp_controller" if spec == C_PP else spec
        print(f"track(paper, {name}): median {m * 1e3:.1f} ms ({m / base:.3f}x the built-in pp)")


if __name__ == "__main__":
    main()
