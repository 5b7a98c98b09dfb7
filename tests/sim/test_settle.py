"""The settled start (parksuite.sim.physics.settle): a run from the per-process cache steps exactly
as one settled in place, and every input of the settling is part of its key."""

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import track
from parksuite.sim.errors.profiles import Road, VehicleErrors
from parksuite.sim.physics.mujoco_plant import MujocoPlant, load_model
from parksuite.sim.physics.settle import clear_cache
from parksuite.sim.request import TrackRequest

pytestmark = pytest.mark.mujoco
SC = get_scenario("apollo-kit")
PR = plan(SC)
START = (*PR.start, 0.0)


def test_a_run_from_the_cache_is_the_run_settled_in_place():
    clear_cache()
    runs = [track(TrackRequest(SC, "pp", sim="mujoco",
                               plan_result=PR)) for _ in range(2)]  # cold, cached
    # a model of one's own is never cached: this one settles in place
    runs.append(track(TrackRequest(SC, "pp", sim="mujoco", plan_result=PR,
                      plant_options={"model": load_model(SC)})))
    for k in ("t", "x", "y", "yaw", "v", "steer", "clearance", "slip_angle"):
        assert np.array_equal(runs[0].series[k], runs[1].series[k]), k
        assert np.array_equal(runs[0].series[k], runs[2].series[k]), k


@pytest.mark.parametrize("change", [
    {"start": (START[0] + 0.5, START[1], START[2])},
    {"start": (START[0], START[1], START[2] + 0.1)},
    {"vehicle_errors": VehicleErrors(payload_kg=40.0)},
    {"road": Road(slope_deg=3.0)},
    {"seed": 7},
    {"timestep": 0.001},
])
def test_a_changed_input_is_settled_afresh(change):
    """Each input changed alone, after the unchanged start is cached: the plant's settled
    state is the one that input gives when nothing is cached."""
    clear_cache()
    base = MujocoPlant(SC, PR, START)
    kw = {"start": START, **change}
    start = kw.pop("start")
    cached = MujocoPlant(SC, PR, start, **kw)
    clear_cache()
    fresh = MujocoPlant(SC, PR, start, **kw)
    assert np.array_equal(cached.d.qpos, fresh.d.qpos)
    assert np.array_equal(cached.d.qvel, fresh.d.qvel)
    assert not (np.array_equal(base.d.qpos, fresh.d.qpos)
                and np.array_equal(base.d.qvel, fresh.d.qvel))  # the input matters


def test_copies_are_independent():
    clear_cache()
    a = MujocoPlant(SC, PR, START)
    a.advance(0.3, 0.5, 0.0, 0.05)
    b = MujocoPlant(SC, PR, START)
    assert b.t == 0.0 and not np.array_equal(a.d.qpos, b.d.qpos)
