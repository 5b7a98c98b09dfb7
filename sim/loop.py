"""One closed loop for every plant: controller at 20 Hz under zero-order hold, PID speed loop,
per-step records, end conditions and the metrics of the paper's section 5.1.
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
from parksuite.models.criteria import gear_changes
from parksuite.models.paper_numbers import length_scale
from parksuite.sim.plugin_guard import PluginFault
from parksuite.sim.verdict import Verdict

E_HAT = 0.35  # Eq. (37) lateral error threshold, m
W4, W5 = 10.0, 1.0  # Eq. (40) weights
# the per-step series every run records (plants add their own extra_keys)
SERIES_KEYS = ("t", "x", "y", "yaw", "v", "v_cmd", "steer", "steer_cmd", "steer_ref", "lat_err",
               "yaw_err", "steer_err", "s", "clearance", "solve_ms", "solver_ok", "solver_code",
               "u_long")
# what the car's own localisation saw, recorded when the controller does not see the truth
MEASURED_KEYS = ("m_x", "m_y", "m_yaw", "m_v", "m_steer", "m_lat_err", "m_yaw_err", "m_s",
                 "m_sigma_x", "m_sigma_y", "m_sigma_yaw", "m_nees")
# metrics that depend on the state: each also as measured by the car (prefix "measured_")
STATE_METRICS = ("max_lateral_error_m", "max_lateral_error_after_1m_m",
                 "mean_lateral_error_m", "final_lateral_error_m",
                 "total_lateral_error_m", "max_yaw_error_rad", "mean_yaw_error_rad",
                 "final_yaw_rad", "final_position_error_m", "J2", "J3")


SETTLED_AFTER_M = 1.0  # travel after which a lateral error counts as tracking, m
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


def run_closed_loop(plant: Plant, controller: Controller, reference: Reference, *,
                    goal: tuple[float, float], dt: float = 0.05, timeout: float | None = None,
                    pid: PID | None = None, limits: LoopLimits | None = None,
                    sensing=None, actuators=None, segment_guard=None) -> RunResult:
    """Drive ``plant`` with ``controller`` until the goal, a fault or ``timeout`` (s).

    ``reference`` measures the tracking errors (it is not the controller's own instance).
    ``sensing`` (a :class:`parksuite.sim.errors.sensors.Sensing`) turns the true state into what the
    car believes; the controller, the PID and the car's own end decision (at the end and stopped)
    use that belief, the metrics and the simulator's fault checks the true state. ``actuators``
    (a :class:`parksuite.sim.errors.actuators.Actuators`) carries the commands to the plant. Without
    either the controller sees the truth and drives the plant directly. ``segment_guard`` (a
    :class:`parksuite.sim.cusps.SegmentGuard`) sets the steering at standstill before each segment
    of a manoeuvre, floors its speed and ends a stalled run.
    """
    pid = pid or PID()
    pid.reset()
    reference.reset()
    limits = limits or LoopLimits()
    timeout = _timeout(reference, limits, timeout)
    log = _Log()
    status, reason = Status.TIMEOUT, f"did not reach the goal within {timeout:.1f} s"
    fault_tb = None  # the traceback of a controller that raised (PluginFault)
    segmented = getattr(reference, "is_segmented", False)
    end_s = (reference.length if segmented else reference.path.length) - limits.end_tolerance_m
    belief_ref = reference
    if sensing is not None:
        belief_ref = copy.copy(reference)
        belief_ref.reset()
    guard = segment_guard if segmented else None
    if guard is not None:
        guard.start_segment(belief_ref.active, 0.0)
    try:  # a tracker that fails (PluginFault) ends the run with why
        controller.reset()
        while True:
            obs = plant.observe()
            fault = plant.fault()
            # one sum: NaN or inf in any term (or an overflow, as divergent) is non-finite
            if fault is None and not math.isfinite(obs.x + obs.y + obs.yaw + obs.v + obs.steer):
                fault = (Status.DIVERGED, f"non-finite state at t = {obs.t:.2f} s")
            if fault is not None:
                status, reason = fault
                break
            _, s, lat = reference.nearest(obs.x, obs.y)
            _, _, yaw_r, delta_r = reference.point_at(s)
            clr, clr_name = plant.clearance()
            seen, s_seen = _sense(obs, s, sensing, belief_ref, log)
            at_cusp = False
            if segmented and not belief_ref.is_last:
                at_cusp = s_seen >= belief_ref.segment_end - limits.end_tolerance_m
                if at_cusp and abs(seen.v) < limits.stop_speed_m_s:
                    # stopped at the cusp: change direction, drive the next segment from here
                    for ref in {id(reference): reference, id(belief_ref): belief_ref}.values():
                        ref.advance()
                    at_cusp = False
                    if guard is not None:
                        guard.start_segment(belief_ref.active, obs.t)
                    controller.advance()
            settling = guard is not None and guard.settling(obs.t, seen.steer)
            # while the steering settles at standstill the tracker waits
            cmd = Command(guard.target, 0.0) if settling else controller.step(seen)
            if segmented:
                log.segment.append(reference.k)
            v_cmd = cmd.speed
            remaining = belief_ref.segment_end - s_seen if segmented else 0.0
            if guard is not None and not settling:
                v_cmd = guard.speed(v_cmd, remaining, belief_ref.active.direction)
            at_end = s_seen >= end_s and (not segmented or belief_ref.is_last)
            if at_end or at_cusp:
                # at (or past) a segment's end the car stops where it is: a command against
                # the segment's direction (a tracker correcting an overshoot) would be a gear
                # change and a move of its own, so it is not driven; the next segment (the
                # other gear at a cusp, the same at a stop-and-steer point) starts once the
                # car stands
                direction = (belief_ref.active if segmented else belief_ref).direction
                if v_cmd * direction < 0.0:
                    v_cmd = 0.0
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
                status, reason = end
                break
            if obs.t >= timeout:
                break
            u = pid.step(v_cmd, seen.v, dt)
            row[-1] = u
            drive, brake = split_longitudinal(u, seen.v)
            if (at_end or at_cusp or settling) and abs(v_cmd) < 1e-3:
                drive, brake = 0.0, 1.0  # hold the car at the goal (or the cusp, until it stops)
            if actuators is None:
                plant.advance(cmd.steer, drive, brake, dt)
            else:
                actuators.apply(obs.t, cmd.steer, drive, brake, dt)
    except PluginFault as f:
        status, reason, fault_tb = Status(f.status), f.reason, f.traceback
    return _result(log, plant, reference, goal, dt, limits, sensing is not None,
                   (status, reason, fault_tb))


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


def manoeuvre_metrics(series: dict[str, np.ndarray], stop_speed: float) -> dict[str, float]:
    """Gear changes (GB/T 41630-2022's count, from the commanded speed's sign wherever it
    exceeds ``stop_speed`` m/s: the gear the car is in) and the steering travel done at
    standstill (both ends of a control period below ``stop_speed``), rad: dry steering, which
    the curvature-continuous paths avoid."""
    v, steer = series["v"], series["steer"]
    dirs = [1 if x > 0 else -1 for x in series["v_cmd"].tolist() if abs(x) > stop_speed]
    still = (np.abs(v[1:]) < stop_speed) & (np.abs(v[:-1]) < stop_speed)
    return {"gear_changes": float(gear_changes(dirs)),
            "standstill_steer_rad": float(np.abs(np.diff(steer))[still].sum())
            if v.size > 1 else 0.0}


def segment_metrics(series: dict[str, np.ndarray], n: int) -> dict[str, float]:
    """Per segment k: time driving it (s) and its max lateral error (m)."""
    out: dict[str, float] = {}
    seg, t, lat = series["segment"], series["t"], np.abs(series["lat_err"])
    for k in range(n):
        mask = seg == k
        if not mask.any():
            continue
        out[f"segment{k}_duration_s"] = float(t[mask][-1] - t[mask][0])
        out[f"segment{k}_max_lateral_error_m"] = float(lat[mask].max())
    return out


def measured_metrics(series: dict[str, np.ndarray], goal: tuple[float, float], dt: float,
                     true_metrics: dict[str, float]) -> dict[str, float]:
    """The state-dependent metrics as the car's own localisation measures them (``measured_``
    prefix); equal to the true ones when the controller sees the truth."""
    if "m_x" not in series:
        return {f"measured_{k}": true_metrics[k] for k in STATE_METRICS if k in true_metrics}
    seen = dict(series)
    for k in ("x", "y", "yaw", "lat_err", "yaw_err"):
        seen[k] = series[f"m_{k}"]
    m = compute_metrics(seen, goal, dt)
    out = {f"measured_{k}": m[k] for k in STATE_METRICS if k in m}
    # the estimator's consistency: mean NEES of (x, y, yaw), 3 for a consistent filter
    if "m_nees" in series:
        nees = series["m_nees"]
        out["mean_nees"] = float(nees.mean()) if nees.size else float("nan")
    return out


def compute_metrics(series: dict[str, np.ndarray], goal: tuple[float, float],
                    dt: float) -> dict[str, float]:
    """Section 5.1 metrics, J2 (Eq. 37) and J3 (Eq. 40) from the per-step series."""
    nan = float("nan")
    lat = np.abs(series["lat_err"])
    if lat.size == 0:
        return {"duration_s": 0.0}
    steer_err = series["steer_err"]
    yaw_err = np.abs(series["yaw_err"])
    solve = series["solve_ms"][series["solve_ms"] > 0]
    # the error once the car has travelled SETTLED_AFTER_M: an offset at the start (a car
    # placed off its path) is not tracking, and the paper's real test planned from the pose
    # where the car stood
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(series["x"]),
                                                          np.diff(series["y"])))])
    settled = lat[travelled >= SETTLED_AFTER_M]
    return {
        "max_lateral_error_m": float(lat.max()),
        "max_lateral_error_after_1m_m": float(settled.max()) if settled.size else nan,
        "mean_lateral_error_m": float(lat.mean()),
        "final_lateral_error_m": float(series["lat_err"][-1]),
        "total_lateral_error_m": float(lat.sum()),
        "max_steer_rad": float(np.abs(series["steer"]).max()),
        "max_steer_error_rad": float(np.abs(steer_err).max()),
        "mean_steer_error_rad": float(np.abs(steer_err).mean()),
        "final_steer_error_rad": float(steer_err[-1]),
        "max_yaw_error_rad": float(yaw_err.max()),
        "mean_yaw_error_rad": float(yaw_err.mean()),
        "final_yaw_rad": float(series["yaw"][-1]),
        "final_position_error_m": float(math.hypot(series["x"][-1] - goal[0],
                                                   series["y"][-1] - goal[1])),
        "min_clearance_m": float(series["clearance"].min()),
        "J2": float(lat.sum() * dt / E_HAT),
        "J3": float(W4 * lat.sum() + W5 * np.var(series["steer"])),
        "duration_s": float(series["t"][-1]),
        "mpc_step_ms_median": float(np.median(solve)) if solve.size else nan,
        "mpc_step_ms_p99": float(np.percentile(solve, 99)) if solve.size else nan,
    }
