"""The start as the paper ran it: the car stops off the nominal start, the path is planned from
where it stands, and tracking begins there; against the old procedure (planned from the nominal
start, the car placed off it), where the run's maximum error is the offset itself."""

from __future__ import annotations

import pytest

from parksuite.models import get_scenario
from parksuite.sim import track
from parksuite.sim.errors.profiles import ErrorProfile, StartErrors
from parksuite.sim.request import TrackRequest

OFF_M = 0.05  # the stop's offset from the nominal start, sideways, m


@pytest.mark.parametrize("sim", ["kinematic", pytest.param("mujoco", marks=pytest.mark.mujoco)])
def test_a_car_stopped_off_the_start_plans_from_its_own_pose(sim):
    sc = get_scenario("paper")
    replan = ErrorProfile(name="replan", start=StartErrors(replan=True))
    res = track(TrackRequest(sc, "mpc", sim=sim, errors=replan, start_offset=(0.0, OFF_M, 0.0)))
    assert res.status.value == "ok"
    # the plan starts where the car stands...
    assert res.info["start_pose"][1] == pytest.approx(sc.start[1] + OFF_M, abs=1e-12)
    # ...so its error after the first metre is the tracking error (a few mm), not the offset
    m = res.metrics
    assert m["max_lateral_error_after_1m_m"] < 0.2 * OFF_M
    assert m["max_lateral_error_m"] < 0.3 * OFF_M
    # the old procedure: the same stop against the nominal plan starts OFF_M off the path
    old = track(TrackRequest(sc, "mpc", sim=sim, start_offset=(0.0, OFF_M, 0.0)))
    assert old.metrics["max_lateral_error_m"] == pytest.approx(OFF_M, rel=0.1)


def test_replanning_from_the_first_fix_uses_the_cars_belief():
    """With localisation errors the plan starts at the first fix, not at the true stop: the
    true error at t = 0 is the fix's error, and no larger than a few of its sigmas."""
    from parksuite.sim.errors.profiles import load_profile

    sc = get_scenario("apollo-kit")
    prof = load_profile("apollo-kit-real")
    res = track(TrackRequest(sc, "mpc", errors=prof, seed=3))
    loc = prof.localisation
    sigma = (loc.position_sigma_m**2 + loc.wander_sigma_m**2) ** 0.5
    e0 = abs(float(res.series["lat_err"][0]))
    assert 0.0 < e0 < 4.0 * sigma
    assert abs(float(res.series["m_lat_err"][0])) < 1e-9  # the car believes it is on its path
