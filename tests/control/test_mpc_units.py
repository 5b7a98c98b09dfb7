"""The MPC's settings, bookkeeping and angle handling on a straight synthetic reference (no
planner involved)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from parksuite.control import MPCConfig, Observation, Reference
from parksuite.control.plugin import MPC
from parksuite.models import get_scenario
from parksuite.planner import Path

CAR = get_scenario("paper").vehicle


def _ref(yaw: float = 0.0) -> Reference:
    s = np.linspace(0.0, 3.0, 301)
    path = Path(x=5.0 - s * math.cos(yaw), y=-s * math.sin(yaw), yaw=np.full(s.size, yaw),
                kappa=np.zeros(s.size), s=s)
    return Reference(path, -0.5, 0.5 * CAR.max_accel, CAR.wheelbase)


def _obs(t=0.0, x=5.0, y=0.0, yaw=0.0, v=0.0, steer=0.0) -> Observation:
    return Observation(t, x, y, yaw, v, steer)


@pytest.mark.parametrize(("np_", "nc"), [(1, 1), (2, 1), (46, 46)])
def test_config_accepts_every_horizon_with_1_le_nc_le_np(np_, nc):
    cfg = MPCConfig(np_=np_, nc=nc)
    assert (cfg.np_, cfg.nc) == (np_, nc)


@pytest.mark.parametrize(("kw", "field"), [
    ({"np_": 0, "nc": 1}, "np/nc"), ({"np_": 5, "nc": 0}, "np/nc"),
    ({"np_": 5, "nc": 6}, "np/nc"), ({"dt": 0.0}, "dt"), ({"dt": -0.05}, "dt"),
    ({"dt": math.nan}, "dt"),
])
def test_config_refuses_bad_horizons_and_steps(kw, field):
    with pytest.raises(ValueError, match=field):
        MPCConfig(**kw)


def test_from_np_uses_nc_of_a_fifth_at_least_one_and_keeps_the_rest():
    assert (MPCConfig.from_np(46).np_, MPCConfig.from_np(46).nc) == (46, 9)  # Eq. (38)
    assert (MPCConfig.from_np(2).np_, MPCConfig.from_np(2).nc) == (2, 1)  # round(0.4) = 0 -> 1
    assert MPCConfig.from_np(3).nc == 1
    assert MPCConfig.from_np(8).nc == 2
    assert MPCConfig.from_np(46, dt=0.1, v_max=3.0).dt == 0.1
    assert MPCConfig.from_np(46, v_max=3.0).v_max == 3.0


def test_a_heading_a_full_turn_away_is_the_same_heading():
    """yaw and yaw + 2 pi (and - 2 pi) are one pose: the same command, for a car slightly
    off the line and turned a little, so the yaw error enters the QP."""
    cmds = []
    for turn in (0.0, 2 * math.pi, -2 * math.pi, 4 * math.pi):
        mpc = MPC(_ref(0.3), CAR, dt=0.05)
        mpc.reset()
        cmds.append(mpc.step(_obs(x=5.0, y=0.05, yaw=0.3 + 0.04 + turn)))
    for c in cmds[1:]:
        assert c.steer == pytest.approx(cmds[0].steer, abs=1e-9)
        assert c.speed == pytest.approx(cmds[0].speed, abs=1e-9)
    assert abs(cmds[0].steer) > 1e-3  # the error is corrected: a real steering command


def test_steps_are_counted_and_failures_give_up_after_max_failures():
    mpc = MPC(_ref(), CAR, dt=0.05, config=MPCConfig(max_iter=1, dt=0.05))
    mpc.reset()
    give = []
    for k in range(8):
        cmd = mpc.step(_obs(t=0.05 * k))
        assert cmd.failed and math.isfinite(cmd.steer) and math.isfinite(cmd.speed)
        give.append(cmd.give_up)
    assert give == [False] * 4 + [True] * 4  # the 5th consecutive failure gives up
    assert mpc.stats.steps == 8 and mpc.stats.fallbacks == 8
    mpc.reset()  # a new run starts with no failures counted
    assert not mpc.step(_obs()).give_up


def test_a_solved_step_resets_the_failure_count():
    good = MPC(_ref(), CAR, dt=0.05)
    good.reset()
    for k in range(3):
        assert not good.step(_obs(t=0.05 * k)).failed
    assert good.stats.steps == 3 and good.stats.fallbacks == 0
    assert good._failures == 0


def test_building_and_stepping_the_mpc_prints_nothing(capfd):
    """OSQP stays silent (its banner and per-solve log would corrupt ``--json`` on stdout)."""
    mpc = MPC(_ref(), CAR, dt=0.05)
    mpc.reset()
    mpc.step(_obs())
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_a_solved_step_reports_its_code_and_its_time():
    mpc = MPC(_ref(), CAR, dt=0.05)
    mpc.reset()
    t0 = time.perf_counter()
    cmd = mpc.step(_obs())
    wall_ms = (time.perf_counter() - t0) * 1e3
    assert cmd.solver_code == 1 and cmd.solver_status == "solved" and not cmd.failed
    assert 0.3 * wall_ms <= cmd.solve_ms <= wall_ms  # the step's own time, in ms


def test_the_first_command_from_rest_is_one_increment_from_the_wheels():
    """On an arc the reference steer is atan(l kappa) from the start, but the car's wheels are
    straight: the first command may move them by at most the rate limit over one period."""
    kappa = 0.12  # 1/m
    s = np.linspace(0.0, 3.0, 301)
    th = -kappa * s  # reversing (v < 0) along the arc: d(yaw)/ds_travel = -kappa
    path = Path(x=5.0 - np.sin(kappa * s) / kappa, y=(np.cos(kappa * s) - 1.0) / kappa,
                yaw=th, kappa=np.full(s.size, kappa), s=s)
    ref = Reference(path, -0.5, 0.5 * CAR.max_accel, CAR.wheelbase)
    mpc = MPC(ref, CAR, dt=0.05)
    mpc.reset()
    cmd = mpc.step(_obs())
    assert math.atan(CAR.wheelbase * kappa) > 5 * CAR.max_steer_rate * 0.05
    assert abs(cmd.steer) <= CAR.max_steer_rate * 0.05 + 1e-9
