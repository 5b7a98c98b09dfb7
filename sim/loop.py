"""One closed loop for every plant: controller at 20 Hz under zero-order hold, PID speed loop,
per-step records, end conditions and the metrics of the paper's section 5.1.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from control import PID, Command, Observation, Reference, split_longitudinal

E_HAT = 0.35  # Eq. (37) lateral error threshold, m
W4, W5 = 10.0, 1.0  # Eq. (40) weights
DIVERGE_LATERAL_M = 1.5  # lateral error beyond which a run is "diverged", m
STOP_SPEED = 0.02  # |v| below which the car counts as stopped, m/s
# the per-step series every run records (plants add their own extra_keys)
SERIES_KEYS = ("t", "x", "y", "yaw", "v", "v_cmd", "steer", "steer_cmd", "steer_ref", "lat_err",
               "yaw_err", "steer_err", "s", "clearance", "solve_ms", "solver_ok", "solver_code")


class Status(enum.Enum):
    """How a closed-loop run ended."""

    OK = "ok"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    SOLVER_FAILED = "solver_failed"
    DIVERGED = "diverged"


class Plant(Protocol):
    extra_keys: tuple[str, ...]  # names of the values extra() returns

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

    def to_dict(self) -> dict:
        info = {k: v for k, v in self.info.items() if k != "plant"}
        return {**info, "status": self.status.value, "reason": self.reason, **self.metrics}


def run_closed_loop(plant: Plant, controller: Controller, reference: Reference, *,
                    goal: tuple[float, float], dt: float = 0.05, timeout: float | None = None,
                    pid: PID | None = None) -> RunResult:
    """Drive ``plant`` with ``controller`` until the goal, a fault or ``timeout`` (s).

    ``reference`` measures the tracking errors (it is not the controller's own instance).
    """
    pid = pid or PID()
    pid.reset()
    controller.reset()
    reference.reset()
    timeout = timeout if timeout is not None else reference.duration + 15.0
    rows: list[tuple] = []  # one record per step, in the order of SERIES_KEYS
    extras: list[tuple] = []  # plant.extra() per step, in the order of plant.extra_keys
    status, reason = Status.TIMEOUT, f"did not reach the goal within {timeout:.1f} s"
    path_len = reference.path.length
    while True:
        obs = plant.observe()
        fault = plant.fault()
        # one sum: NaN or inf in any term (or an overflow, as divergent) makes it non-finite
        if fault is None and not math.isfinite(obs.x + obs.y + obs.yaw + obs.v + obs.steer):
            fault = (Status.DIVERGED, f"non-finite state at t = {obs.t:.2f} s")
        if fault is not None:
            status, reason = fault
            break
        _, s, lat = reference.nearest(obs.x, obs.y)
        _, _, yaw_r, delta_r = reference.point_at(s)
        clr, clr_name = plant.clearance()
        cmd = controller.step(obs)
        rows.append((obs.t, obs.x, obs.y, obs.yaw, obs.v, cmd.speed, obs.steer, cmd.steer,
                     delta_r, lat, obs.yaw - yaw_r, obs.steer - delta_r, s, clr, cmd.solve_ms,
                     not cmd.failed, cmd.solver_code))
        extras.append(plant.extra())
        if clr < 0.0:
            status, reason = Status.COLLISION, (f"car overlaps {clr_name} by {-clr:.3f} m at "
                                                f"t = {obs.t:.2f} s")
            break
        if abs(lat) > DIVERGE_LATERAL_M:
            status, reason = Status.DIVERGED, (f"lateral error {lat:.2f} m exceeds "
                                               f"{DIVERGE_LATERAL_M} m at t = {obs.t:.2f} s")
            break
        if cmd.give_up:
            status, reason = Status.SOLVER_FAILED, (
                f"the MPC solver failed on too many consecutive steps, up to t = {obs.t:.2f} s "
                f"(last status: {cmd.solver_status})")
            break
        at_end = s >= path_len - 0.01
        if at_end and abs(obs.v) < STOP_SPEED:
            status, reason = Status.OK, None
            break
        if obs.t >= timeout:
            break
        u = pid.step(cmd.speed, obs.v, dt)
        drive, brake = split_longitudinal(u, obs.v)
        if at_end and abs(cmd.speed) < 1e-3:
            drive, brake = 0.0, 1.0  # hold the car at the goal
        plant.advance(cmd.steer, drive, brake, dt)
    table = np.array(rows, dtype=float).reshape(len(rows), len(SERIES_KEYS))
    series = {k: table[:, i].copy() for i, k in enumerate(SERIES_KEYS)}
    if plant.extra_keys:
        extra = np.array(extras, dtype=float).reshape(len(extras), len(plant.extra_keys))
        series.update({k: extra[:, i].copy() for i, k in enumerate(plant.extra_keys)})
    metrics = compute_metrics(series, goal, dt)
    return RunResult(status, reason, metrics, series)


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
    return {
        "max_lateral_error_m": float(lat.max()),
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
