"""The closed loop over a batch of cars (parksuite.sim.batch): cars that end at different
times, a car that faults or raises among others, refilling, plugins, and the records of a
campaign at K = 8 against K = 1, number for number."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from empty_world import EmptyWorldPlant

from parksuite.control import Reference
from parksuite.control.plugin import PP
from parksuite.experiments.campaign.driver import tasks_of
from parksuite.experiments.campaign.runner import run_batch
from parksuite.experiments.campaign.spec import spec_from_dict
from parksuite.models import get_scenario
from parksuite.planner import Path as PlanPath
from parksuite.sim import Status, TrackRequest, track
from parksuite.sim.batch import Batch, drive
from parksuite.sim.errors.profiles import load_profile
from parksuite.sim.loop import CarLoop
from parksuite.sim.runner import track_many

CAR = get_scenario("paper").vehicle
DT = 0.05
STANLEY = str(Path(__file__).resolve().parents[2] / "examples" / "stanley.py") + ":Stanley"
# what a run measures of the machine, not of the car: left out of every comparison
TIMING = ("wall_s", "real_time_factor", "mpc_step_ms_median", "mpc_step_ms_p99", "solve_ms")


class Plant(EmptyWorldPlant):
    """The kinematic plant in an empty world; from ``raise_at`` s its advance raises, from
    ``nan_at`` s its state reads NaN."""

    def __init__(self, start, raise_at: float = math.inf, nan_at: float = math.inf) -> None:
        super().__init__(CAR, start)
        self.raise_at, self.nan_at = raise_at, nan_at

    def observe(self):
        obs = super().observe()
        return obs._replace(x=math.nan) if obs.t >= self.nan_at else obs

    def advance(self, steer_cmd, drive, brake, duration):
        if self.p.state.t >= self.raise_at:
            raise RuntimeError("the plant broke")
        super().advance(steer_cmd, drive, brake, duration)


def _car(length_m: float, **plant_kw) -> CarLoop:
    """A car reversing ``length_m`` along a straight line from x = 5 m."""
    n = int(round(length_m / 0.01)) + 1
    s = np.linspace(0.0, length_m, n)
    path = PlanPath(x=5.0 - s, y=np.zeros(n), yaw=np.zeros(n), kappa=np.zeros(n), s=s)
    ref = Reference(path, -0.5, 0.5 * CAR.max_accel, CAR.wheelbase)
    return CarLoop(Plant((5.0, 0.0, 0.0), **plant_kw), PP(copy.copy(ref), CAR, dt=DT), ref,
                   goal=(5.0 - length_m, 0.0), dt=DT)


def _same_run(a, b) -> None:
    """Two results of one run: status and reason exactly, every series bit for bit."""
    assert (a.status, a.reason) == (b.status, b.reason)
    assert a.series.keys() == b.series.keys()
    for k in a.series.keys() - set(TIMING):
        assert np.array_equal(a.series[k], b.series[k], equal_nan=True), k


def test_cars_end_apart_and_a_failing_car_ends_alone():
    solo = [_car(d) for d in (1.0, 2.0, 3.0)]
    for car in solo:
        drive([car])
    cars = [_car(1.0), _car(2.0, raise_at=1.0), _car(2.0), _car(2.0, nan_at=1.5), _car(3.0)]
    ended = drive(cars, threads=2)
    assert [e.car for e in ended] == cars
    assert isinstance(ended[1].error, RuntimeError)
    assert all(e.error is None for i, e in enumerate(ended) if i != 1)
    nan = cars[3].result()
    assert nan.status is Status.DIVERGED and "non-finite" in nan.reason
    assert nan.series["t"][-1] == pytest.approx(1.5, abs=DT)  # stopped where it went bad
    for car, alone in zip((cars[0], cars[2], cars[4]), solo, strict=True):
        _same_run(car.result(), alone.result())
        assert car.result().status is Status.OK
    # they ended apart: the longer line takes longer, each stopped stepping at its end
    durations = [cars[i].result().series["t"][-1] for i in (0, 2, 4)]
    assert durations[0] < durations[1] < durations[2]


def test_batch_refuses_a_key_twice_and_a_thread_count_below_one():
    with Batch() as b:
        b.add("a", _car(1.0))
        with pytest.raises(ValueError, match="key 'a'"):
            b.add("a", _car(1.0))
    with pytest.raises(ValueError, match="threads"):
        Batch(0)


def _requests(n: int, controller: str = "mpc"):
    sc = get_scenario("apollo-kit")
    real = load_profile("apollo-kit-real")
    return [TrackRequest(sc, controller, errors=real, seed=s,
                         start_offset=(0.0, -0.02 * s, 0.0)) for s in range(n)]


def _same_result(a, b) -> None:
    _same_run(a, b)
    assert a.verdict.to_dict() == b.verdict.to_dict()
    assert {k: v for k, v in a.metrics.items() if k not in TIMING} == \
        {k: v for k, v in b.metrics.items() if k not in TIMING}


@pytest.mark.slow
def test_track_many_refills_and_gives_what_track_gives():
    """Six real-car runs (sensing, actuation, the plan from the first fix), three cars at a
    time, against each run alone; K = 1 is the same loop."""
    rqs = _requests(6)
    alone = [track(rq) for rq in rqs]
    for batch in (1, 3):
        got = dict(track_many(rqs, batch=batch, threads=2))
        assert sorted(got) == list(range(6))
        for i, res in got.items():
            _same_result(res, alone[i])


def test_a_request_that_fails_to_set_up_is_that_runs_outcome():
    rqs = _requests(3)

    def broken():
        raise KeyError("no such scenario")

    got = dict(track_many([rqs[0], broken, rqs[1], rqs[2]], batch=2))
    assert isinstance(got[1], KeyError)
    for i, j in ((0, 0), (2, 1), (3, 2)):
        _same_result(got[i], track(rqs[j]))


def test_a_plugin_without_an_array_form_runs_per_car_in_a_batch():
    """Stanley (a plugin in a process of its own per car) beside MPC in one batch."""
    rqs = [*_requests(2, STANLEY), *_requests(2)]
    got = dict(track_many(rqs, batch=4))
    for i, rq in enumerate(rqs):
        _same_result(got[i], track(rq))
    assert got[0].info["controller"].endswith("stanley.py:Stanley")


def _close(a: float, b: float) -> bool:
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b or abs(a - b) <= 1e-9 * max(abs(a), abs(b))


@pytest.mark.slow
@pytest.mark.parametrize(("sim", "samples"), [("kinematic", 30), ("mujoco", 12)])
def test_a_campaign_at_k8_is_the_campaign_at_k1(sim, samples):
    """Every record of a campaign (the kit, MPC and PP, apollo-kit-real, the start's y
    sampled) at K = 8 on two threads against K = 1: verdicts, statuses, reasons and criteria
    exactly, every metric within 1e-9 relative (timings aside)."""
    spec = spec_from_dict({
        "name": "k8", "scenario": "apollo-kit", "controllers": ["mpc", "pp"], "sim": sim,
        "errors": "apollo-kit-real", "seed": 11, "sampler": {"kind": "random", "n": samples},
        "params": {"start.y_m": {"dist": "uniform", "low": -0.25, "high": 0.15}}})
    tasks = tasks_of(spec)
    one = run_batch(spec.to_dict(), tasks, batch=1)
    eight = run_batch(spec.to_dict(), tasks, batch=8, threads=2)
    assert len(one) == len(eight) == 2 * samples
    assert len({r["verdict"] for r in one}) == 2  # some pass, some fail: a real comparison
    for a, b in zip(one, eight, strict=True):
        for k in ("index", "controller", "status", "reason", "verdict", "criteria"):
            assert a[k] == b[k], (a["index"], k)
        assert a["metrics"].keys() == b["metrics"].keys()
        for k, v in a["metrics"].items():
            if k not in TIMING:
                assert _close(v, b["metrics"][k]), (a["index"], k, v, b["metrics"][k])
