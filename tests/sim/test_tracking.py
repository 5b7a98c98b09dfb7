"""Kinematic closed loop: both controllers park both scenarios; bounds; failures are data."""

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import park_all

from parksuite.control import MPCConfig
from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import Status, track
from parksuite.sim.request import TrackRequest

TIMING = ("wall_s", "mpc_step_ms_median", "mpc_step_ms_p99")

# Tolerances: the paper reports 7.2 mm (MPC) and 8.7 mm (PP) kinematically with an
# unspecified steer-rate limit; at SPEC's 1 rad/s our loop does better, so the bounds are
# set at a few times what the method achieves here, not at the paper's numbers.
TOL = {"mpc": {"max_lateral_error_m": 0.003, "final_position_error_m": 0.02},
       "pp": {"max_lateral_error_m": 0.02, "final_position_error_m": 0.02}}


@pytest.fixture(scope="module")
def runs():
    return park_all("kinematic")


@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
@pytest.mark.parametrize("ctrl", ["mpc", "pp"])
def test_parks_within_tolerance(runs, name, ctrl):
    sc, res = runs[name, ctrl]
    assert res.status is Status.OK, res.reason
    m = res.metrics
    assert m["min_clearance_m"] > 0.0
    for key, tol in TOL[ctrl].items():
        assert m[key] < tol, (key, m[key])
    assert abs(m["final_yaw_rad"]) < 0.05
    # the goal pose lies inside the slot
    x, y = res.series["x"][-1], res.series["y"][-1]
    assert 0 < x - sc.vehicle.rear_overhang and x + sc.vehicle.wheelbase < sc.slot.length
    assert 0 < y - sc.vehicle.width / 2 and y + sc.vehicle.width / 2 < sc.slot.depth


@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
@pytest.mark.parametrize("ctrl", ["mpc", "pp"])
def test_bounds_hold_at_every_step(runs, name, ctrl):
    sc, res = runs[name, ctrl]
    s, v = res.series, sc.vehicle
    dt = 0.05
    assert np.abs(s["steer"]).max() <= v.max_steer + 1e-12
    assert np.abs(s["steer_cmd"]).max() <= v.max_steer + 1e-12
    assert np.abs(np.diff(s["steer"])).max() <= v.max_steer_rate * dt + 1e-9
    if ctrl == "mpc":
        cfg = MPCConfig()
        assert np.abs(s["v_cmd"]).max() <= max(cfg.v_max, 2 * abs(sc.speed)) + 1e-9
        # the MPC's own increments respect the rate limits (Eq. 36)
        assert np.abs(np.diff(s["steer_cmd"])).max() <= v.max_steer_rate * dt + 1e-6
        assert np.abs(np.diff(s["v_cmd"])).max() <= v.max_accel * dt + 1e-6


def test_solver_status_recorded(runs):
    s = runs["paper", "mpc"][1].series
    assert np.all(s["solver_code"] == 1) and s["solver_ok"].all()
    assert np.all(runs["paper", "pp"][1].series["solver_code"] == 0)


def test_mpc_beats_pp_on_lateral_error(runs):
    for name in ("paper", "apollo-kit"):
        assert (runs[name, "mpc"][1].metrics["max_lateral_error_m"]
                < runs[name, "pp"][1].metrics["max_lateral_error_m"])


def test_metric_definitions(runs):
    _, res = runs["paper", "mpc"]
    s, m = res.series, res.metrics
    lat = np.abs(s["lat_err"])
    assert m["J2"] == pytest.approx(np.sum(lat * 0.05) / 0.35)
    assert m["J3"] == pytest.approx(10 * lat.sum() + np.var(s["steer"]))
    assert m["final_position_error_m"] == pytest.approx(
        math.hypot(s["x"][-1] - 1.20, s["y"][-1] - 1.48))
    # steer reference is atan(l kappa) along the path
    assert np.abs(s["steer_ref"]).max() == pytest.approx(
        math.atan(2.6 * plan(get_scenario("paper")).curves["hybrid"].kappa_max), abs=2e-3)


def test_forced_solver_failure_is_a_status():
    sc = get_scenario("paper")
    res = track(TrackRequest(sc, "mpc", mpc_config=MPCConfig(max_iter=1)))
    assert res.status is Status.SOLVER_FAILED
    assert "maximum iterations" in res.reason
    assert np.all(np.isfinite(res.series["steer_cmd"]))
    # every step records its solver status; the last ones are the failures
    assert res.series["solver_code"].size == res.series["t"].size
    assert not res.series["solver_ok"][-5:].any() and np.all(res.series["solver_code"][-5:] != 1)


@pytest.mark.slow
def test_collision_is_a_status():
    sc = get_scenario("paper")
    wide = dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, width=2.2))
    res = track(TrackRequest(wide, "mpc"))
    assert res.status is Status.COLLISION
    assert "car_ahead" in res.reason or "car_behind" in res.reason or "kerb" in res.reason


def test_same_seed_same_numbers():
    sc = get_scenario("apollo-kit")
    a, b = (track(TrackRequest(sc, "mpc", seed=4)).to_dict() for _ in range(2))
    for key in TIMING:
        a.pop(key), b.pop(key)
    assert a == b


@pytest.mark.slow
def test_tune_np_is_memoised_and_deterministic():
    from parksuite.experiments.tuning import tune_np

    sc = get_scenario("apollo-kit")
    pr = plan(sc)
    a, b = tune_np(sc, plan_result=pr, seed=1), tune_np(sc, plan_result=pr, seed=1)
    assert a.best == b.best and a.history == b.history
    assert 25 <= a.best <= 55
    assert a.n_simulations <= 31 < a.sa.n_evaluations
    # the reported best is the best of the horizons it simulated
    direct = track(TrackRequest(sc, "mpc", np_=int(a.best), plan_result=pr)).metrics["J2"]
    assert a.fitness == pytest.approx(direct)


@pytest.mark.slow
@pytest.mark.subprocess
def test_cli_track_json_and_exit_codes(tmp_path):
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "track", "--json",
                        "--controller", "pp", "--plot", str(tmp_path / "t.png")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    from parksuite.experiments.cli.track import TRACK_KEYS

    assert set(TRACK_KEYS) <= set(d)
    assert d["status"] == "ok" and d["controller"] == "pp"
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "track", "--json",
                        "--start", "8.6,3.6", "--single"], capture_output=True, text=True)
    assert r.returncode == 1
    assert json.loads(r.stdout)["status"] == "collision"


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("sim", ["kinematic", "mujoco"])
def test_same_numbers_across_processes(sim):
    outs = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli", "track", "--json",
                            "--sim", sim, "--scenario", "apollo-kit", "--seed", "2"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        d = json.loads(r.stdout)
        for key in (*TIMING, "real_time_factor"):
            d.pop(key, None)
        outs.append(d)
    assert outs[0] == outs[1]
