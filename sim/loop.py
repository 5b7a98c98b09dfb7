"""One closed loop for every plant: controller at 20 Hz under zero-order hold, PID speed loop,
per-step records and end conditions; the run's metrics are :mod:`parksuite.sim.metrics`'.
"""

from __future__ import annotations

import copy
import enum
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from parksuite.control import PID, Command, Observation, Reference, split_longitudinal
from parksuite.models import Vehicle
from parksuite.models.paper_numbers import length_scale
from parksuite.sim.metrics import (
    compute_metrics,
    manoeuvre_metrics,
    measured_metrics,
    segment_metrics,
)
from parksuite.sim.plugin_guard import PluginFault
from parksuite.sim.verdict import Verdict

# the per-step series every run records (plants add their own extra_keys)
SERIES_KEYS = ("t", "x", "y", "yaw", "v", "v_cmd", "steer", "steer_cmd", "steer_ref", "lat_err",
               "yaw_err", "steer_err", "s", "clearance", "solve_ms", "solver_ok", "solver_code",
               "u_long")
# what the car's own localisation saw, recorded when the controller does not see the truth
MEASURED_KEYS = ("m_x", "m_y", "m_yaw", "m_v", "m_steer", "m_lat_err", "m_yaw_err", "m_s",
                 "m_sigma_x", "m_sigma_y", "m_sigma_yaw", "m_nees")
MAX_SIM_S = 600.0  # simulated time cap of every run, s (the longest built-in manoeuvre: ~60 s)


@dataclass(frozen=True)
class LoopLimits:
    """Thresholds that end a run, scaled with the car (rules given for the 4.30 m paper car,
    times L / 4.30 m; so the paper car's are 1.5 m, 0.02 m/s and 0.01 m exactly).

    - ``diverge_lateral_m``: a lateral error beyond it ends the run as ``diverged`` (1.5 m,
      about a third of the car's length);
    - ``stop_speed_m_s``: |v| below it counts as stopped (0.02 m/s);
    - ``end_tolerance_m``: within it of the path's end counts as at the end (0.01 m);
    - ``max_sim_s``: simulated time no run exceeds, whatever its reference's duration (a speed
      profile from a near-zero acceleration limit lasts for ever), s.
    """

    diverge_lateral_m: float = 1.5
    stop_speed_m_s: float = 0.02
    end_tolerance_m: float = 0.01
    max_sim_s: float = MAX_SIM_S

    @classmethod
    def for_vehicle(cls, vehicle: Vehicle) -> LoopLimits:
        k = length_scale(vehicle.length)
        return cls(1.5 * k, 0.02 * k, 0.01 * k, MAX_SIM_S)


class Status(enum.Enum):
    """How a closed-loop run ended."""

    OK = "ok"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    SOLVER_FAILED = "solver_failed"
    DIVERGED = "diverged"
    PLUGIN_ERROR = "plugin_error"  # the controller raised, returned the wrong type or overran
    STALLED = "stalled"  # stood still with length left on its segment (parksuite.sim.cusps)


class Plant(Protocol):
    extra_keys: tuple[str, ...]  # names of the values extra() returns
    step_s: float  # integration step, s

    def swept(self) -> tuple[float, bool]:
        """(smallest clearance over every integration step checked, m; contact latched)."""
        ...

    def observe(self) -> Observation: ...

    def advance(self, steer_cmd: float, drive: float, brake: float, duration: float) -> None: ...

    def clearance(self) -> tuple[float, str]: ...

    def fault(self) -> tuple[Status, str] | None: ...

    def extra(self) -> tuple[float, ...]: ...


class Controller(Protocol):
    def reset(self) -> None: ...

    def step(self, obs: Observation) -> Command: ...


@dataclass(frozen=True)
class RunResult:
    """A closed-loop run: how it ended, its metrics and its time series (arrays per step)."""

    status: Status
    reason: str | None
    metrics: dict[str, float]
    series: dict[str, np.ndarray] = field(repr=False)
    info: dict[str, object] = field(default_factory=dict)
    verdict: Verdict | None = None

    def to_dict(self) -> dict:
        info = {k: v for k, v in self.info.items() if k != "plant"}
        out = {**info, "status": self.status.value, "reason": self.reason, **self.metrics}
        if self.verdict is not None:
            out.update(self.verdict.to_dict())
        return out


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped into [-pi, pi): a heading error, whatever turn either heading
    counts (a path's heading runs on past pi where it turns that far; the pose's is atan2's)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class CarLoop:
    """One car's closed loop, one control period at a time: :meth:`control` senses, decides
    and records a period (False once the run has ended), :meth:`apply` drives the plant over
    it, :meth:`result` gives the ended run. :func:`parksuite.sim.batch.run_closed_loop` steps one
    car, :func:`parksuite.sim.batch.drive` many, through these same methods.

    ``reference`` measures the tracking errors (it is not the controller's own instance).
    ``sensing`` (:class:`parksuite.sim.errors.sensors.Sensing`) turns the true state into what
    the car believes; the controller, the PID and the car's own end decision (at the end and
    stopped) use that belief, the metrics and the fault checks the true state. ``actuators``
    (:class:`parksuite.sim.errors.actuators.Actuators`) carries the commands to the plant;
    without either the controller sees the truth and drives the plant directly.
    ``segment_guard`` (:class:`parksuite.sim.cusps.SegmentGuard`) sets the steering at
    standstill before each segment, floors its speed and ends a stalled run."""

    def __init__(self, plant: Plant, controller: Controller, reference: Reference, *,
                 goal: tuple[float, float], dt: float = 0.05, timeout: float | None = None,
                 pid: PID | None = None, limits: LoopLimits | None = None,
                 sensing=None, actuators=None, segment_guard=None) -> None:
        self.plant, self.controller, self.reference, self.goal, self.dt = (
            plant, controller, reference, goal, dt)
        self.sensing, self.actuators = sensing, actuators
        self.pid, self.limits, self.log = pid or PID(), limits or LoopLimits(), _Log()
        self.pid.reset()
        reference.reset()
        self.timeout = _timeout(reference, self.limits, timeout)
        self.status, self.reason = (Status.TIMEOUT,
                                    f"did not reach the goal within {self.timeout:.1f} s")
        self.fault_tb = None  # the traceback of a controller that raised (PluginFault)
        self.segmented = getattr(reference, "is_segmented", False)
        self.end_s = ((reference.length if self.segmented else reference.path.length)
                      - self.limits.end_tolerance_m)
        # as the car believes it drives the reference: a copy of its own with sensing
        self.belief_ref = reference
        if sensing is not None:
            self.belief_ref = copy.copy(reference)
            self.belief_ref.reset()
        self.guard = segment_guard if self.segmented else None
        if self.guard is not None:
            self.guard.start_segment(self.belief_ref.active, 0.0)
        self.ended = False
        self._started = False
        self._drive: tuple | None = None  # (t, steer, drive, brake) of the period to drive

    def control(self) -> bool:
        """Sense, decide and record one control period; False once the run has ended (its
        status and reason set). A tracker that fails (PluginFault) ends the run with why."""
        if self.ended:
            return False
        try:
            if not self._started:
                self._started = True
                self.controller.reset()
            end = self._period()
        except PluginFault as f:
            end = (Status(f.status), f.reason)
            self.fault_tb = f.traceback
        if end is not None:
            if end is not _TIMED_OUT:
                self.status, self.reason = end
            self.ended = True
            self._drive = None
        return not self.ended

    def apply(self) -> None:
        """Drive the plant over the period :meth:`control` decided (nothing once ended)."""
        if self._drive is None:
            return
        t, steer, drive, brake = self._drive
        self._drive = None
        if self.actuators is None:
            self.plant.advance(steer, drive, brake, self.dt)
        else:
            self.actuators.apply(t, steer, drive, brake, self.dt)

    def _period(self) -> tuple[Status, str | None] | None:
        """One period up to the plant's advance: how it ends the run, or None (the command to
        drive set)."""
        plant, reference, belief_ref, guard, limits, log = (
            self.plant, self.reference, self.belief_ref, self.guard, self.limits, self.log)
        segmented = self.segmented
        obs = plant.observe()
        fault = _fault(plant, obs)
        if fault is not None:
            return fault
        _, s, lat = reference.nearest(obs.x, obs.y)
        _, _, yaw_r, delta_r = reference.point_at(s)
        clr, clr_name = plant.clearance()
        seen, s_seen = _sense(obs, s, self.sensing, belief_ref, log)
        at_cusp = segmented and _at_cusp(reference, belief_ref, self.controller, guard, limits,
                                         obs.t, s_seen, seen.v)
        settling = guard is not None and guard.settling(obs.t, seen.steer)
        # while the steering settles at standstill the tracker waits
        cmd = Command(guard.target, 0.0) if settling else self.controller.step(seen)
        if segmented:
            log.segment.append(reference.k)
        remaining = belief_ref.segment_end - s_seen if segmented else 0.0
        at_end = s_seen >= self.end_s and (not segmented or belief_ref.is_last)
        v_cmd = _speed_command(cmd.speed, belief_ref, guard if not settling else None,
                               remaining, at_end or at_cusp, segmented)
        # the last: the PID's output, set below when it runs
        row = [obs.t, obs.x, obs.y, obs.yaw, obs.v, v_cmd, obs.steer, cmd.steer, delta_r,
               lat, wrap_angle(obs.yaw - yaw_r), obs.steer - delta_r, s, clr, cmd.solve_ms,
               not cmd.failed, cmd.solver_code, 0.0]
        log.rows.append(row)
        log.extras.append(plant.extra())
        end = _ended(obs.t, clr, clr_name, lat, limits, guard, seen.v, remaining, cmd)
        if end is None and at_end and abs(seen.v) < limits.stop_speed_m_s:
            end = (Status.OK, None)
        if end is not None:
            return end
        if obs.t >= self.timeout:
            return _TIMED_OUT
        u = self.pid.step(v_cmd, seen.v, self.dt)
        row[-1] = u
        drive, brake = split_longitudinal(u, seen.v)
        if (at_end or at_cusp or settling) and abs(v_cmd) < 1e-3:
            drive, brake = 0.0, 1.0  # hold the car at the goal (or the cusp, until it stops)
        self._drive = (obs.t, cmd.steer, drive, brake)
        return None

    def result(self) -> RunResult:
        """The ended run's series and metrics."""
        return _result(self.log, self.plant, self.reference, self.goal, self.dt, self.limits,
                       self.sensing is not None, (self.status, self.reason, self.fault_tb))


_TIMED_OUT = (Status.TIMEOUT, None)  # the run's time limit: its status as set at the start


def _fault(plant: Plant, obs: Observation) -> tuple[Status, str] | None:
    """The plant's own fault, or a non-finite state (one sum: NaN or inf in any term, or an
    overflow, is non-finite: divergent)."""
    fault = plant.fault()
    if fault is None and not math.isfinite(obs.x + obs.y + obs.yaw + obs.v + obs.steer):
        fault = (Status.DIVERGED, f"non-finite state at t = {obs.t:.2f} s")
    return fault


def _at_cusp(reference, belief_ref, controller: Controller, guard, limits: LoopLimits,
             t: float, s_seen: float, v_seen: float) -> bool:
    """Whether the car is at the end of a segment that is not the last, still moving; once it
    stands there, every reference and the controller move on to the next segment (the
    direction changes, the next segment is driven from here) and it is no longer."""
    if belief_ref.is_last or s_seen < belief_ref.segment_end - limits.end_tolerance_m:
        return False
    if abs(v_seen) >= limits.stop_speed_m_s:
        return True
    for ref in {id(reference): reference, id(belief_ref): belief_ref}.values():
        ref.advance()
    if guard is not None:
        guard.start_segment(belief_ref.active, t)
    controller.advance()
    return False


def _speed_command(v_cmd: float, belief_ref, guard, remaining: float, at_stop: bool,
                   segmented: bool) -> float:
    """The tracker's speed command as driven: the cusp guard's floor and stall rules
    (``guard`` None while the steering settles or without segments), and at (or past) a
    segment's end (``at_stop``) the car stops where it is: a command against the segment's
    direction (a tracker correcting an overshoot) would be a gear change and a move of its
    own, so it is not driven; the next segment (the other gear at a cusp, the same at a
    stop-and-steer point) starts once the car stands."""
    if guard is not None:
        v_cmd = guard.speed(v_cmd, remaining, belief_ref.active.direction)
    if at_stop:
        direction = (belief_ref.active if segmented else belief_ref).direction
        if v_cmd * direction < 0.0:
            v_cmd = 0.0
    return v_cmd


def _timeout(reference: Reference, limits: LoopLimits, timeout: float | None) -> float:
    """The run's time limit, s: ``timeout``, or the reference's duration with 15 s to spare
    and 5 s a cusp; at most ``limits.max_sim_s`` (a huge or non-finite duration)."""
    cusps = len(reference.refs) - 1 if getattr(reference, "is_segmented", False) else 0
    timeout = timeout if timeout is not None else reference.duration + 15.0 + 5.0 * cusps
    return timeout if timeout <= limits.max_sim_s else limits.max_sim_s


@dataclass
class _Log:
    """What the loop records, one entry per step."""

    rows: list = field(default_factory=list)  # in the order of SERIES_KEYS
    extras: list = field(default_factory=list)  # plant.extra(), in plant.extra_keys' order
    measured: list = field(default_factory=list)  # in MEASURED_KEYS' order (with sensing)
    segment: list = field(default_factory=list)  # the segment driven (a segmented reference)


def _sense(obs: Observation, s: float, sensing, belief_ref, log: _Log):
    """What the car believes of ``obs`` and where on its path (m) it believes it is; the
    belief logged with sensing, the truth passed through without."""
    if sensing is None:
        return obs, s
    seen = sensing.observe(obs)
    _, s_seen, lat_m = belief_ref.nearest(seen.x, seen.y)
    yaw_m = belief_ref.point_at(s_seen)[2]
    log.measured.append((seen.x, seen.y, seen.yaw, seen.v, seen.steer, lat_m,
                         wrap_angle(seen.yaw - yaw_m), s_seen, *sensing.sigma,
                         sensing.last_nees))
    return seen, s_seen


def _ended(t: float, clr: float, clr_name: str, lat: float, limits: LoopLimits, guard,
           v_seen: float, remaining: float, cmd: Command) -> tuple[Status, str] | None:
    """How this step ends the run (a collision, a divergence, a stall or a solver given up),
    or None."""
    if clr < 0.0:
        return Status.COLLISION, f"car overlaps {clr_name} by {-clr:.3f} m at t = {t:.2f} s"
    if abs(lat) > limits.diverge_lateral_m:
        return Status.DIVERGED, (f"lateral error {lat:.2f} m exceeds "
                                 f"{limits.diverge_lateral_m:.3g} m at t = {t:.2f} s")
    stall = guard.stalled(t, v_seen, remaining) if guard is not None else None
    if stall:
        return Status.STALLED, stall
    if cmd.give_up:
        return Status.SOLVER_FAILED, (
            f"the MPC solver failed on too many consecutive steps, up to t = {t:.2f} s "
            f"(last status: {cmd.solver_status})")
    return None


def _result(log: _Log, plant: Plant, reference: Reference, goal: tuple[float, float], dt: float,
            limits: LoopLimits, sensed: bool, end: tuple) -> RunResult:
    """The run's series and metrics from ``log``, with how it ``end``-ed (status, reason,
    traceback)."""
    status, reason, fault_tb = end
    rows = log.rows
    table = np.array(rows, dtype=float).reshape(len(rows), len(SERIES_KEYS))
    series = {k: table[:, i].copy() for i, k in enumerate(SERIES_KEYS)}
    if plant.extra_keys:
        extra = np.array(log.extras, dtype=float).reshape(len(log.extras), len(plant.extra_keys))
        series.update({k: extra[:, i].copy() for i, k in enumerate(plant.extra_keys)})
    if sensed:
        # a step that ended the run (a controller fault) was sensed but never recorded
        mt = np.array(log.measured[:len(rows)], dtype=float).reshape(len(rows),
                                                                     len(MEASURED_KEYS))
        series.update({k: mt[:, i].copy() for i, k in enumerate(MEASURED_KEYS)})
    metrics = compute_metrics(series, goal, dt)
    metrics.update(measured_metrics(series, goal, dt, metrics))
    metrics.update(manoeuvre_metrics(series, limits.stop_speed_m_s))
    if getattr(reference, "is_segmented", False):
        series["segment"] = np.array(log.segment, dtype=float)
        metrics.update(segment_metrics(series, len(reference.refs)))
    swept, contact = plant.swept()  # the control instants' clearances included
    metrics["min_clearance_swept_m"] = float(swept)
    info = {"contact": bool(contact)}
    if fault_tb:
        info["traceback"] = fault_tb
    return RunResult(status, reason, metrics, series, info)
