"""Kinematic plant: Eq. (1) integrated exactly over arcs, with actuator limits; and the closed
loop's kinematic plant (:class:`KinematicLoopPlant`), with the footprint check as its collision
sensor.

Steering follows its command at most ``max_steer_rate`` rad/s and saturates at ``max_steer``;
the longitudinal model is m dv/dt = F_drive - F_brake sign(v) - c v, with F_drive = drive *
``max_accel_drive`` * m and a linear drag, so the PID speed loop has a plant (Fig. 13).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parksuite.control import Observation
from parksuite.models import Scenario, Vehicle
from parksuite.planner import PoseCheck
from parksuite.sim.sweep import sweep_bound


@dataclass
class PlantState:
    t: float = 0.0  # s
    x: float = 0.0  # m
    y: float = 0.0  # m
    yaw: float = 0.0  # rad
    v: float = 0.0  # m/s
    steer: float = 0.0  # rad


class KinematicPlant:
    """Bicycle model at ``dt`` (s) substeps.

    Parameters
    ----------
    vehicle : Vehicle
    start : (x, y, yaw)
        Initial rear-axle pose, m and rad.
    dt : float
        Integration step, s (<= 5 ms).
    drive_accel : float
        Acceleration at full drive, m/s^2.
    brake_decel : float
        Deceleration at full brake, m/s^2.
    drag : float
        Linear drag coefficient c / m, 1/s.
    steer_ramp : bool
        Ramp each steering change evenly over the hold (at most the rate limit), as the MuJoCo
        plant's steering servos do, instead of moving at the rate limit until the target is
        reached (the default, about 25 ms less lag at 20 Hz).
    """

    def __init__(self, vehicle: Vehicle, start: tuple[float, float, float], *,
                 dt: float = 0.005, drive_accel: float = 3.0, brake_decel: float = 6.0,
                 drag: float = 0.3, steer_ramp: bool = False) -> None:
        if not 0 < dt <= 0.005:
            raise ValueError(f"dt: integration step must be in (0, 0.005] s, got {dt}")
        self.vehicle, self.dt = vehicle, dt
        self.drive_accel, self.brake_decel, self.drag = drive_accel, brake_decel, drag
        self.steer_ramp = steer_ramp
        self.state = PlantState(x=start[0], y=start[1], yaw=start[2])

    def advance(self, steer_cmd: float, drive: float, brake: float, duration: float,
                on_substep=None) -> None:
        """Hold the commands (zero-order hold) for ``duration`` s; ``on_substep(state)`` is
        called after each integration step when given."""
        n = max(1, round(duration / self.dt))
        h = duration / n
        v_ = self.vehicle
        st = self.state
        rate = v_.max_steer_rate * h
        target = min(max(steer_cmd, -v_.max_steer), v_.max_steer)
        if self.steer_ramp:
            rate = min(rate, abs(target - st.steer) / n)
        for _ in range(n):
            st.steer += min(max(target - st.steer, -rate), rate)
            acc = drive * self.drive_accel - self.drag * st.v
            v_new = st.v + acc * h
            if brake > 0:
                dec = brake * self.brake_decel * h
                v_new = (max(v_new - dec, 0.0) if v_new > 0 else min(v_new + dec, 0.0))
            dist = 0.5 * (st.v + v_new) * h  # signed distance along the heading
            st.v = v_new
            curv = math.tan(st.steer) / v_.wheelbase
            dyaw = dist * curv
            if abs(dyaw) < 1e-9:
                st.x += dist * math.cos(st.yaw + 0.5 * dyaw)
                st.y += dist * math.sin(st.yaw + 0.5 * dyaw)
            else:  # exact arc of radius 1 / curv
                st.x += (math.sin(st.yaw + dyaw) - math.sin(st.yaw)) / curv
                st.y -= (math.cos(st.yaw + dyaw) - math.cos(st.yaw)) / curv
            st.yaw += dyaw
            st.t += h
            if on_substep is not None:
                on_substep(st)


class KinematicLoopPlant:
    """The kinematic plant with the planner's footprint check as its collision sensor.

    Collision is swept: wherever the outline at a control instant lies within
    :func:`sweep_bound` of an obstacle, the outline is checked after every integration step
    (5 ms, at most 5 mm of travel at 1 m/s) of the period that follows; elsewhere no point of the
    car can reach an obstacle before the next instant.
    """

    def __init__(self, scenario: Scenario, start: tuple[float, float, float],
                 **plant_kw) -> None:
        self.scenario = scenario
        self.plant = KinematicPlant(scenario.vehicle, start, **plant_kw)
        self._pose_check = PoseCheck(scenario.vehicle, scenario.obstacles())
        self.step_s = self.plant.dt
        self._accel = max(self.plant.drive_accel, self.plant.brake_decel)
        self._clear = math.inf  # clearance at the last control instant, m
        self._swept = math.inf
        self._contact = False

    def swept(self) -> tuple[float, bool]:
        return self._swept, self._contact

    def _check(self, st) -> tuple[float, str]:
        """The outline's clearance at the plant state ``st``, noted in the swept minimum."""
        clr, name = self._pose_check(st.x, st.y, st.yaw)
        if clr < self._swept:
            self._swept = clr
        if clr < 0.0:
            self._contact = True
        return clr, name

    def observe(self) -> Observation:
        s = self.plant.state
        return Observation(s.t, s.x, s.y, s.yaw, s.v, s.steer)

    def advance(self, steer_cmd: float, drive: float, brake: float, duration: float) -> None:
        near = self._clear < sweep_bound(self.scenario.vehicle, self.plant.state.v, duration,
                                         self._accel)
        self.plant.advance(steer_cmd, drive, brake, duration,
                           on_substep=self._check if near else None)

    def clearance(self) -> tuple[float, str]:
        clr, name = self._check(self.plant.state)
        self._clear = clr
        return clr, name

    def fault(self) -> None:
        return None

    extra_keys: tuple[str, ...] = ()

    def extra(self) -> tuple[float, ...]:
        return ()
