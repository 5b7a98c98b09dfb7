"""Error sources: each alone moves the metric it must, zero changes nothing, the estimator is
consistent with its covariance, noisy runs are deterministic, bad profiles are one-line errors;
the swept collision check sees contacts shorter than a control period; the steering servo's rate
headroom comes from the geometry."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from parksuite.experiments.cli import main
from parksuite.models import Box, get_scenario
from parksuite.models.ackermann import ackermann, steer_rate_headroom
from parksuite.planner import PoseCheck, plan
from parksuite.sim import track
from parksuite.sim.errors.profiles import ErrorProfile, load_profile, profile_from_dict
from parksuite.sim.kinematic import KinematicLoopPlant
from parksuite.sim.request import TrackRequest

TIMING = ("wall_s", "mpc_step_ms_median", "mpc_step_ms_p99", "real_time_factor")


@pytest.fixture(scope="module")
def paper():
    sc = get_scenario("paper")
    return sc, plan(sc)


def _run(paper, errors: dict, sim="kinematic", ctrl="mpc", seed=0, **kw):
    sc, pr = paper
    return track(TrackRequest(sc, ctrl, sim=sim, plan_result=pr, errors=profile_from_dict(errors),
                              seed=seed,
                 **kw))


@pytest.mark.parametrize("sim", ["kinematic", "mujoco"])
def test_ideal_and_zero_magnitudes_change_nothing(paper, sim):
    base = _run(paper, {}, sim=sim)
    zero = _run(paper, {"localisation": {"position_sigma_m": 0.0, "latency_s": 0.0},
                        "actuation": {"steer_offset_rad": 0.0}, "start": {"x_sigma_m": 0.0}},
                sim=sim, seed=5)  # another seed: with zero magnitudes nothing is drawn
    ideal = track(TrackRequest(*paper[:1], "mpc", sim=sim, plan_result=paper[1],
                               errors=load_profile("ideal")))
    for k in ("x", "y", "yaw", "v", "steer"):
        assert np.array_equal(base.series[k], zero.series[k])
        assert np.array_equal(base.series[k], ideal.series[k])
    assert base.metrics["measured_max_lateral_error_m"] == base.metrics["max_lateral_error_m"]


def test_localisation_noise_raises_the_error_and_more_so_as_measured(paper):
    ideal = _run(paper, {})
    noisy = _run(paper, {"localisation": {"position_sigma_m": 0.02, "heading_sigma_rad": 0.01}},
                 seed=1)
    m0, m1 = ideal.metrics, noisy.metrics
    assert m1["max_lateral_error_m"] > 3 * m0["max_lateral_error_m"]
    # what the car measures includes what is left of its localisation's noise after the filter
    assert m1["measured_max_lateral_error_m"] > m1["max_lateral_error_m"]
    other = _run(paper, {"localisation": {"position_sigma_m": 0.02, "heading_sigma_rad": 0.01}},
                 seed=2)
    assert other.metrics["max_lateral_error_m"] != m1["max_lateral_error_m"]  # other noise


def test_latency_compensation_errs_less_than_without(paper):
    lag = {"actuation": {"latency_s": 0.15}}
    ideal = _run(paper, {}).metrics["max_lateral_error_m"]
    plain = _run(paper, lag).metrics["max_lateral_error_m"]
    comp = _run(paper, lag, compensate_latency=True)
    assert plain > 2 * ideal  # latency hurts
    assert comp.info["compensate_latency"]
    assert comp.metrics["max_lateral_error_m"] < 0.5 * plain


@pytest.mark.parametrize("offset", [0.02, -0.02])
def test_steering_offset_gives_a_steady_lateral_offset_of_its_sign(paper, offset):
    # wheels turned left of the command while reversing move the rear axle left, so the MPC
    # settles with a steering correction -offset that needs a steady error to the left (> 0)
    r = _run(paper, {"actuation": {"steer_offset_rad": offset}})
    lat = r.series["lat_err"]
    late = lat[len(lat) // 2:]
    assert np.sign(late.mean()) == np.sign(offset)
    assert abs(late.mean()) > 2 * abs(_run(paper, {}).series["lat_err"][len(lat) // 2:].mean())


def test_deadband_backlash_and_gains_move_the_run(paper):
    base = _run(paper, {})
    for errs in ({"actuation": {"steer_deadband_rad": 0.01}},
                 {"actuation": {"steer_backlash_rad": 0.02}},
                 {"actuation": {"drive_gain_error": -0.3}},
                 {"odometry": {"wheel_radius_error": 0.05}}):
        r = _run(paper, errs)
        assert not np.array_equal(r.series["x"], base.series["x"]), errs


@pytest.mark.mujoco
def test_slope_changes_the_drive_effort(paper):
    flat = _run(paper, {}, sim="mujoco")
    # the road rises towards -x: the reversing car climbs and needs more (negative) drive
    uphill = _run(paper, {"road": {"slope_deg": -5.0}}, sim="mujoco")
    downhill = _run(paper, {"road": {"slope_deg": 5.0}}, sim="mujoco")
    u0, u_up, u_dn = (float(r.series["u_long"].mean()) for r in (flat, uphill, downhill))
    # g sin(5 deg) = 0.85 m/s^2 against 3 m/s^2 at full drive: about 0.28 of full effort
    assert u_up - u0 == pytest.approx(-9.81 * math.sin(math.radians(5)) / 3.0, rel=0.3)
    assert u_dn > u0 > u_up
    for r in (uphill, downhill):
        assert r.status.value == "ok"


@pytest.mark.mujoco
def test_payload_and_friction_apply_in_mujoco(paper):
    base = _run(paper, {}, sim="mujoco")
    heavy = _run(paper, {"vehicle": {"payload_kg": 400.0, "payload_x_m": -0.5}}, sim="mujoco")
    # more mass needs more force for the same acceleration
    assert np.abs(heavy.series["u_long"]).max() > np.abs(base.series["u_long"]).max()
    slick = _run(paper, {"vehicle": {"friction_rear": 0.05}}, sim="mujoco")
    assert slick.metrics["max_wheel_speed_slip"] > 5 * base.metrics["max_wheel_speed_slip"]


def test_estimator_stays_within_three_sigma_of_the_truth(paper):
    r = _run(paper, {"localisation": {"position_sigma_m": 0.02, "heading_sigma_rad": 0.01,
                                      "bias_walk_m_per_sqrt_s": 0.002, "latency_s": 0.1},
                     "odometry": {"speed_sigma_m_s": 0.02}}, seed=4)
    s = r.series
    for k in ("x", "y", "yaw"):
        z = np.abs(s[f"m_{k}"] - s[k]) / s[f"m_sigma_{k}"]
        assert (z < 3.0).mean() >= 0.99, k
        assert z.max() < 4.0, k


def test_start_error_moves_the_start(paper):
    r = _run(paper, {"start": {"x_sigma_m": 0.05, "y_sigma_m": 0.05, "yaw_sigma_rad": 0.02}},
             seed=3)
    sx, sy, syaw = r.info["start_pose"]
    assert (sx, sy) != tuple(paper[1].start) and syaw != 0.0
    assert r.series["x"][0] == pytest.approx(sx) and r.series["yaw"][0] == pytest.approx(syaw)


def test_kinematic_run_of_a_builtin_profile_lists_what_it_left_out(paper):
    prof = dataclasses.replace(load_profile("apollo-kit-real"),
                               road=profile_from_dict({"road": {"slope_deg": 2.0}}).road)
    sc, pr = paper
    r = track(TrackRequest(sc, "mpc", plan_result=pr, errors=prof))
    assert r.info["errors_not_applied"] == ["road.slope_deg"]


@pytest.mark.slow
@pytest.mark.subprocess
def test_noisy_runs_are_deterministic_across_processes():
    args = [sys.executable, "-m", "parksuite.experiments.cli", "track", "--json", "--scenario",
            "apollo-kit", "--errors", "apollo-kit-real", "--seed", "7"]
    outs = []
    for _ in range(2):
        r = subprocess.run(args, capture_output=True, text=True)
        assert r.returncode in (0, 1), r.stderr
        d = json.loads(r.stdout)
        for k in TIMING:
            d.pop(k, None)
        outs.append(d)
    assert outs[0] == outs[1]
    sc = get_scenario("apollo-kit")
    here = track(TrackRequest(sc, "mpc", errors=load_profile("apollo-kit-real"), seed=7)).to_dict()
    assert here["max_lateral_error_m"] == outs[0]["max_lateral_error_m"]


BAD_PROFILES = [
    ("[localisation]\nposition_sigma = 0.1\n", "localisation.position_sigma"),
    ("[localisation]\nposition_sigma_m = -0.1\n", "localisation.position_sigma_m"),
    ("[odometry]\nspeed_sigma_m_s = nan\n", "odometry.speed_sigma_m_s"),
    ("[noise]\nx = 1\n", "noise"),
    ("[road]\nslope_deg = 3.0\n", "road.slope_deg"),  # MuJoCo only, on a kinematic run
    ("[actuation]\nlatency_s = \"fast\"\n", "actuation.latency_s"),
]


@pytest.mark.parametrize("text, field", BAD_PROFILES)
def test_bad_profile_files_are_one_line_errors(tmp_path, capsys, text, field):
    """Through the command line's entry in this process; as a process: the test below."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["track", "--errors", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and field in err and "Traceback" not in err


@pytest.mark.subprocess
def test_a_bad_profile_file_is_one_line_and_exit_2_as_a_process(tmp_path):
    text, field = BAD_PROFILES[0]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = subprocess.run([sys.executable, "-m", "parksuite.experiments.cli",
                        "track", "--errors", str(path)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and field in r.stderr and "Traceback" not in r.stderr


def test_swept_check_sees_a_contact_between_control_instants():
    """A 4 mm post just inside the circle swept by the car's outer corner at full lock: the
    corner covers it for a few ms, between two 50 ms control instants."""
    sc = get_scenario("paper")
    car = sc.vehicle
    plant = KinematicLoopPlant(sc, (0.0, 0.0, 0.0))
    # full left lock, reversing at 1 m/s; turn centre at (0, R) with R = l / tan(delta)
    plant.plant.state.steer, plant.plant.state.v = car.max_steer, -1.0
    r_turn = car.wheelbase / math.tan(car.max_steer)
    # front right corner: the farthest point from the turn centre
    cx, cy = car.wheelbase + car.front_overhang, -car.width / 2
    rho = math.hypot(cx, cy - r_turn)
    phi0 = math.atan2(cy - r_turn, cx)
    dphi = -1.0 * 0.075 / r_turn  # its angle 75 ms into the run (half-way between instants)
    post_r = rho - 0.001
    px, py = post_r * math.cos(phi0 + dphi), r_turn + post_r * math.sin(phi0 + dphi)
    plant._pose_check = PoseCheck(car, (Box("post", px - 0.002, px + 0.002, py - 0.002,
                                                py + 0.002),))
    at_instants = []
    for _ in range(4):
        at_instants.append(plant.clearance()[0])
        plant.advance(car.max_steer, 0.0, 0.0, 0.05)
        plant.plant.state.v = -1.0  # hold the speed (no drag) for the geometry above
    assert min(at_instants) > 0.0  # the control instants never see it
    swept, contact = plant.swept()
    assert contact and swept < 0.0


def test_steer_rate_headroom_from_the_geometry():
    for car in (get_scenario("paper").vehicle, get_scenario("apollo-kit").vehicle):
        h = 1e-6
        d = car.max_steer
        numeric = (ackermann(d, car.wheelbase, car.track_width)[0]
                   - ackermann(d - h, car.wheelbase, car.track_width)[0]) / h
        assert steer_rate_headroom(car) == pytest.approx(numeric, rel=1e-4)
    assert steer_rate_headroom(get_scenario("apollo-kit").vehicle) == pytest.approx(1.57,
                                                                                   abs=0.01)


@pytest.mark.mujoco
def test_a_wide_car_at_full_lock_steers_without_clipping():
    """Track 2.0 m on a 1.6 m wheelbase at 0.75 rad: the inner wheel needs 1.79x the bicycle
    rate, which the old fixed 1.6x servo limit would have clipped."""
    from parksuite.sim.physics.mujoco_plant import MujocoPlant

    base = get_scenario("paper")
    car = dataclasses.replace(base.vehicle, wheelbase=1.6, width=2.2, track=2.0,
                              max_steer=0.75, rear_overhang=0.95, front_overhang=0.75)
    assert steer_rate_headroom(car) > 1.75
    sc = dataclasses.replace(base, vehicle=car, start_xy=None, goal_xy=None)
    plant = MujocoPlant(sc, plan(get_scenario("paper")), (8.0, 3.8, 0.0))
    for _ in range(int(car.max_steer / (car.max_steer_rate * 0.05)) + 4):
        plant.advance(car.max_steer, 0.0, 1.0, 0.05)
        ex = plant.extra()
        keys = plant.extra_keys
        left, cmd = ex[keys.index("steer_left")], ex[keys.index("steer_left_cmd")]
        # the servo keeps up to within its 10 ms lag (rate x lag <= 0.02 rad); clipped at the
        # old 1.6x the lag grew to 0.08 rad near the lock
        assert abs(left - cmd) < 0.025
    want = ackermann(car.max_steer, car.wheelbase, car.track_width)[0]
    assert left == pytest.approx(want, abs=0.005)


@pytest.mark.mujoco
def test_front_tyre_slip_is_measured(paper):
    r = _run(paper, {}, sim="mujoco")
    m = r.metrics
    assert 0.0 < m["max_front_slip_angle_rad"] < 0.05
    assert 0.0 < m["max_front_wheel_speed_slip"] < 0.2
    assert ErrorProfile().senses_truth
