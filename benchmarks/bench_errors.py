"""Benchmark: what the error model and the state estimator cost in a MuJoCo closed loop.

Runs the Apollo kit's MPC loop in MuJoCo with ``ideal`` (the baseline: no error layer) and
with ``apollo-kit-real`` (sensors, EKF with delayed fixes, actuation path), interleaved in
rounds, and prints the median wall time per control step of each and their ratio within a
round. The start-pose error is left out so that both runs drive the same manoeuvre.

The noisy run's extra time has two parts: the error layer itself (sensors, estimator, the
actuation path around the plant's own stepping), timed inside the run, and the controller's
extra work on noisy input (OSQP needs more iterations when the state jitters). Target: the
error layer costs less than 15 % of the run's wall time.
"""

from __future__ import annotations

import dataclasses
import statistics
import time

from parksuite.sim.physics import gl

gl.configure()

from parksuite.models import get_scenario  # noqa: E402
from parksuite.planner import plan  # noqa: E402
from parksuite.sim import track  # noqa: E402
from parksuite.sim.errors.actuators import Actuators  # noqa: E402
from parksuite.sim.errors.profiles import ErrorProfile, StartErrors, load_profile  # noqa: E402
from parksuite.sim.errors.sensors import Sensing  # noqa: E402
from parksuite.sim.request import TrackRequest  # noqa: E402

ROUNDS = 11


class _Clock:
    """Time spent in the error layer: Sensing.observe, and Actuators.apply less the plant's
    own advance inside it."""

    def __init__(self) -> None:
        self.layer = 0.0
        self._observe, self._apply = Sensing.observe, Actuators.apply
        clock = self

        def observe(sensing, obs):
            t0 = time.perf_counter()
            out = clock._observe(sensing, obs)
            clock.layer += time.perf_counter() - t0
            return out

        def apply(acts, *args):
            plant_advance = acts.plant.advance
            inner = 0.0

            def advance(*a):
                nonlocal inner
                t1 = time.perf_counter()
                plant_advance(*a)
                inner += time.perf_counter() - t1

            acts.plant.advance = advance
            t0 = time.perf_counter()
            clock._apply(acts, *args)
            clock.layer += time.perf_counter() - t0 - inner
            del acts.plant.advance

        Sensing.observe, Actuators.apply = observe, apply


def _per_step(sc, pr, errors: ErrorProfile, seed: int, clock: _Clock) -> tuple[float, float]:
    clock.layer = 0.0
    t0 = time.perf_counter()
    res = track(TrackRequest(sc, "mpc", sim="mujoco", plan_result=pr, errors=errors, seed=seed))
    wall = time.perf_counter() - t0
    return wall / res.series["t"].size, clock.layer / wall


def main() -> None:
    sc = get_scenario("apollo-kit")
    pr = plan(sc)
    real = dataclasses.replace(load_profile("apollo-kit-real"), start=StartErrors())
    ideal = ErrorProfile()
    clock = _Clock()
    _per_step(sc, pr, real, 0, clock)  # warm-up (caches, imports)
    base, noisy, ratios, shares = [], [], [], []
    for i in range(ROUNDS):
        b, _ = _per_step(sc, pr, ideal, i, clock)
        n, share = _per_step(sc, pr, real, i, clock)
        base.append(b)
        noisy.append(n)
        ratios.append(n / b)
        shares.append(share)
    b, n, r = statistics.median(base), statistics.median(noisy), statistics.median(ratios)
    share = statistics.median(shares)
    print(f"MuJoCo MPC loop, Apollo kit, {ROUNDS} interleaved rounds (median wall per step):")
    print(f"  ideal (baseline)     {b * 1e6:8.1f} us")
    print(f"  apollo-kit-real      {n * 1e6:8.1f} us")
    print(f"  ratio within rounds  {r:8.3f}  (all extra time: {100 * (1 - 1 / r):.1f} % of the "
          "noisy run)")
    print(f"  error layer itself   {100 * share:8.1f} % of the noisy run's wall time "
          "(target < 15 %)")


if __name__ == "__main__":
    main()
