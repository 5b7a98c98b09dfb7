"""Benchmark: campaign throughput (runs per second) on the local pool and on Ray, with 1 and 2
workers, beside a bare loop of ``track()`` calls in this process (the baseline).

Each configuration runs the same campaign (Apollo kit, MPC, ``apollo-kit-real``, kinematic and
MuJoCo) into a fresh folder; the bare loop runs the same tasks through ``run_task``. Rounds are
interleaved and the medians printed. Targets on a 2-core machine: 2 local workers >= 1.8x the
throughput of 1, 2 Ray workers >= 1.6x of 1 Ray worker, and 1 local worker within 10 % of the
bare loop. "bare x2 proc" (two bare loops in two processes at once) is the machine's own
ceiling for two workers. A campaign's rate is its runs over the time until its last record
arrived; "+out" also counts writing its summary, junit.xml and figures (about 0.3 s per
campaign, whatever its size).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # loopback: read at import

from baseline_tree import ROOT, checkout, run_in  # noqa: E402

from parksuite.sim.physics import gl  # noqa: E402

gl.configure()

import mujoco  # noqa: E402

from parksuite.experiments.campaign.driver import run_campaign, tasks_of  # noqa: E402
from parksuite.experiments.campaign.runner import (  # noqa: E402
    cached_plan,
    run_batch,
    run_task,
)
from parksuite.experiments.campaign.spec import spec_from_dict  # noqa: E402
from parksuite.experiments.executors import LocalExecutor, RayExecutor  # noqa: E402
from parksuite.models import get_scenario  # noqa: E402
from parksuite.sim.physics.mujoco_plant import MujocoPlant  # noqa: E402

ROUNDS = 5
RUNS = {"kinematic": 120, "mujoco": 80}
BASELINE_REV = "6263de2"  # main before the speed work (issue 26), timed beside this tree

# one process's bare loop over a spec's runs: runs per second after a warm-up run
_BARE_SCRIPT = r"""
import json, sys, time
from parksuite.sim.physics import gl
gl.configure()
from parksuite.experiments.campaign.driver import tasks_of
from parksuite.experiments.campaign.runner import run_task
from parksuite.experiments.campaign.spec import spec_from_dict
spec = spec_from_dict(json.loads(sys.argv[1]))
tasks = tasks_of(spec)
run_task(spec, tasks[0])
t0 = time.perf_counter()
for task in tasks[1:]:
    run_task(spec, task)
print(json.dumps((len(tasks) - 1) / (time.perf_counter() - t0)))
"""


def _spec(sim: str, n: int):
    return spec_from_dict({"name": f"bench-{sim}", "scenario": "apollo-kit",
                           "controllers": ["mpc"], "sim": sim, "errors": "apollo-kit-real",
                           "sampler": {"n": n}})


def _bare(spec) -> float:
    t0 = time.perf_counter()
    for task in tasks_of(spec):
        run_task(spec, task)
    return spec.runs / (time.perf_counter() - t0)


def _bare_pair(spec) -> float:
    """The machine's own ceiling: two bare loops in two processes at once."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    t0 = time.perf_counter()
    procs = [ctx.Process(target=_bare, args=(spec,)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    return 2 * spec.runs / (time.perf_counter() - t0)


def _campaign(spec, executor) -> tuple[float, float]:
    """(runs per second until the last record arrived, runs per second with the summary,
    junit.xml and figures written)."""
    last = [0.0]

    def stamp(_rec) -> None:
        last[0] = time.perf_counter()

    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        run_campaign(spec, out, executor=executor, on_record=stamp)
        t1 = time.perf_counter()
    return spec.runs / (last[0] - t0), spec.runs / (t1 - t0)


def _bare_in(tree: Path, spec_dict: dict) -> float:
    """Runs per second of the bare loop in a fresh process on the code of ``tree``."""
    run = run_in(tree, _BARE_SCRIPT, json.dumps(spec_dict))
    return json.loads(run.stdout.strip().splitlines()[-1])


def against_baseline(rev: str, rounds: int) -> None:
    """The bare loop (MuJoCo, 40 runs) on this tree and on ``rev`` checked out into a
    temporary worktree, each in its own fresh process, alternating round by round."""
    spec = {"name": "bench-mujoco", "scenario": "apollo-kit", "controllers": ["mpc"],
            "sim": "mujoco", "errors": "apollo-kit-real", "sampler": {"n": 40}}
    with checkout(rev, "bench_campaign") as tree:
        if tree is None:
            return
        new, old = [], []
        for _ in range(rounds):
            new.append(_bare_in(ROOT, spec))
            old.append(_bare_in(tree, spec))
    n, o = statistics.median(new), statistics.median(old)
    ratios = [a / b for a, b in zip(new, old, strict=True)]
    print(f"against {rev} (bare loop, MuJoCo, 40 runs, fresh processes, {rounds} alternating "
          f"rounds): {n:.2f} against {o:.2f} runs/s, {statistics.median(ratios):.2f}x "
          f"(per round {min(ratios):.2f}-{max(ratios):.2f}x; target >= 1.5x)")


BATCHES = (1, 4, 8, 16)  # cars per worker the batched rows try
EQUAL_SAMPLES = 100  # samples of the equality check (two controllers: 200 runs per sim)


def _physics_rtf(spec) -> float:
    """Simulated seconds per wall second of the kit's physics alone (no loop), one thread."""
    sc = get_scenario(spec.scenario)
    pr = cached_plan(sc, spec.seed)
    plant = MujocoPlant(sc, pr, (*pr.start, pr.start_yaw))
    n = round(10.0 / plant.m.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(plant.m, plant.d, nstep=n)
    return 10.0 / (time.perf_counter() - t0)


def _batch_loop_rtf(spec, batch: int) -> float:
    """Simulated seconds per wall second per car of ``batch`` cars in one process, one
    thread (the loop's own pace against physics alone)."""
    tasks = tasks_of(spec)
    t0 = time.perf_counter()
    recs = run_batch(spec.to_dict(), tasks, batch=batch)
    wall = time.perf_counter() - t0
    return sum(r["metrics"]["duration_s"] for r in recs) / wall


def _equal(sim: str) -> str:
    """K = 8 (two threads) against K = 1 over a 200-run campaign: the records' differences."""
    spec = spec_from_dict({
        "name": "bench-equal", "scenario": "apollo-kit", "controllers": ["mpc", "pp"],
        "sim": sim, "errors": "apollo-kit-real", "seed": 7,
        "sampler": {"kind": "random", "n": EQUAL_SAMPLES},
        "params": {"start.y_m": {"dist": "uniform", "low": -0.25, "high": 0.15}}})
    tasks = tasks_of(spec)
    one = run_batch(spec.to_dict(), tasks, batch=1)
    eight = run_batch(spec.to_dict(), tasks, batch=8, threads=2)
    timing = ("wall_s", "real_time_factor", "mpc_step_ms_median", "mpc_step_ms_p99")
    exact = worst = 0.0
    for a, b in zip(one, eight, strict=True):
        exact += sum(a[k] != b[k] for k in ("status", "reason", "verdict", "criteria"))
        for k, v in a["metrics"].items():
            w = b["metrics"][k]
            if k not in timing and v != w:
                worst = max(worst, abs(v - w) / max(abs(v), abs(w)))
    passed = sum(r["verdict"] == "pass" for r in one)
    return (f"{sim}: {len(tasks)} runs ({passed} pass), K = 8 against K = 1: {int(exact)} "
            f"verdicts, statuses, reasons or criteria differ; largest relative metric "
            f"difference {worst:.1e} (target: none, <= 1e-9)")


def batched(rounds: int) -> None:
    """The batched loop: MuJoCo campaign runs per second on two local workers at each K
    (interleaved rounds), the loop's pace per car against physics alone, and the equality of
    a 200-run campaign at K = 8 and K = 1."""
    spec = _spec("mujoco", RUNS["mujoco"])
    _bare(_spec("mujoco", 4))
    local = {k: LocalExecutor(2, batch=k).start() for k in BATCHES}
    rates: dict[int, list[float]] = {}
    for _ in range(rounds):
        for k, ex in local.items():
            rates.setdefault(k, []).append(_campaign(spec, ex)[0])
    for ex in local.values():
        ex.close()
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"batched loop, MuJoCo, {RUNS['mujoco']} runs per campaign, 2 local workers, median "
          f"of {rounds} interleaved rounds:")
    for k, v in med.items():
        print(f"  K = {k:2d}  {v:6.2f} runs/s  ({v / med[1]:.2f}x K = 1; target >= 1.6x)")
    phys = _physics_rtf(spec)
    for k in (1, 8):
        loop = statistics.median(_batch_loop_rtf(_spec("mujoco", 16), k) for _ in range(3))
        print(f"  one process, K = {k}: {loop:.1f} simulated s per s per car, "
              f"{loop / phys:.2f} of physics alone ({phys:.1f}; target >= 0.85)")
    for sim in ("kinematic", "mujoco"):
        print("  " + _equal(sim))
    sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_REV,
                    help="revision to time beside this tree (or none)")
    ap.add_argument("--only-baseline", action="store_true",
                    help="the comparison against the baseline alone")
    ap.add_argument("--only-batch", action="store_true",
                    help="the batched loop's rows alone")
    args = ap.parse_args()
    if args.only_batch:
        batched(ROUNDS)
        return
    if args.baseline != "none":
        against_baseline(args.baseline, ROUNDS)
    if args.only_baseline:
        return
    have_ray = True
    try:
        import ray  # noqa: F401
    except ImportError:
        have_ray = False
    cpus = os.cpu_count() or 1
    print(f"campaign throughput, Apollo kit, MPC, apollo-kit-real; {cpus} cores; median of "
          f"{ROUNDS} interleaved rounds (runs per second)")
    for sim, n in RUNS.items():
        spec = _spec(sim, n)
        _bare(_spec(sim, 4))  # warm-up: imports, the plan cache, MuJoCo's model cache
        rates: dict[str, list[float]] = {}
        local = {k: LocalExecutor(k).start() for k in (1, 2)}
        for _ in range(ROUNDS):
            rates.setdefault("bare loop", []).append(_bare(spec))
            rates.setdefault("bare x2 proc", []).append(_bare_pair(spec))
            for k, ex in local.items():
                runs, whole = _campaign(spec, ex)
                rates.setdefault(f"local x{k}", []).append(runs)
                rates.setdefault(f"local x{k} +out", []).append(whole)
        for ex in local.values():
            ex.close()
        if have_ray:
            for k in (1, 2):
                ex = RayExecutor(k)
                _campaign(_spec(sim, 4), ex)  # warm the Ray workers (imports)
                for _ in range(ROUNDS):
                    runs, whole = _campaign(spec, ex)
                    rates.setdefault(f"ray x{k}", []).append(runs)
                    rates.setdefault(f"ray x{k} +out", []).append(whole)
                ex.close()
        med = {k: statistics.median(v) for k, v in rates.items()}
        print(f"{sim} ({n} runs per campaign):")
        for k, v in med.items():
            print(f"  {k:14s} {v:8.2f} runs/s  ({v / med['bare loop']:.2f}x the bare loop)")
        print(f"  local 2 / 1 workers: {med['local x2'] / med['local x1']:.2f}x (target >= 1.8; "
              f"two bare loops side by side: {med['bare x2 proc'] / med['bare loop']:.2f}x)")
        print(f"  local 1 worker / bare loop: {med['local x1'] / med['bare loop']:.3f} "
              "(target >= 0.90)")
        if have_ray:
            print(f"  ray 2 / 1 workers: {med['ray x2'] / med['ray x1']:.2f}x (target >= 1.6)")
        sys.stdout.flush()
    batched(ROUNDS)


if __name__ == "__main__":
    main()
