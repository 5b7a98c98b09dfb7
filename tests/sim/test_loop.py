"""The closed loop's end conditions, records and branches on straight synthetic paths (no
planner involved: each case is worked out from the geometry)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from parksuite.control import Command, Reference
from parksuite.control.plugin import PP
from parksuite.control.segments import SegmentedReference, SegmentSequencer
from parksuite.models import get_scenario
from parksuite.planner import Path
from parksuite.sim.batch import run_closed_loop
from parksuite.sim.errors.actuators import Actuators
from parksuite.sim.errors.profiles import Actuation, ErrorProfile, Localisation
from parksuite.sim.errors.sensors import Sensing
from parksuite.sim.kinematic import KinematicPlant
from parksuite.sim.loop import SERIES_KEYS, LoopLimits, Status

CAR = get_scenario("paper").vehicle
DT = 0.05


def _line(x0: float, x1: float, y: float = 0.0, ds: float = 0.01, yaw: float = 0.0) -> Path:
    """A straight path from x0 (at height y) whose x runs to x1, the car facing ``yaw`` rad
    (+x when 0)."""
    length = abs(x1 - x0) / math.cos(yaw)
    n = int(round(length / ds)) + 1
    s = np.linspace(0.0, length, n)
    sign = math.copysign(1.0, x1 - x0)
    return Path(x=x0 + sign * s * math.cos(yaw), y=y + sign * s * math.sin(yaw),
                yaw=np.full(n, yaw), kappa=np.zeros(n), s=s)


class Plant:
    """The kinematic plant with an obstacle-free world (or a wall at x < ``wall_x``)."""

    extra_keys: tuple[str, ...] = ()

    def __init__(self, start, wall_x: float | None = None, **kw) -> None:
        self.p = KinematicPlant(CAR, start, **kw)
        self.step_s = self.p.dt
        self.wall_x = wall_x

    def swept(self):
        return self.clearance()[0], self.clearance()[0] < 0

    def observe(self):
        from parksuite.control import Observation

        s = self.p.state
        return Observation(s.t, s.x, s.y, s.yaw, s.v, s.steer)

    def advance(self, steer_cmd, drive, brake, duration):
        self.p.advance(steer_cmd, drive, brake, duration)

    def clearance(self):
        if self.wall_x is None:
            return 10.0, "nothing"
        return self.p.state.x - CAR.rear_overhang - self.wall_x, "wall"

    def fault(self):
        return None

    def extra(self):
        return ()


def _ref(path: Path, speed: float = -0.5) -> Reference:
    return Reference(path, speed, 0.5 * CAR.max_accel, CAR.wheelbase)


def _run(ref, ctrl=None, start=(5.0, 0.0, 0.0), **kw):
    plant = kw.pop("plant", None) or Plant(start)
    ctrl = ctrl or PP(copy.copy(ref), CAR, dt=DT)
    goal = (float(ref.path.x[-1]), float(ref.path.y[-1])) if hasattr(ref, "path") else \
        kw.pop("goal")
    return run_closed_loop(plant, ctrl, ref, goal=goal, dt=DT,
                           limits=kw.pop("limits", LoopLimits.for_vehicle(CAR)), **kw)


def test_a_straight_reverse_ends_ok_stopped_at_the_goal():
    ref = _ref(_line(5.0, 2.0))
    res = _run(ref)
    assert res.status is Status.OK and res.reason is None
    lim = LoopLimits.for_vehicle(CAR)
    assert abs(res.series["v"][-1]) < lim.stop_speed_m_s
    assert res.series["s"][-1] >= 3.0 - lim.end_tolerance_m
    assert res.metrics["final_position_error_m"] < 0.05
    assert res.metrics["max_lateral_error_m"] < 1e-9  # on the line throughout
    assert set(SERIES_KEYS) <= set(res.series)
    # one row per control period, at 20 Hz
    assert np.allclose(np.diff(res.series["t"]), DT)
    # the recorded longitudinal command is the PID's output: within [-1, 1], negative (in
    # reverse) while the car speeds up backwards from rest
    u = res.series["u_long"]
    assert np.all(np.abs(u) <= 1.0) and u[1] < 0
    assert res.metrics["gear_changes"] == 1.0  # reverse, GB/T 41630-2022's first count
    assert u[-1] == 0.0  # the last instant ends the run before the PID runs: nothing applied
    assert res.info == {"contact": False}
    d = res.to_dict()
    assert d["status"] == "ok" and d["reason"] is None and "verdict" not in d
    assert d["max_lateral_error_m"] == res.metrics["max_lateral_error_m"]


class Spy(Plant):
    """Records what the loop asks of the plant, and reports one extra series (2 t)."""

    extra_keys = ("twice_t",)

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.calls = []

    def advance(self, steer_cmd, drive, brake, duration):
        self.calls.append((self.p.state.t, drive, brake))
        super().advance(steer_cmd, drive, brake, duration)

    def extra(self):
        return (2.0 * self.p.state.t,)


def test_the_car_is_held_by_the_brake_at_the_end_and_driven_before_it():
    ref = _ref(_line(5.0, 3.0))
    spy = Spy((5.0, 0.0, 0.0))
    res = _run(ref, plant=spy)
    assert res.status is Status.OK
    assert res.series["twice_t"] == pytest.approx(2.0 * res.series["t"])  # the plant's extras
    end = 2.0 - LoopLimits.for_vehicle(CAR).end_tolerance_m
    t0, drive0, brake0 = spy.calls[0]
    assert brake0 == 0.0 and drive0 < 0.0  # from rest: reverse drive, no brake
    held = 0
    for (t, drive, brake), s, v_cmd in zip(spy.calls, res.series["s"], res.series["v_cmd"],
                                           strict=False):
        if s >= end and abs(v_cmd) < 1e-3:
            assert (drive, brake) == (0.0, 1.0), t
            held += 1
        else:
            assert brake < 1.0 or drive != 0.0, t
    assert held >= 1


def test_a_tracker_still_driving_past_the_end_is_not_stopped_by_the_loop():
    """Past the end, a command along the segment's direction is driven: the car goes on, so the
    run does not end ``ok`` (it ends when it leaves the path or runs out of time)."""
    ref = _ref(_line(5.0, 4.0))
    on = type("On", (), {"reset": lambda self: None,
                         "step": lambda self, obs: Command(0.0, -0.3)})()
    res = _run(ref, on, timeout=8.0)
    assert res.status is not Status.OK
    assert res.series["x"][-1] < 4.0 - 0.5  # well past the end


def test_the_yaw_error_is_wrapped_whatever_turn_the_path_heading_counts():
    """A path's heading runs on past pi where a plan turns that far (TPCAP case 5's reached
    6.14 rad); the pose's is atan2's. The same straight with its heading given as 2 pi: the
    yaw error is that of heading 0 (it was -2 pi)."""
    base = _run(_ref(_line(5.0, 2.0)))
    turned = _line(5.0, 2.0)
    turned = Path(x=turned.x, y=turned.y, yaw=turned.yaw + 2 * math.pi, kappa=turned.kappa,
                  s=turned.s)
    res = _run(_ref(turned))
    assert res.status is Status.OK
    assert res.series["yaw_err"] == pytest.approx(base.series["yaw_err"], abs=1e-9)
    assert res.metrics["max_yaw_error_rad"] < 1e-6


def test_steering_errors_are_against_the_arcs_reference_steer():
    kappa = 0.1  # 1/m
    s = np.linspace(0.0, 2.0, 201)
    path = Path(x=5.0 - np.sin(kappa * s) / kappa, y=(np.cos(kappa * s) - 1.0) / kappa,
                yaw=-kappa * s, kappa=np.full(s.size, kappa), s=s)
    res = _run(_ref(path))
    assert res.status is Status.OK
    ref_steer = math.atan(CAR.wheelbase * kappa)
    assert res.series["steer_ref"] == pytest.approx(np.full(res.series["t"].size, ref_steer))
    assert res.series["steer_err"] == pytest.approx(res.series["steer"] - ref_steer, abs=1e-12)


def test_three_segments_change_gear_at_each_cusp():
    """Reverse, forward, reverse along one line: two cusps, each driven once."""
    refs = [_ref(_line(5.0, 4.0)), _ref(_line(4.0, 4.6), speed=0.5), _ref(_line(4.6, 3.5))]
    ctrl = SegmentSequencer([PP(copy.copy(r), CAR, dt=DT) for r in refs])
    res = _run(SegmentedReference(refs), ctrl, goal=(3.5, 0.0))
    assert res.status is Status.OK
    assert set(res.series["segment"].tolist()) == {0.0, 1.0, 2.0}
    assert res.metrics["gear_changes"] == 3.0
    assert res.series["x"][-1] == pytest.approx(3.5, abs=0.03)


def test_timeout_and_the_default_timeout_from_the_profile():
    ref = _ref(_line(5.0, 2.0))
    res = _run(ref, timeout=1.0)
    assert res.status is Status.TIMEOUT and "1.0 s" in res.reason
    assert res.series["t"][-1] == pytest.approx(1.0)
    # the default allows the profile's duration + 15 s: a controller that never moves times out
    # then and not before
    still = type("Still", (), {"reset": lambda self: None,
                               "step": lambda self, obs: Command(0.0, 0.0)})()
    res = _run(ref, still)
    assert res.status is Status.TIMEOUT
    assert res.series["t"][-1] == pytest.approx(ref.duration + 15.0, abs=DT)


def test_lateral_divergence_ends_the_run_past_the_limit_only():
    """A controller that steers full left while reversing: the lateral error grows until it
    passes 1.5 m (paper car), then the run is ``diverged`` with that error in the reason."""
    ref = _ref(_line(10.0, 0.0))
    left = type("Left", (), {"reset": lambda self: None,
                             "step": lambda self, obs: Command(CAR.max_steer, -0.5)})()
    res = _run(ref, left, start=(10.0, 0.0, 0.0))
    assert res.status is Status.DIVERGED and "exceeds 1.5 m" in res.reason
    lat = np.abs(res.series["lat_err"])
    assert lat[-1] > 1.5 and np.all(lat[:-1] <= 1.5)


def test_a_collision_ends_the_run_at_the_first_overlap():
    ref = _ref(_line(5.0, 2.0))
    res = _run(ref, plant=Plant((5.0, 0.0, 0.0), wall_x=2.8))
    assert res.status is Status.COLLISION and "overlaps wall by" in res.reason
    clr = res.series["clearance"]
    assert clr[-1] < 0 and np.all(clr[:-1] >= 0)
    assert res.info["contact"] is True
    by = float(res.reason.split(" by ")[1].split(" m")[0])
    assert by == pytest.approx(-clr[-1], abs=5e-4)  # the overlap, as a positive distance


def test_a_non_finite_state_is_diverged():
    class Bad(Plant):
        def observe(self):
            obs = super().observe()
            return obs._replace(steer=math.nan) if obs.t > 0.5 else obs

    ref = _ref(_line(5.0, 2.0))
    res = _run(ref, plant=Bad((5.0, 0.0, 0.0)))
    assert res.status is Status.DIVERGED and "non-finite state" in res.reason


def test_a_plant_fault_ends_the_run_with_its_status():
    class Faulty(Plant):
        def fault(self):
            return (Status.DIVERGED, "simulator gave up") if self.p.state.t > 0.3 else None

    res = _run(_ref(_line(5.0, 2.0)), plant=Faulty((5.0, 0.0, 0.0)))
    assert (res.status, res.reason) == (Status.DIVERGED, "simulator gave up")


def test_a_command_against_the_last_direction_at_the_end_is_not_driven():
    """Past the end, a tracker asking to drive forward (against the reverse segment) gets 0."""
    ref = _ref(_line(5.0, 4.0))

    class Overshoot:
        def __init__(self):
            self.pp = PP(copy.copy(ref), CAR, dt=DT)

        def reset(self):
            self.pp.reset()

        def step(self, obs):
            cmd = self.pp.step(obs)
            return cmd._replace(speed=0.3) if obs.x < 4.0 + 0.01 else cmd

    res = _run(ref, Overshoot(), start=(5.0, 0.0, 0.0))
    assert res.status is Status.OK
    at_end = res.series["s"] >= 1.0 - 0.01
    assert at_end.any() and np.all(res.series["v_cmd"][at_end] <= 0.0)
    assert res.metrics["gear_changes"] == 1.0


def test_two_segments_stop_at_the_cusp_and_change_gear():
    """Reverse 2 m, then forward 1 m back along the same line: one cusp, where the car stops
    before the forward segment starts; segment times and errors are recorded per segment."""
    refs = [_ref(_line(5.0, 3.0)), _ref(_line(3.0, 4.0), speed=0.5)]
    ref = SegmentedReference(refs)
    ctrl = SegmentSequencer([PP(copy.copy(r), CAR, dt=DT) for r in refs])
    res = _run(ref, ctrl, goal=(4.0, 0.0))
    assert res.status is Status.OK
    seg = res.series["segment"]
    assert set(seg.tolist()) == {0.0, 1.0} and np.all(np.diff(seg) >= 0)
    first = int(np.argmax(seg == 1))
    lim = LoopLimits.for_vehicle(CAR)
    assert abs(res.series["v"][first]) < lim.stop_speed_m_s  # stopped at the cusp
    assert res.series["x"][first] == pytest.approx(3.0, abs=0.02)
    assert res.metrics["gear_changes"] == 2.0
    assert res.metrics["segment0_duration_s"] > 0 and res.metrics["segment1_duration_s"] > 0
    assert res.metrics["final_position_error_m"] < 0.05
    # the default timeout grants each cusp 5 s more: a run that never moves lasts that long
    still = type("Still", (), {"reset": lambda self: None, "advance": lambda self: None,
                               "step": lambda self, obs: Command(0.0, 0.0)})()
    res = _run(SegmentedReference([_ref(_line(5.0, 3.0)), _ref(_line(3.0, 4.0), 0.5)]),
               still, goal=(4.0, 0.0))
    assert res.series["t"][-1] == pytest.approx(ref.duration + 15.0 + 5.0, abs=DT)


def test_with_sensing_the_controller_sees_the_belief_and_the_run_records_it():
    """A constant 5 cm localisation offset sideways (a bias, no noise): the controller steers
    the belief onto the line, so the true car ends 5 cm off; the measured series say what it
    believed."""
    prof = ErrorProfile(localisation=Localisation(position_sigma_m=1e-9))
    sensing = Sensing(prof, np.random.default_rng(0), vehicle=CAR, dt=DT)

    class Offset:
        sigma = sensing.sigma
        last_nees = 0.0

        def observe(self, obs):
            return obs._replace(y=obs.y + 0.05)

    th = 0.1  # a line at 0.1 rad, so the headings and the offset's lateral share are not trivial
    ref = _ref(_line(5.0, 2.0, yaw=th))
    res = _run(ref, sensing=Offset(), start=(5.0, 0.0, th))
    assert res.status is Status.OK
    assert res.series["m_y"] == pytest.approx(res.series["y"] + 0.05)
    # 5 cm up is 5 cos(0.1) cm to the left of a line heading 0.1 rad
    assert res.series["m_lat_err"] == pytest.approx(res.series["lat_err"] + 0.05 * math.cos(th),
                                                    abs=1e-6)
    assert res.series["m_yaw_err"] == pytest.approx(res.series["m_yaw"] - th, abs=1e-12)
    assert res.series["yaw_err"] == pytest.approx(res.series["yaw"] - th, abs=1e-12)
    assert res.metrics["final_lateral_error_m"] == pytest.approx(-0.05 * math.cos(th), abs=0.01)
    assert res.metrics["measured_final_lateral_error_m"] == pytest.approx(0.0, abs=0.01)


def test_actuator_latency_delays_what_the_plant_does():
    """With 0.2 s of command latency the first move of the car comes 0.2 s later."""
    ref = _ref(_line(5.0, 2.0))
    plant = Plant((5.0, 0.0, 0.0))
    plain = _run(ref)
    late = _run(ref, plant=plant, actuators=Actuators(plant, Actuation(latency_s=0.2)))
    assert late.status is Status.OK

    def first_move(r):
        return r.series["t"][np.argmax(np.abs(r.series["v"]) > 1e-6)]

    assert first_move(late) - first_move(plain) == pytest.approx(0.2, abs=1e-9)
