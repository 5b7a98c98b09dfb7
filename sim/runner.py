"""Assemble a tracking run: plan, reference, controller and plant for a scenario; track one
request (a batch of one) or many (a batch of K, refilled as runs end)."""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterable, Iterator

import numpy as np

from parksuite.control import MPCConfig, Observation, Reference
from parksuite.control.exec_controller import exec_controller_class
from parksuite.control.latency import LatencyCompensated
from parksuite.control.plugin import DEFAULT_LD_M, option_names, resolve_controller
from parksuite.control.segments import SegmentedReference, SegmentSequencer
from parksuite.models import Scenario
from parksuite.models.process.program import ProgramFault
from parksuite.planner import PlannerError, PlanResult, clearance
from parksuite.planner.planners import plan_with
from parksuite.planner.plugin_loader import PluginRef
from parksuite.sim.batch import Batch, drive
from parksuite.sim.cusps import CuspPolicy, SegmentGuard
from parksuite.sim.errors.actuators import Actuators, draw_per_seed
from parksuite.sim.errors.sensors import Sensing
from parksuite.sim.kinematic import KinematicLoopPlant
from parksuite.sim.loop import CarLoop, LoopLimits, RunResult
from parksuite.sim.plugin_guard import GuardedController
from parksuite.sim.plugin_process import PluginProcess, RemoteFault
from parksuite.sim.request import TrackRequest
from parksuite.sim.verdict import RunFacts, Verdict, judge

CONTROL_DT_S = 0.05  # control period (20 Hz), s
ERROR_STREAM = 0x5EED  # second entropy word of the error draws' seed sequence: (seed, this)
PROFILE_ACCEL_SHARE = 0.5  # the speed profile uses this share of the car's acceleration limit


def make_reference(scenario: Scenario, plan_result: PlanResult):
    """Reference along the plan. The profile accelerates and stops at half the car's limit so
    that the controllers keep authority to correct a lagging speed (with the full limit, the
    MPC's increment bounds leave no room to brake harder than the profile). A plan of several
    segments gets one reference per segment, at the scenario's speed in its direction."""
    v = scenario.vehicle
    segs = plan_result.path_segments
    if len(segs) == 1 and segs[0].direction < 0:
        return Reference(segs[0].path, scenario.speed, PROFILE_ACCEL_SHARE * v.max_accel,
                         v.wheelbase)
    return SegmentedReference([
        Reference(seg.path, seg.direction * abs(scenario.speed),
                  PROFILE_ACCEL_SHARE * v.max_accel, v.wheelbase) for seg in segs])


def options_for(ref: PluginRef, options: dict | None = None, *,
                       np_: int | None = None, ld: float | None = None,
                       mpc_config: MPCConfig | None = None) -> dict:
    """The keyword options for the controller ``ref``: ``options`` as given (each must be one
    the class takes), plus the MPC's horizon ``np_`` or ``mpc_config`` (as ``config``) and pure
    pursuit's preview ``ld`` wherever the class takes an option of that name."""
    opts = {**dict(ref.options), **(options or {})}  # the spec's own, then the caller's
    names = option_names(ref.cls)
    if names is not None:
        unknown = sorted(set(opts) - names)
        if unknown:
            raise ValueError(f"controller options: {ref.name} takes no {', '.join(unknown)}; "
                             f"it takes {', '.join(sorted(names)) or 'none'}")
    for key, value in (("np_", np_), ("ld", ld), ("config", mpc_config)):
        if value is not None and key not in opts and (names is None or key in names):
            opts[key] = value
    return opts


def make_controller(kind: str | type, scenario: Scenario, plan_result: PlanResult, *,
                    np_: int | None = None, ld: float | None = None,
                    mpc_config: MPCConfig | None = None, options: dict | None = None):
    """The controller ``kind`` (a built-in name, a plugin spec or a class,
    :mod:`parksuite.control.plugin`) for the planned path: one instance per segment, sequenced, for
    a plan of several."""
    ref = kind if isinstance(kind, PluginRef) else resolve_controller(kind)
    opts = options_for(ref, options, np_=np_, ld=ld, mpc_config=mpc_config)
    reference = make_reference(scenario, plan_result)
    v = scenario.vehicle
    if isinstance(reference, SegmentedReference):
        return SegmentSequencer([ref.cls(r, v, dt=CONTROL_DT_S, **opts) for r in reference.refs])
    return ref.cls(reference, v, dt=CONTROL_DT_S, **opts)


class TrackJob:
    """One request set up to run (:class:`TrackRequest`): planned (unless the request carries a
    plan), its plant, controller and errors built; :attr:`car` is its closed loop, to step alone
    (:func:`track`) or in a batch (:func:`track_many`), then :meth:`finish` judges it."""

    def __init__(self, request: TrackRequest) -> None:
        rq = self.request = request
        plan_result = rq.plan_result or plan_with(rq.scenario, rq.planner, seed=rq.seed)
        self.start, sensing, self.actuation, plan_result = start_state(rq, plan_result)
        if not plan_result.path_segments:  # the search found no manoeuvre: nothing to track
            raise PlannerError(plan_result.reason or "no path")
        self.plan_result = plan_result
        self.ref, self.opts, self.ctrl, guarded = _controller(rq, plan_result)
        self.plant, self.not_applied = _plant(rq, plan_result, self.start)
        v = rq.scenario.vehicle
        actuators = (None if rq.errors.actuates_exactly
                     else Actuators(self.plant, self.actuation))
        self.limits = LoopLimits.for_vehicle(v)
        guard = SegmentGuard(CuspPolicy().for_vehicle(v), v.wheelbase,
                             self.limits.stop_speed_m_s)
        self.car = CarLoop(self.plant, guarded, make_reference(rq.scenario, plan_result),
                           goal=plan_result.goal, dt=CONTROL_DT_S, limits=self.limits,
                           sensing=sensing, actuators=actuators, segment_guard=guard)
        self._wall0 = time.perf_counter()

    def close(self) -> None:
        """Stop the controller's own process, if it has one (a plugin's)."""
        ctrl = self.ctrl
        if isinstance(ctrl, PluginProcess):
            ctrl.close()
        elif isinstance(getattr(ctrl, "tracker", None), PluginProcess):
            ctrl.tracker.close()  # latency compensation around a plugin

    def finish(self) -> RunResult:
        """The ended run, its metrics, information and verdict."""
        self.close()
        wall = time.perf_counter() - self._wall0
        rq, plant, ctrl, result = self.request, self.plant, self.ctrl, self.car.result()
        info = _info(rq, self.plan_result, self.ref, self.opts, ctrl, self.actuation,
                     self.start, result)
        if self.not_applied:
            info["errors_not_applied"] = self.not_applied
        metrics = dict(result.metrics)
        metrics.update(_solve_stats(ctrl) if ctrl is not None else {})
        metrics["wall_s"] = wall
        if rq.sim == "mujoco":
            metrics.update(_mujoco_metrics(result, plant, wall))
            info["video"] = plant.close()
            info["collision_geoms"] = list(plant.collision[:2]) if plant.collision else None
            info["plant"] = plant
        verdict = judge_run(rq.scenario, self.plan_result, result.status.value, result.series,
                            metrics, info["contact"], self.limits)
        return RunResult(result.status, result.reason, metrics, result.series, info, verdict)


def track(request: TrackRequest) -> RunResult:
    """Plan (unless the request carries a plan) and track the request's scenario in its
    simulator; judge the run against the scenario's criteria (:class:`TrackRequest`): a batch
    of one."""
    job = TrackJob(request)
    (ended,) = drive([job.car])
    if ended.error is not None:
        job.close()
        raise ended.error
    return job.finish()


def track_many(requests: Iterable[TrackRequest | Callable[[], TrackRequest]], *,
               batch: int = 1, threads: int = 1) -> Iterator[tuple[int, RunResult | Exception]]:
    """Track ``requests`` with up to ``batch`` cars stepping together (their physics on
    ``threads`` threads), refilled from ``requests`` as runs end: (index, result) as each
    ends, or (index, exception) where making its request (a callable is called as its car
    joins), setting it up or a period of its raised (that run alone). Each result is the one
    :func:`track` gives for its request."""
    if batch < 1:
        raise ValueError(f"batch: {batch} cars is not a batch; give 1 or more")
    todo = enumerate(requests)
    jobs: dict[int, TrackJob] = {}
    with Batch(threads) as cars:
        try:
            while True:
                while len(cars) < batch and (nxt := next(todo, None)) is not None:
                    i, rq = nxt
                    try:
                        jobs[i] = TrackJob(rq if isinstance(rq, TrackRequest) else rq())
                    except Exception as exc:  # noqa: BLE001 - that run's outcome
                        yield i, exc
                        continue
                    cars.add(i, jobs[i].car)
                if not len(cars):
                    return
                for e in cars.step():
                    job = jobs.pop(e.key)
                    yield e.key, _finished(job, e.error)
        finally:
            for job in jobs.values():
                job.close()


def _finished(job: TrackJob, error: Exception | None) -> RunResult | Exception:
    if error is not None:
        job.close()
        return error
    try:
        return job.finish()
    except Exception as exc:  # noqa: BLE001 - that run's outcome
        return exc


def start_state(rq: TrackRequest, plan_result: PlanResult):
    """The run's start pose (the plan's, with the profile's random start error and the
    request's offset), its sensing and actuation, and the plan (planned again from where the
    car believes it stands where the profile says so)."""
    errors, v = rq.errors, rq.scenario.vehicle
    # children 0 and 1 as before; 2 only for a profile that draws its actuation per seed
    streams = np.random.SeedSequence([rq.seed, ERROR_STREAM]).spawn(3)
    start_rng, sense_rng = (np.random.default_rng(s) for s in streams[:2])
    actuation = errors.actuation
    if actuation.per_seed:
        actuation = draw_per_seed(actuation, np.random.default_rng(streams[2]))
    st = errors.start
    dx, dy, dyaw = start_rng.standard_normal(3) * (st.x_sigma_m, st.y_sigma_m, st.yaw_sigma_rad)
    ox, oy, oyaw = rq.start_offset
    start = (plan_result.start[0] + dx + ox, plan_result.start[1] + dy + oy,
             plan_result.start_yaw + dyaw + oyaw)
    sensing = (None if errors.senses_truth
               else Sensing(errors, sense_rng, vehicle=v, dt=CONTROL_DT_S, actuation=actuation))
    if st.replan:  # the paper's procedure: plan from where the car believes it stopped
        believed = (start if sensing is None
                    else sensing.first_fix(Observation(0.0, *start, 0.0, 0.0)))
        plan_result = replan_from(rq.scenario, plan_result, believed, rq.planner, rq.seed)
    return start, sensing, actuation, plan_result


def _compensates(rq: TrackRequest) -> bool:
    """Whether the run predicts the state over the actuation latency."""
    comp = (rq.errors.estimator.compensate_latency if rq.compensate_latency is None
            else rq.compensate_latency)
    return bool(comp and rq.errors.actuation.latency_s > 0)


def _controller(rq: TrackRequest, plan_result: PlanResult):
    """(the plugin reference, its options, the controller or None where a plugin failed to
    build, the guarded controller the loop steps)."""
    ref = resolve_controller(rq.controller)
    opts = options_for(ref, rq.controller_options, np_=rq.np_, ld=rq.ld,
                       mpc_config=rq.mpc_config)
    build_error = None
    if ref.source == "built-in":  # the built-ins' option checks are input errors
        ctrl = make_controller(ref, rq.scenario, plan_result, options=opts)
    elif ref.source.startswith("exec"):  # a program of its own already: no fork needed
        ref = PluginRef(ref.name, exec_controller_class(ref.name, rq.step_budget_s),
                        ref.source)
        try:
            ctrl = make_controller(ref, rq.scenario, plan_result, options=opts)
        except ProgramFault as exc:
            ctrl, build_error = None, exc
    else:  # a plugin runs in a process of its own (parksuite.sim.plugin_process)
        try:
            ctrl = PluginProcess(lambda: make_controller(ref, rq.scenario, plan_result,
                                                         options=opts), rq.step_budget_s)
        except RemoteFault as exc:
            ctrl, build_error = None, exc
    if ctrl is not None and _compensates(rq):
        ctrl = LatencyCompensated(ctrl, latency_s=rq.errors.actuation.latency_s,
                                  wheelbase=rq.scenario.vehicle.wheelbase, dt=CONTROL_DT_S)
    guarded = GuardedController(ctrl, ref.name, rq.step_budget_s, build_error=build_error)
    return ref, opts, ctrl, guarded


def _plant(rq: TrackRequest, plan_result: PlanResult, start: tuple[float, float, float]):
    """The request's plant at ``start``, and the profile's keys it leaves out."""
    options = dict(rq.plant_options)
    if rq.sim == "kinematic":
        plant = KinematicLoopPlant(rq.scenario, start, steer_ramp=rq.steer_ramp, **options)
        return plant, rq.errors.mujoco_only_keys()
    from parksuite.sim.physics.mujoco_plant import MujocoPlant

    if rq.errors.mujoco_only_keys():
        options.update(vehicle_errors=rq.errors.vehicle, road=rq.errors.road)
    return MujocoPlant(rq.scenario, plan_result, start, **options), []


def _info(rq: TrackRequest, plan_result: PlanResult, ref: PluginRef, opts: dict, ctrl,
          actuation, start: tuple[float, float, float], result) -> dict:
    """The run's ``info``: what ran, with which settings and errors, from where."""
    inner = ctrl.tracker if isinstance(ctrl, LatencyCompensated) else ctrl
    cfg = getattr(inner, "cfg", None)
    takes = option_names(ref.cls)
    errors, sc = rq.errors, rq.scenario
    info = {"controller": ref.name, "sim": rq.sim, "scenario": sc.name,
            "planner": getattr(plan_result, "planner", "paper"),
            "Np": cfg.np_ if cfg else None, "Nc": cfg.nc if cfg else None,
            "ld": (opts.get("ld", DEFAULT_LD_M) if takes is not None and "ld" in takes
                   else None), "errors": errors.name,
            "errors_unsourced": errors.unsourced(),
            "actuation": dataclasses.asdict(actuation) if errors.actuation.per_seed else None,
            "compensate_latency": _compensates(rq),
            "seed": rq.seed, "start_pose": list(start), **result.info}
    info.update(_obstacle_clearances(sc, result.series))
    if sc.origin != (0.0, 0.0) or sc.frame_yaw:  # a re-centred scene
        info["origin"] = list(sc.origin)
        info["start_pose_own_frame"] = [*sc.in_own_frame(*start[:2]),
                                        sc.yaw_in_own_frame(start[2])]
    return info


def replan_from(scenario: Scenario, plan_result: PlanResult,
                pose: tuple[float, float, float], planner: str, seed: int) -> PlanResult:
    """``plan_result`` planned again from the position of ``pose`` (x, y, yaw: where the car
    believes it stopped), with the planner that made it; unchanged where that is the plan's
    start. The heading stays the plan's (the paper's curve starts along the lane): the
    believed heading's error is one the tracker takes out."""
    if (pose[0], pose[1]) == tuple(plan_result.start):
        return plan_result
    return _replan(scenario, (pose[0], pose[1]), plan_result.start_yaw,
                   getattr(plan_result, "planner", None) or planner, seed)


@functools.lru_cache(maxsize=256)
def _replan(scenario: Scenario, xy: tuple[float, float], yaw: float, planner: str,
            seed: int) -> PlanResult:
    """The plan from ``xy`` (m), cached on every input: runs that share a seed (the
    controllers of one campaign sample, the rows of the real-car stage) share their first fix
    and so their plan."""
    return plan_with(dataclasses.replace(scenario, start_xy=xy, start_yaw=yaw), planner,
                     seed=seed)


def _obstacle_clearances(scenario: Scenario, series: dict[str, np.ndarray]) -> dict:
    """The true run's smallest clearance to each obstacle (the footprint check over the
    control instants, m) and the obstacle that bounds it."""
    if not series["x"].size:
        return {}
    clr = clearance(scenario.vehicle, scenario.obstacles(), series["x"], series["y"],
                    series["yaw"], per_pose=False)
    return {"clearance_per_obstacle_m": clr.per_obstacle_m,
            "nearest_obstacle": clr.nearest_obstacle}


def _solve_stats(ctrl) -> dict[str, float]:
    """The MPC's slack, clamp and fallback counts over the run (every segment's tracker)."""
    inner = getattr(ctrl, "tracker", ctrl)  # LatencyCompensated wraps the tracker
    stats = [t.stats for t in getattr(inner, "trackers", [inner]) if hasattr(t, "stats")]
    if not stats:
        return {}
    total = stats[0]
    for st in stats[1:]:
        total = total.merge(st)
    return total.to_metrics()


def judge_run(scenario: Scenario, plan_result: PlanResult, status: str,
              series: dict[str, np.ndarray], metrics: dict[str, float], contact: bool,
              limits: LoopLimits) -> Verdict:
    """The verdict of a finished run from its true series."""
    v = scenario.vehicle
    pose = ((float(series["x"][-1]), float(series["y"][-1]), float(series["yaw"][-1]))
            if series["x"].size else (math.nan, math.nan, math.nan))
    k_max = plan_result.kappa_max
    facts = RunFacts(
        status=status, final_pose=pose, goal=plan_result.goal,
        min_clearance_m=metrics.get("min_clearance_swept_m", math.nan), contact=contact,
        speeds=series["v"].tolist(), moving_speed_m_s=limits.stop_speed_m_s,
        gear_speeds=series["v_cmd"].tolist(),
        plan_feasible=plan_result.feasible, plan_reason=plan_result.reason,
        plan_kappa_slack=(v.kappa_limit - k_max) / v.kappa_limit,
        plan_clearance_m=(plan_result.clearance.min_clearance_m if plan_result.clearance
                          else math.nan))
    return judge(scenario, facts)


def _mujoco_metrics(result: RunResult, plant, wall_s: float) -> dict[str, float]:
    s = result.series
    if "slip_angle" not in s or s["slip_angle"].size == 0:
        return {"real_time_factor": 0.0}
    steer_err = max(float(np.abs(s["steer_left"] - s["steer_left_cmd"]).max()),
                    float(np.abs(s["steer_right"] - s["steer_right_cmd"]).max()))
    front = lambda k: max(float(np.abs(s[f"{k}_fl"]).max()),  # noqa: E731
                          float(np.abs(s[f"{k}_fr"]).max()))
    return {
        "max_slip_angle_rad": float(np.abs(s["slip_angle"]).max()),
        "max_wheel_speed_slip": float(np.abs(s["wheel_speed_slip"]).max()),
        "max_front_slip_angle_rad": front("slip_angle"),
        "max_front_wheel_speed_slip": front("wheel_speed_slip"),
        "max_wheel_steer_tracking_error_rad": steer_err,
        "real_time_factor": float(s["t"][-1] / wall_s) if wall_s > 0 else 0.0,
    }
