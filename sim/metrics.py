"""The metrics of a run from its per-step series: the paper's section 5.1 (tracking errors,
steering, yaw, the final pose), J2 (Eq. 37) and J3 (Eq. 40), the same as the car's own
localisation measures them, gear changes and dry steering, and per-segment figures."""

from __future__ import annotations

import math

import numpy as np

from parksuite.models.criteria import gear_changes

E_HAT = 0.35  # Eq. (37) lateral error threshold, m
W4, W5 = 10.0, 1.0  # Eq. (40) weights
# metrics that depend on the state: each also as measured by the car (prefix "measured_")
STATE_METRICS = ("max_lateral_error_m", "max_lateral_error_after_1m_m",
                 "mean_lateral_error_m", "final_lateral_error_m",
                 "total_lateral_error_m", "max_yaw_error_rad", "mean_yaw_error_rad",
                 "final_yaw_rad", "final_position_error_m", "J2", "J3")


SETTLED_AFTER_M = 1.0  # travel after which a lateral error counts as tracking, m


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
