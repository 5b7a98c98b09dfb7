"""Assemble a tracking run: plan, reference, controller and plant for a scenario."""

from __future__ import annotations

import time

import numpy as np

from control import MPCConfig, MPCController, Observation, PurePursuit, Reference
from models import Scenario
from planner import PlanResult, plan, pose_clearance
from sim.kinematic import KinematicPlant
from sim.loop import RunResult, Status, run_closed_loop


class KinematicLoopPlant:
    """The kinematic plant with the planner's footprint check as its collision sensor."""

    def __init__(self, scenario: Scenario, start: tuple[float, float, float],
                 **plant_kw) -> None:
        self.scenario = scenario
        self.plant = KinematicPlant(scenario.vehicle, start, **plant_kw)
        self._obstacles = scenario.obstacles()

    def observe(self) -> Observation:
        s = self.plant.state
        return Observation(s.t, s.x, s.y, s.yaw, s.v, s.steer)

    def advance(self, steer_cmd: float, drive: float, brake: float, duration: float) -> None:
        self.plant.advance(steer_cmd, drive, brake, duration)

    def clearance(self) -> tuple[float, str]:
        s = self.plant.state
        return pose_clearance(self.scenario.vehicle, self._obstacles, s.x, s.y, s.yaw)

    def fault(self) -> tuple[Status, str] | None:
        return None

    extra_keys: tuple[str, ...] = ()

    def extra(self) -> tuple[float, ...]:
        return ()


PROFILE_ACCEL_SHARE = 0.5  # the speed profile uses this share of the car's acceleration limit


def make_reference(scenario: Scenario, plan_result: PlanResult) -> Reference:
    """Reference along the plan. The profile accelerates and stops at half the car's limit so
    that the controllers keep authority to correct a lagging speed (with the full limit, the
    MPC's increment bounds leave no room to brake harder than the profile)."""
    v = scenario.vehicle
    return Reference(plan_result.path, scenario.speed, PROFILE_ACCEL_SHARE * v.max_accel,
                     v.wheelbase)


def make_controller(kind: str, scenario: Scenario, plan_result: PlanResult, *,
                    np_: int = 46, ld: float = -0.5, mpc_config: MPCConfig | None = None):
    """An ``mpc`` or ``pp`` controller for the planned path."""
    v = scenario.vehicle
    ref = make_reference(scenario, plan_result)
    if kind == "mpc":
        cfg = mpc_config or MPCConfig.from_np(np_, v_max=max(2.0, 2 * abs(scenario.speed)))
        return MPCController(ref, wheelbase=v.wheelbase, max_steer=v.max_steer,
                             max_steer_rate=v.max_steer_rate, max_accel=v.max_accel, config=cfg)
    if kind == "pp":
        return PurePursuit(ref, wheelbase=v.wheelbase, max_steer=v.max_steer, preview=ld)
    raise ValueError(f"controller: unknown {kind!r}; use mpc or pp")


def track(scenario: Scenario, controller: str = "mpc", *, sim: str = "kinematic",
          np_: int = 46, ld: float = -0.5, seed: int = 0, plan_result: PlanResult | None = None,
          mpc_config: MPCConfig | None = None, plant_options: dict | None = None) -> RunResult:
    """Plan (unless ``plan_result`` is given) and track ``scenario`` in the chosen simulator."""
    plan_result = plan_result or plan(scenario, seed=seed)
    ctrl = make_controller(controller, scenario, plan_result, np_=np_, ld=ld,
                           mpc_config=mpc_config)
    start = (*plan_result.start, 0.0)
    if sim == "kinematic":
        plant = KinematicLoopPlant(scenario, start, **(plant_options or {}))
    elif sim == "mujoco":
        from sim.mujoco_plant import MujocoPlant

        plant = MujocoPlant(scenario, plan_result, start, **(plant_options or {}))
    else:
        raise ValueError(f"sim: unknown {sim!r}; use kinematic or mujoco")
    wall = time.perf_counter()
    result = run_closed_loop(plant, ctrl, make_reference(scenario, plan_result),
                             goal=plan_result.goal)
    wall = time.perf_counter() - wall
    cfg = getattr(ctrl, "cfg", None)
    info = {"controller": controller, "sim": sim, "scenario": scenario.name,
            "Np": cfg.np_ if cfg else None, "Nc": cfg.nc if cfg else None,
            "ld": ld if controller == "pp" else None}
    metrics = dict(result.metrics)
    if sim == "mujoco":
        metrics.update(_mujoco_metrics(result, plant, wall))
        info["video"] = plant.close()
        info["collision_geoms"] = list(plant.collision[:2]) if plant.collision else None
        info["plant"] = plant
    return RunResult(result.status, result.reason, metrics, result.series, info)


def _mujoco_metrics(result: RunResult, plant, wall_s: float) -> dict[str, float]:
    s = result.series
    if "slip_angle" not in s or s["slip_angle"].size == 0:
        return {"real_time_factor": 0.0}
    steer_err = max(float(np.abs(s["steer_left"] - s["steer_left_cmd"]).max()),
                    float(np.abs(s["steer_right"] - s["steer_right_cmd"]).max()))
    return {
        "max_slip_angle_rad": float(np.abs(s["slip_angle"]).max()),
        "max_wheel_speed_slip": float(np.abs(s["wheel_speed_slip"]).max()),
        "max_wheel_steer_tracking_error_rad": steer_err,
        "real_time_factor": float(s["t"][-1] / wall_s) if wall_s > 0 else 0.0,
    }
