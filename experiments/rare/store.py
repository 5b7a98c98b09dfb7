"""The folder of a rare-event estimate (``parksuite rare --out DIR``): the campaign's own files,
so that ``parksuite replay DIR --run K`` re-runs any run, and the estimate recomputable from
the records alone.

- ``spec.json``: the campaign spec; ``rare.json``: the estimator's settings (method,
  controller, runs per level, budget, root seed, target CoV). A folder holding another spec or
  other settings is refused (``--force`` starts it over).
- ``runs.jsonl``: one campaign record per run, appended as each batch arrives, with ``batch``
  (the call of the limit state), ``z`` (the standard normal point), and, once the estimate is
  done, ``stage`` (the subset level, cross-entropy or falsification iteration, Monte Carlo
  chunk) and ``weight`` (its share of the estimate: ``p = sum(weight)``; see
  :class:`parksuite.experiments.rare.estimate.Estimate`). The file is rewritten atomically
  then.
- ``estimate.json``: what the command prints (its ``--json``).

Resuming: the estimators draw their points from the root seed alone, so a rerun asks for the
same points in the same order; a stored record whose index, controller and point match is
reused instead of run again (:class:`parksuite.experiments.rare.sweep.RareSweep`), and the
estimate comes out the same as an uninterrupted run's.
"""

from __future__ import annotations

from pathlib import Path

from parksuite.experiments.campaign.driver import folder_lock
from parksuite.experiments.campaign.records import (
    RUNS_FILE,
    SPEC_FILE,
    Appender,
    FolderError,
    read_json,
    refuse_links,
    rewrite_records,
    scan_records,
    truncate_torn,
)
from parksuite.experiments.campaign.spec import CampaignSpec
from parksuite.experiments.io import write_json
from parksuite.experiments.rare.sweep import estimate, summary

SETTINGS_FILE, ESTIMATE_FILE = "rare.json", "estimate.json"


def prepare(out: Path, spec: CampaignSpec, settings: dict, *, force: bool = False
            ) -> tuple[dict[int, dict], list]:
    """``out`` ready for this estimate; the records already there, by index (empty when it
    starts afresh), and the lines of runs.jsonl dropped (each a ``BadLine``)."""
    refuse_links(out, (SPEC_FILE, RUNS_FILE, SETTINGS_FILE, ESTIMATE_FILE))
    spec_path, set_path, runs_path = out / SPEC_FILE, out / SETTINGS_FILE, out / RUNS_FILE
    why = None
    for path, want, what in ((spec_path, spec.to_dict(), "of another campaign spec"),
                             (set_path, settings, "made with other estimator settings")):
        if path.exists():
            if read_json(path) != want:
                why = why or f"holds an estimate {what}"
        elif runs_path.exists() and runs_path.stat().st_size:
            why = why or f"holds runs but no {path.name}"
    if why is not None:
        if not force:
            raise FolderError(f"{out} {why}", forceable=True)
        for f in (runs_path, out / ESTIMATE_FILE):
            f.unlink(missing_ok=True)
    write_json(spec_path, spec.to_dict())
    write_json(set_path, settings)
    torn = truncate_torn(runs_path)
    records, bad = scan_records(runs_path, controllers=spec.controllers)
    if bad:
        rewrite_records(runs_path, records)
    return {r["index"]: r for r in records if "z" in r}, bad + ([torn] if torn else [])


def finish(out: Path, records: list[dict], summary: dict) -> None:
    """The final records (with their stages and weights) and the estimate, atomically."""
    rewrite_records(out / RUNS_FILE, records)
    write_json(out / ESTIMATE_FILE, summary)


def estimate_in(out: Path, spec: CampaignSpec, controller: str, executor, settings: dict, *,
                force: bool = False, **kw) -> tuple:
    """:func:`parksuite.experiments.rare.sweep.estimate` into the folder ``out`` (holding
    its lock): what is there reused, each batch appended as it arrives, the records and the
    estimate written at the end. ``kw`` goes to ``estimate``; (estimate, sweep, summary), the
    summary's ``dropped`` naming each line of runs.jsonl a resume dropped."""
    if out.exists() and not out.is_dir():
        raise FolderError(f"{out} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        previous, dropped = prepare(out, spec, settings, force=force)
        appender = Appender(out / RUNS_FILE)
        try:
            est, sweep = estimate(spec, controller, executor, previous=previous,
                                  on_batch=lambda recs: [appender.write(r) for r in recs],
                                  **kw)
        finally:
            appender.close()
        res = {"spec": spec.name, "controller": controller, "settings": settings,
               **summary(est, sweep)}
        if dropped:
            res["dropped"] = [str(b) for b in dropped]
        finish(out, sweep.records, res)
    return est, sweep, res
