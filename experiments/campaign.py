"""Monte Carlo campaigns: run a spec's sampled parameter space on an executor, stream one record
per run to ``DIR/runs.jsonl``, resume an interrupted campaign, and summarise it.

A campaign folder holds:

- ``spec.json``: the campaign's canonical spec; a re-run on the folder with another spec is
  refused (unless forced, which starts over);
- ``runs.jsonl``: one JSON record per finished run, appended line by line as runs finish (one
  ``write`` of a whole line on an append-only file, so a kill leaves at most a torn last line,
  which a resume drops and re-runs);
- ``summary.json``, ``junit.xml`` and ``figures/``: written atomically at the end.

Run ``(i, controller)``'s parameters and seed derive from (the spec's seed, i) alone, so a record
is the same whatever the executor, the worker count, the order of completion or the retries.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import platform
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.executors import Executor, LocalExecutor
from experiments.io import _clean, write_json
from experiments.spec import START_KEYS, CampaignSpec, SpecError
from models import Scenario, load_scenario
from models.scenario import with_overrides
from sim.errors import ErrorProfile, profile_from_dict

RUNS_FILE, SPEC_FILE, SUMMARY_FILE, JUNIT_FILE = ("runs.jsonl", "spec.json", "summary.json",
                                                  "junit.xml")
# metrics that time the machine, not the run: excluded when records are compared
TIMING_KEYS = ("wall_s", "mpc_step_ms_median", "mpc_step_ms_p99", "real_time_factor")


# --------------------------------------------------------------------------- one run

def apply_params(scenario: Scenario, profile: ErrorProfile, params: dict[str, float]
                 ) -> tuple[Scenario, ErrorProfile, tuple[float, float, float]]:
    """The scenario, error profile and start offset (m, m, rad) of a run's parameters;
    out-of-range values raise :class:`models.ScenarioError` naming the parameter."""
    scen: dict[str, dict] = {}
    errs: dict[str, dict] = {}
    offset = dict.fromkeys(START_KEYS, 0.0)
    for name, value in params.items():
        head, _, rest = name.partition(".")
        if head == "errors":
            section, _, key = rest.partition(".")
            errs.setdefault(section, {})[key] = value
        elif head == "start":
            offset[rest] = float(value)
        else:
            scen.setdefault(head, {})[rest] = value
    if scen:
        scenario = with_overrides(scenario, scen)
    if errs:
        base = profile.to_dict()
        name = base.pop("name")
        for section, table in errs.items():
            base[section] = {**base[section], **table}
        profile = profile_from_dict(base, source="campaign parameters", name=name)
        profile = dataclasses.replace(profile, source="campaign parameters")
    return scenario, profile, (offset["x_m"], offset["y_m"], offset["yaw_rad"])


@functools.lru_cache(maxsize=8)
def _base_cached(scenario: str, errors_key: str) -> tuple[Scenario, ErrorProfile]:
    from experiments.spec import base_profile

    return load_scenario(scenario), base_profile(json.loads(errors_key))


def _base(scenario: str, errors: str | dict) -> tuple[Scenario, ErrorProfile]:
    return _base_cached(scenario, json.dumps(errors, sort_keys=True))


@functools.lru_cache(maxsize=32)
def _plan(scenario: Scenario, seed: int, planner: str = "paper"):
    from planner.planners import plan_with

    return plan_with(scenario, planner, seed=seed)


@functools.lru_cache(maxsize=1)
def provenance() -> dict[str, str]:
    """Versions and machine of the process that ran a record."""
    from importlib import metadata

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


def run_task(spec: CampaignSpec, task: dict, *, video: str | None = None):
    """Run one task ``{index, seed, controller, params}``: the :class:`sim.RunResult`."""
    from sim import track

    sc0, prof0 = _base(spec.scenario, spec.errors)
    sc, profile, offset = apply_params(sc0, prof0, task["params"])
    pr = _plan(sc, spec.seed, spec.planner)
    options = {"video": video, "seed": task["seed"]} if video else None
    return track(sc, task["controller"], sim=spec.sim, plan_result=pr, errors=profile,
                 seed=task["seed"], compensate_latency=spec.compensate_latency or None,
                 start_offset=offset, plant_options=options)


def record_of(task: dict, result, wall_s: float) -> dict:
    """The run's record (JSON-safe)."""
    d = result.to_dict()
    metrics = {k: v for k, v in result.metrics.items()
               if isinstance(v, int | float) and not isinstance(v, bool)}
    out = {**task, "status": d["status"], "reason": d["reason"],
           "verdict": d["verdict"], "margin": d["margin"], "criteria": d["criteria"],
           "metrics": metrics, "wall_s": wall_s, "provenance": provenance()}
    if d.get("traceback"):  # a controller plugin that raised: its traceback, for the record
        out["traceback"] = d["traceback"]
    return _clean(out)


def _failed_record(task: dict, status: str, reason: str, wall_s: float) -> dict:
    return _clean({**task, "status": status, "reason": reason, "verdict": "fail",
                   "margin": None, "criteria": [], "metrics": {}, "wall_s": wall_s,
                   "provenance": provenance()})


def run_batch(spec_dict: dict, tasks: list[dict]) -> list[dict]:
    """Run ``tasks`` in this process (the executors' unit of work). A run that raises is a
    failed record with the reason; it is not retried."""
    from planner import PlannerError

    spec = spec_from_stored(spec_dict)
    out = []
    for task in tasks:
        t0 = time.perf_counter()
        try:
            res = run_task(spec, task)
            out.append(record_of(task, res, time.perf_counter() - t0))
        except PlannerError as exc:
            out.append(_failed_record(task, "no_plan", str(exc), time.perf_counter() - t0))
        except Exception as exc:  # noqa: BLE001 - a crashing run is data, not a crash
            out.append(_failed_record(task, "error", f"{type(exc).__name__}: {exc}",
                                      time.perf_counter() - t0))
    return out


def lost_batch(tasks: list[dict], reason: str) -> list[dict]:
    """Records for runs whose worker died on every retry."""
    return [_failed_record(t, "error", reason, 0.0) for t in tasks]


@functools.lru_cache(maxsize=8)
def _spec_cached(key: str) -> CampaignSpec:
    from experiments.spec import spec_from_stored_dict

    return spec_from_stored_dict(json.loads(key))


def spec_from_stored(d: dict) -> CampaignSpec:
    return _spec_cached(json.dumps(d, sort_keys=True))


# --------------------------------------------------------------------------- the folder

def read_records(path: Path) -> list[dict]:
    """The whole lines of ``runs.jsonl`` (a torn last line from a kill is left out)."""
    if not path.exists():
        return []
    out = []
    with path.open("rb") as fh:
        for line in fh:
            if not line.endswith(b"\n"):
                break
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                break
    return out


def _truncate_torn(path: Path) -> None:
    """Cut a torn last line off ``runs.jsonl`` so that appends start on a fresh line."""
    if not path.exists():
        return
    data = path.read_bytes()
    keep = data.rfind(b"\n") + 1
    if keep != len(data):
        with path.open("r+b") as fh:
            fh.truncate(keep)


class _Appender:
    """Append whole lines to ``runs.jsonl``: one ``os.write`` per line on an O_APPEND file."""

    def __init__(self, path: Path) -> None:
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(self, record: dict) -> None:
        os.write(self.fd, (json.dumps(record, allow_nan=False) + "\n").encode())

    def close(self) -> None:
        os.fsync(self.fd)
        os.close(self.fd)


def _spec_diff(a: dict, b: dict) -> str:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            return k
    return ""


@dataclass(frozen=True)
class CampaignResult:
    out: Path
    summary: dict
    stopped: str | None  # why it stopped before every run was done, or None
    ran: int  # runs this call made (the rest were on disk already)


def tasks_of(spec: CampaignSpec) -> list[dict]:
    """Every run of the campaign in order: parameter sample i with each controller."""
    samples = spec.samples()
    return [{"index": i, "seed": spec.run_seed(i), "controller": c, "params": p}
            for i, p in enumerate(samples) for c in spec.controllers]


def batch_size(n_tasks: int, workers: int, sim: str) -> int:
    """Runs per executor task: enough to amortise the task overhead, small enough that every
    worker gets several batches (load balance, and little lost when a worker dies)."""
    cap = 2 if sim == "mujoco" else 16  # a MuJoCo run is ~0.1 s, a kinematic one ~0.05 s
    return max(1, min(cap, math.ceil(n_tasks / (4 * max(workers, 1)))))


def run_campaign(spec: CampaignSpec, out: str | Path, *, executor: Executor | None = None,
                 force: bool = False, progress: bool = False,
                 on_record: Callable[[dict], None] | None = None, videos: int = 0
                 ) -> CampaignResult:
    """Run (or resume) ``spec`` into the folder ``out``."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SpecError("--out", f"{out} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    stored = spec.to_dict()
    spec_path, runs_path = out / SPEC_FILE, out / RUNS_FILE
    if spec_path.exists():
        try:
            old = json.loads(spec_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            old = None
        if old != stored:
            if not force:
                key = _spec_diff(old or {}, stored) or "spec"
                raise SpecError("--out", f"{out} holds a different campaign (its {key} differs); "
                                "give another --out, or --force to start it over")
            for f in (runs_path, out / SUMMARY_FILE, out / JUNIT_FILE):
                f.unlink(missing_ok=True)
    write_json(spec_path, stored)
    _truncate_torn(runs_path)
    done = {(r["index"], r["controller"]) for r in read_records(runs_path)}
    failures = sum(1 for r in read_records(runs_path) if r["verdict"] != "pass")
    todo = [t for t in tasks_of(spec) if (t["index"], t["controller"]) not in done]
    own = executor is None
    executor = executor or LocalExecutor()
    size = batch_size(len(todo), executor.workers, spec.sim)
    stopped: str | None = None
    t_start = time.monotonic()

    def batches() -> Iterator[list[dict]]:
        nonlocal stopped
        for k in range(0, len(todo), size):
            if spec.wall_s and time.monotonic() - t_start > spec.wall_s:
                stopped = f"wall time {spec.wall_s:g} s reached"
                return
            if spec.max_failures and failures >= spec.max_failures:
                stopped = f"{spec.max_failures} failures reached"
                return
            yield todo[k:k + size]

    bar = _progress(len(todo), progress)
    appender = _Appender(runs_path)
    ran = 0
    try:
        for recs in executor.imap(functools.partial(run_batch, stored), batches(),
                                  lost=lost_batch):
            for r in recs:
                appender.write(r)
                ran += 1
                failures += r["verdict"] != "pass"
                if on_record is not None:
                    on_record(r)
            if bar is not None:
                bar.update(len(recs))
                bar.set_postfix_str(f"failed {failures}", refresh=False)
    finally:
        appender.close()
        if bar is not None:
            bar.close()
        if own:
            executor.close()
    from experiments.summary import summarise, write_outputs

    records = read_records(runs_path)
    summary = summarise(spec, records, stopped=stopped)
    write_outputs(spec, records, summary, out, videos=videos)
    return CampaignResult(out, summary, stopped, ran)


def _progress(total: int, enabled: bool):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="campaign", smoothing=0.1, dynamic_ncols=True)


def compare_records(a: dict, b: dict) -> list[str]:
    """Keys (``metrics.*`` included) on which two records of the same run differ, timings and
    provenance aside."""
    diff = []
    for k in sorted(set(a) | set(b)):
        if k in ("wall_s", "provenance"):
            continue
        if k == "metrics":
            ma, mb = a.get(k, {}), b.get(k, {})
            diff += [f"metrics.{m}" for m in sorted(set(ma) | set(mb))
                     if m not in TIMING_KEYS and ma.get(m) != mb.get(m)]
        elif a.get(k) != b.get(k):
            diff.append(k)
    return diff


def replay(out: str | Path, index: int, controller: str | None = None,
           video: str | None = None) -> tuple[dict, Any, dict]:
    """Re-run run ``index`` of the campaign in ``out``: (its stored record, the new
    :class:`sim.RunResult`, the new record)."""
    out = Path(out)
    spec_path = out / SPEC_FILE
    if not spec_path.is_file():
        raise SpecError("DIR", f"{out} holds no campaign ({SPEC_FILE} missing)")
    spec = spec_from_stored(json.loads(spec_path.read_text(encoding="utf-8")))
    recs = [r for r in read_records(out / RUNS_FILE) if r["index"] == index]
    if not recs:
        raise SpecError("--run", f"no record of run {index} in {out / RUNS_FILE}")
    if controller is not None:
        recs = [r for r in recs if r["controller"] == controller]
        if not recs:
            raise SpecError("--controller", f"run {index} has no {controller} record")
    elif len(recs) > 1:
        raise SpecError("--controller", f"run {index} ran with "
                        f"{', '.join(r['controller'] for r in recs)}; choose one")
    rec = recs[0]
    task = {k: rec[k] for k in ("index", "seed", "controller", "params")}
    t0 = time.perf_counter()
    res = run_task(spec, task, video=video)
    return rec, res, record_of(task, res, time.perf_counter() - t0)

