"""The worker side of a campaign: one run of a task (its scenario, profile and plan from the
spec and the task's parameters), its record, and a batch of runs (the executors' unit of
work). Plans and specs are cached per process, keyed by everything they depend on."""

from __future__ import annotations

import functools
import json
import platform
import time
from importlib import metadata

from parksuite.experiments.campaign.params import apply_params, base_of
from parksuite.experiments.campaign.records import RecordStatus, Task
from parksuite.experiments.campaign.spec import CampaignSpec, spec_from_stored_dict
from parksuite.experiments.io import json_safe
from parksuite.models import Scenario
from parksuite.planner import PlannerError
from parksuite.planner.planners import plan_with
from parksuite.sim import VerdictLabel, track
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import track_many


@functools.lru_cache(maxsize=32)
def cached_plan(scenario: Scenario, seed: int, planner: str = "paper"):
    return plan_with(scenario, planner, seed=seed)


@functools.lru_cache(maxsize=1)
def provenance() -> dict[str, str]:
    """Versions and machine of the process that ran a record."""
    def version(pkg: str) -> str:
        try:
            return metadata.version(pkg)
        except metadata.PackageNotFoundError:
            return "not installed"

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                       cpu)
    except OSError:
        pass
    return {"parksuite": version("parksuite"), "mujoco": version("mujoco"),
            "numpy": version("numpy"), "osqp": version("osqp"),
            "python": platform.python_version(), "cpu": cpu}


def task_request(spec: CampaignSpec, task: Task, *, video: str | None = None,
                 video_fps: float | None = None) -> TrackRequest:
    """The :class:`parksuite.sim.TrackRequest` of one task ``{index, seed, controller, params}``:
    its scenario, profile and plan from the spec and the task's parameters; with ``video``, its
    MP4 at ``video_fps`` frames per simulated second (None: the video's default)."""
    sc0, prof0 = base_of(spec.scenario, spec.errors)
    sc, profile, offset = apply_params(sc0, prof0, task["params"])
    pr = cached_plan(sc, spec.seed, task.get("planner", spec.planner))
    # the video only: the plant's own seed (its settling perturbation, not an error source)
    # stays the one the run without a video has, so that a rendered replay is the record
    options = {"video": video, "video_fps": video_fps} if video else None
    return TrackRequest(sc, task["controller"], sim=spec.sim, plan_result=pr, errors=profile,
                        seed=task["seed"], compensate_latency=spec.compensate_latency or None,
                        start_offset=offset, plant_options=options,
                        step_budget_s=spec.step_budget_s or None)


def run_task(spec: CampaignSpec, task: Task, *, video: str | None = None,
             video_fps: float | None = None):
    """Run one task: the :class:`parksuite.sim.RunResult`."""
    return track(task_request(spec, task, video=video, video_fps=video_fps))


def record_of(task: Task, result, wall_s: float) -> dict:
    """The run's record (JSON-safe)."""
    d = result.to_dict()
    metrics = {k: v for k, v in result.metrics.items()
               if isinstance(v, int | float) and not isinstance(v, bool)}
    out = {**task, "status": d["status"], "reason": d["reason"],
           "verdict": d["verdict"], "margin": d["margin"],
           "tracking_margin": d["tracking_margin"], "criteria": d["criteria"],
           "metrics": metrics, "wall_s": wall_s, "provenance": provenance()}
    if d.get("traceback"):  # a controller plugin that raised: its traceback, for the record
        out["traceback"] = d["traceback"]
    return json_safe(out)


def failed_record(task: Task, status: RecordStatus, reason: str, wall_s: float) -> dict:
    return json_safe({**task, "status": status, "reason": reason, "verdict": VerdictLabel.FAIL,
                   "margin": None, "criteria": [], "metrics": {}, "wall_s": wall_s,
                   "provenance": provenance()})


def run_batch(spec_dict: dict, tasks: list[dict], batch: int = 1, threads: int = 1) -> list[dict]:
    """Run ``tasks`` in this process (the executors' unit of work), ``batch`` cars stepping
    together (:func:`parksuite.sim.runner.track_many`; their physics on ``threads`` threads);
    the records in the tasks' order. A run that raises is a failed record with the reason;
    it is not retried."""
    spec = spec_from_stored(spec_dict)
    out: dict[int, dict] = {}
    started: dict[int, float] = {}

    def request(i: int):  # made as its car joins the batch, its wall time from then
        def make() -> TrackRequest:
            started[i] = time.perf_counter()
            return task_request(spec, tasks[i])
        return make

    for i, res in track_many([request(i) for i in range(len(tasks))], batch=batch,
                             threads=threads):
        out[i] = _record(tasks[i], res, time.perf_counter() - started[i])
    return [out[i] for i in range(len(tasks))]


def _record(task: Task, res, wall_s: float) -> dict:
    """The record of a run that ended (a result) or raised (an exception)."""
    if isinstance(res, PlannerError):
        return failed_record(task, RecordStatus.NO_PLAN, str(res), wall_s)
    if isinstance(res, Exception):
        return failed_record(task, RecordStatus.ERROR, f"{type(res).__name__}: {res}", wall_s)
    return record_of(task, res, wall_s)


def lost_batch(tasks: list[dict], reason: str) -> list[dict]:
    """Records for runs whose worker died on every retry."""
    return [failed_record(t, RecordStatus.ERROR, reason, 0.0) for t in tasks]


@functools.lru_cache(maxsize=8)
def _spec_cached(key: str) -> CampaignSpec:
    return spec_from_stored_dict(json.loads(key))


def spec_from_stored(d: dict) -> CampaignSpec:
    return _spec_cached(json.dumps(d, sort_keys=True))
