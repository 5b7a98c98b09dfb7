"""The loop's metrics and limits on series written by hand (numbers worked out below, not by
the code under test)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.sim.loop import LoopLimits
from parksuite.sim.metrics import (
    compute_metrics,
    manoeuvre_metrics,
    measured_metrics,
    segment_metrics,
)

DT = 0.05


def _series(**over) -> dict[str, np.ndarray]:
    """Five control instants of a made-up run."""
    s = {"t": [0.0, 0.05, 0.10, 0.15, 0.20],
         "x": [5.0, 4.0, 3.0, 2.0, 1.3], "y": [3.0, 2.6, 2.0, 1.6, 1.4],
         "yaw": [0.0, 0.1, 0.2, 0.1, 0.03],
         "v": [0.0, -0.5, -0.5, -0.3, -0.01], "v_cmd": [-0.5, -0.5, -0.5, -0.2, 0.0],
         "steer": [0.0, 0.2, 0.4, 0.2, 0.0],
         "lat_err": [0.0, -0.02, 0.03, -0.01, 0.005],
         "yaw_err": [0.0, 0.01, -0.04, 0.02, -0.005],
         "steer_err": [-0.1, 0.05, 0.0, -0.02, 0.01],
         "clearance": [1.0, 0.8, 0.3, 0.25, 0.4],
         "solve_ms": [0.0, 2.0, 4.0, 6.0, 0.0]}
    s.update(over)
    return {k: np.array(v, dtype=float) for k, v in s.items()}


def test_metrics_of_a_hand_series():
    m = compute_metrics(_series(), goal=(1.2, 1.48), dt=DT)
    lat = [0.0, 0.02, 0.03, 0.01, 0.005]
    assert m["max_lateral_error_m"] == pytest.approx(0.03)
    assert m["mean_lateral_error_m"] == pytest.approx(sum(lat) / 5)
    assert m["total_lateral_error_m"] == pytest.approx(0.065)
    assert m["final_lateral_error_m"] == pytest.approx(0.005)  # signed, the last instant
    assert m["max_steer_rad"] == pytest.approx(0.4)
    assert m["max_steer_error_rad"] == pytest.approx(0.1)
    assert m["mean_steer_error_rad"] == pytest.approx(0.18 / 5)
    assert m["final_steer_error_rad"] == pytest.approx(0.01)
    assert m["max_yaw_error_rad"] == pytest.approx(0.04)
    assert m["mean_yaw_error_rad"] == pytest.approx(0.075 / 5)
    assert m["final_yaw_rad"] == pytest.approx(0.03)
    assert m["final_position_error_m"] == pytest.approx(math.hypot(0.1, -0.08))
    assert m["min_clearance_m"] == pytest.approx(0.25)
    assert m["J2"] == pytest.approx(0.065 * DT / 0.35)  # Eq. (37), e_hat = 0.35 m
    var = np.mean((np.array([0.0, 0.2, 0.4, 0.2, 0.0]) - 0.16) ** 2)  # 0.0224
    assert m["J3"] == pytest.approx(10.0 * 0.065 + 1.0 * var)  # Eq. (40), w4 = 10, w5 = 1
    assert m["duration_s"] == pytest.approx(0.20)
    # solve times of the steps that solved (0 marks a step without a solve)
    assert m["mpc_step_ms_median"] == pytest.approx(4.0)
    assert m["mpc_step_ms_p99"] == pytest.approx(4.0 + 0.98 * 2.0)  # linear, 99 % of 2..6


def test_solve_times_below_a_millisecond_count():
    m = compute_metrics(_series(solve_ms=[0.0, 0.4, 0.6, 0.0, 0.0]), goal=(1.2, 1.48), dt=DT)
    assert m["mpc_step_ms_median"] == pytest.approx(0.5)


def test_without_solves_the_solve_times_are_nan_and_an_empty_run_lasts_zero():
    m = compute_metrics(_series(solve_ms=[0.0] * 5), goal=(1.2, 1.48), dt=DT)
    assert math.isnan(m["mpc_step_ms_median"]) and math.isnan(m["mpc_step_ms_p99"])
    empty = {k: np.array([]) for k in _series()}
    assert compute_metrics(empty, goal=(0.0, 0.0), dt=DT) == {"duration_s": 0.0}
    one = {k: v[:1] for k, v in _series().items()}
    assert compute_metrics(one, goal=(5.0, 3.0), dt=DT)["final_position_error_m"] == 0.0


def test_measured_metrics_use_the_localisation_series():
    s = _series()
    true = compute_metrics(s, goal=(1.2, 1.48), dt=DT)
    # no localisation series: the measured metrics are the true ones
    same = measured_metrics(s, (1.2, 1.48), DT, true)
    assert same["measured_max_lateral_error_m"] == true["max_lateral_error_m"]
    assert same["measured_J2"] == true["J2"]
    s.update({"m_x": s["x"] + 0.1, "m_y": s["y"], "m_yaw": s["yaw"],
              "m_lat_err": s["lat_err"] * 2.0, "m_yaw_err": s["yaw_err"]})
    seen = measured_metrics(s, (1.2, 1.48), DT, true)
    assert seen["measured_max_lateral_error_m"] == pytest.approx(0.06)
    assert seen["measured_final_position_error_m"] == pytest.approx(math.hypot(0.2, -0.08))
    assert "measured_max_steer_rad" not in seen  # not a state metric


def test_gear_changes_and_standstill_steering():
    """Commanded speeds above the stop speed set the gear: -, -, +, +, - is reverse first (1,
    GB/T 41630-2022 counts it) and two changes (3). The steering moved while both ends of a
    period were below the stop speed counts as dry."""
    s = _series(v_cmd=[-0.5, -0.5, 0.3, 0.3, -0.3], v=[0.0, 0.01, 0.3, 0.0, 0.0],
                steer=[0.0, 0.1, 0.2, 0.2, 0.5])
    m = manoeuvre_metrics(s, stop_speed=0.02)
    assert m["gear_changes"] == 3.0
    assert m["standstill_steer_rad"] == pytest.approx(0.1 + 0.3)  # periods 0-1 and 3-4
    # a command at the stop speed exactly is no gear: reverse throughout is the one count
    s2 = _series(v_cmd=[-0.5, 0.02, -0.5, -0.5, -0.5], v=[0.5] * 5)
    assert manoeuvre_metrics(s2, stop_speed=0.02)["gear_changes"] == 1.0
    one = {k: v[:1] for k, v in _series().items()}
    assert manoeuvre_metrics(one, stop_speed=0.02)["standstill_steer_rad"] == 0.0


def test_segment_metrics_per_segment():
    s = _series(segment=[0, 0, 1, 1, 1])
    m = segment_metrics(s, 3)
    assert m == pytest.approx({"segment0_duration_s": 0.05, "segment0_max_lateral_error_m": 0.02,
                               "segment1_duration_s": 0.10,
                               "segment1_max_lateral_error_m": 0.03})


def test_loop_limits_scale_with_the_cars_length():
    assert LoopLimits.for_vehicle(get_scenario("paper").vehicle) == LoopLimits(1.5, 0.02, 0.01)
    kit = LoopLimits.for_vehicle(get_scenario("apollo-kit").vehicle)
    k = 1.43 / 4.30
    assert (kit.diverge_lateral_m, kit.stop_speed_m_s, kit.end_tolerance_m) == pytest.approx(
        (1.5 * k, 0.02 * k, 0.01 * k))


def test_standstill_is_strictly_below_the_stop_speed_and_needs_both_ends():
    """A period counts as standstill when |v| < stop at both its ends: at exactly the stop
    speed it is moving. Two samples are one period."""
    s = _series(v=[0.0, 0.02, 0.0, 0.0, 0.5], steer=[0.0, 0.1, 0.3, 0.6, 1.0])
    # periods: (0, 0.02) no, (0.02, 0) no, (0, 0) yes: 0.3, (0, 0.5) no
    assert manoeuvre_metrics(s, stop_speed=0.02)["standstill_steer_rad"] == pytest.approx(0.3)
    two = {k: v[:2] for k, v in _series(v=[0.0, 0.01, 0.0, 0.0, 0.0],
                                        steer=[0.0, 0.25, 0.0, 0.0, 0.0]).items()}
    assert manoeuvre_metrics(two, stop_speed=0.02)["standstill_steer_rad"] == pytest.approx(0.25)


def test_segment_metrics_skip_a_segment_without_samples():
    m = segment_metrics(_series(segment=[0, 0, 2, 2, 2]), 3)
    assert set(m) == {"segment0_duration_s", "segment0_max_lateral_error_m",
                      "segment2_duration_s", "segment2_max_lateral_error_m"}
    assert m["segment2_duration_s"] == pytest.approx(0.10)
