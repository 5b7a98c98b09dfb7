"""Replaying one run of a campaign from its record, and comparing the two records."""

from __future__ import annotations

import json
import time
from pathlib import Path

from parksuite.experiments.campaign.records import (
    RUNS_FILE,
    SPEC_FILE,
    CampaignArgError,
    RunRecord,
    Task,
    read_records,
)
from parksuite.experiments.campaign.runner import record_of, run_task, spec_from_stored
from parksuite.sim import RunResult

# metrics that time the machine, not the run: excluded when records are compared
# what a rare-event estimate adds to a run's record (its place in the estimate, not the run)
RARE_KEYS = ("batch", "z", "stage", "weight")
TIMING_KEYS = ("wall_s", "mpc_step_ms_median", "mpc_step_ms_p99", "real_time_factor")


def compare_records(a: dict, b: dict) -> list[str]:
    """Keys (``metrics.*`` included) on which two records of the same run differ, timings and
    provenance aside."""
    diff = []
    for k in sorted(set(a) | set(b)):
        if k in ("wall_s", "provenance") or k in RARE_KEYS:
            continue
        if k == "metrics":
            ma, mb = a.get(k, {}), b.get(k, {})
            diff += [f"metrics.{m}" for m in sorted(set(ma) | set(mb))
                     if m not in TIMING_KEYS and ma.get(m) != mb.get(m)]
        elif a.get(k) != b.get(k):
            diff.append(k)
    return diff


def replay(out: str | Path, index: int, controller: str | None = None,
           video: str | None = None, video_fps: float | None = None
           ) -> tuple[RunRecord, RunResult, RunRecord]:
    """Re-run run ``index`` of the campaign in ``out``: (its stored record, the new
    :class:`parksuite.sim.RunResult`, the new record); with ``video``, rendered to that MP4 at
    ``video_fps`` frames per simulated second (None: the video's default)."""
    out = Path(out)
    spec_path = out / SPEC_FILE
    if not spec_path.is_file():
        raise CampaignArgError("out", f"{out} holds no campaign ({SPEC_FILE} missing)")
    spec = spec_from_stored(json.loads(spec_path.read_text(encoding="utf-8")))
    recs = [r for r in read_records(out / RUNS_FILE) if r["index"] == index]
    if not recs:
        raise CampaignArgError("index", f"no record of run {index} in {out / RUNS_FILE}")
    if controller is not None:  # a version's label: the controller, @ planner with several
        recs = [r for r in recs if spec.label_of(r) == controller]
        if not recs:
            raise CampaignArgError("controller", f"run {index} has no {controller} record")
    elif len(recs) > 1:
        raise CampaignArgError("controller", f"run {index} ran with "
                               f"{', '.join(spec.label_of(r) for r in recs)}; choose one")
    rec = recs[0]
    if video is not None and spec.sim != "mujoco":
        raise CampaignArgError("video", f"the campaign in {out} ran in the {spec.sim} loop; "
                               "videos are rendered in MuJoCo (sim = \"mujoco\")")
    if rec["controller"] not in spec.controllers or \
            rec.get("planner", spec.planner) not in spec.planners:  # only the spec's own code
        raise CampaignArgError("out", f"the record of run {index} names controller "
                               f"{rec['controller']!r}, which the campaign's spec does not "
                               f"run ({', '.join(spec.controllers)}); the record is not "
                               "trusted")
    task = Task(index=rec["index"], seed=rec["seed"], controller=rec["controller"],
                params=rec["params"])
    if "planner" in rec:  # a campaign's record names its planner; a rare-event run's is the spec's
        task["planner"] = rec["planner"]
    t0 = time.perf_counter()
    res = run_task(spec, task, video=video, video_fps=video_fps)
    return rec, res, record_of(task, res, time.perf_counter() - t0)
