"""``parksuite rare``: a campaign spec's failure probability by plain Monte Carlo, subset
simulation or cross-entropy importance sampling, or its worst cases by falsification
(:mod:`parksuite.experiments.rare.sweep`); with ``--out`` a folder that ``replay`` reads
and an interrupted estimate resumes from (:mod:`parksuite.experiments.rare.store`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from parksuite.experiments.campaign.records import RUNS_FILE, FolderError
from parksuite.experiments.campaign.spec import MAX_RUNS, spec_from_dict
from parksuite.experiments.cli.common import (
    EXIT_NEGATIVE,
    EXIT_OK,
    InputError,
    add_executor,
    add_json,
    add_seed,
    check_executor,
    controller_spec,
    executor_from,
)
from parksuite.experiments.io import to_json
from parksuite.experiments.rare import store as rare_store
from parksuite.experiments.rare.estimate import BudgetSpent
from parksuite.experiments.rare.sweep import AUTO, METHODS, estimate, summary
from parksuite.models.toml_file import read_toml


def _check(args: argparse.Namespace) -> None:
    """The budget and the options, against the method, before any run (InputError); ``auto``
    becomes the method it stands for."""
    args.method = AUTO if args.method == "auto" else args.method
    least = 4 if args.method == "falsify" else 10  # a CMA-ES population; a level's runs
    for flag, value, low in (("--budget", args.budget, 1), ("--level-size", args.level_size,
                                                            least)):
        if value < low:
            raise InputError(f"{flag}: must be >= {low}, got {value}")
    if args.budget > MAX_RUNS:
        raise InputError(f"--budget: at most {MAX_RUNS:,} runs (a campaign's limit), got "
                         f"{args.budget:.6g}")
    if args.target_cov is not None and args.method != "mc":
        raise InputError(f"--target-cov: only Monte Carlo (--method mc) stops on a CoV; "
                         f"{args.method} would ignore it, so leave it out")
    if args.target_cov is not None and not args.target_cov > 0:
        raise InputError(f"--target-cov: must be > 0, got {args.target_cov}")
    if args.method in ("subset", "ce") and args.budget < args.level_size:
        raise InputError(f"--budget: {args.budget} runs is less than one "
                         f"{'level' if args.method == 'subset' else 'iteration'} "
                         f"(--level-size {args.level_size}); give at least that many")
    if args.method == "falsify" and args.budget < args.level_size:
        raise InputError(f"--budget: {args.budget} runs is less than one CMA-ES generation "
                         f"(--level-size {args.level_size}); give at least that many")
    if args.method == "subset" and args.level_size % 10:
        raise InputError(f"--level-size: subset simulation needs a multiple of 10 (1 / p0), "
                         f"got {args.level_size}")


def cmd_rare(args: argparse.Namespace) -> int:
    path = Path(args.spec)
    if path.suffix != ".toml" or not path.is_file():
        raise InputError(f"--spec: expected an existing FILE.toml, got {args.spec!r}")
    spec = spec_from_dict(read_toml(args.spec, "--spec"), source=str(path))
    _check(args)
    controller = args.controller or spec.controllers[0]
    check_executor(args)
    settings = {"method": args.method, "controller": controller, "level_size": args.level_size,
                "budget": args.budget, "seed": spec.seed if args.seed is None else args.seed,
                "target_cov": args.target_cov}
    out = None if args.out is None else Path(args.out)
    if out is not None:
        if out.is_symlink() or (out.exists() and not out.is_dir()):
            raise InputError(f"--out: {out} is a file or a link; give a folder")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"--out: cannot create {out} ({exc.strerror}); give a folder "
                             "that can be written") from None
    executor = executor_from(args)
    kw = {"method": args.method, "level_size": args.level_size, "budget": args.budget,
          "seed": args.seed, "target_cov": args.target_cov}
    try:
        if out is None:
            est, sweep = estimate(spec, controller, executor, **kw)
            out_d = {"spec": spec.name, "controller": controller, "settings": settings,
                     **summary(est, sweep)}
        else:
            est, sweep, out_d = rare_store.estimate_in(out, spec, controller, executor,
                                                       settings, force=args.force, **kw)
    except BudgetSpent as exc:  # the runs made are in --out; no estimate within the budget
        raise InputError(f"--budget: {exc}") from None
    except FolderError as exc:
        hint = "; give another --out, or --force to start it over" if exc.forceable else ""
        raise InputError(f"--out: {exc.problem}{hint}") from None
    except ValueError as exc:
        raise InputError(f"--spec: {exc}") from None
    finally:
        executor.close()
    for line in out_d.get("dropped", ()):  # what a resume could not use, said once each
        sys.stderr.write(f"parksuite: {out / RUNS_FILE} {line}\n")
    if args.json:
        args.stdout.write(to_json(out_d) + "\n")
    elif out_d["method"] == "falsify":
        args.stdout.write(f"{spec.name}, {controller}, falsify: {out_d['runs']} runs in "
                          f"{out_d['generations']} generations ({out_d['stop']}), "
                          f"{out_d['failures']} failing\n")
        for w in out_d["worst"][:5]:
            args.stdout.write(f"  run {w['index']}: margin {w['tracking_margin']:.4g} "
                              f"({w['status']}, {w['verdict']}); " + ", ".join(
                                  f"{k} = {v:.4g}" for k, v in w["params"].items()) + "\n")
    else:
        lo, hi = out_d["ci95"]
        told = (f"p < {hi:.3g} (95 %, no run failed)" if est.p == 0 else
                f"p = {est.p:.3g} (CoV {est.cov:.2f}, 95 % {lo:.3g}-{hi:.3g})")
        args.stdout.write(f"{spec.name}, {controller}, {est.method}: {told} from {est.runs} "
                          f"runs, {out_d['failures']} failures\n")
        for reason in est.diagnostics.unreliable:
            args.stdout.write(f"UNRELIABLE: {reason}\n")
        for note in est.diagnostics.notes:
            args.stdout.write(f"note: {note}\n")
        mpp = out_d.get("most_probable_failure")
        if mpp:
            drivers = sorted(mpp["importance"].items(), key=lambda kv: -kv[1])
            args.stdout.write("most probable failure: " + ", ".join(
                f"{k} = {mpp['params'][k]:.4g}" for k, _ in drivers) + "; importance "
                + ", ".join(f"{k} {v:.2f}" for k, v in drivers) + "\n")
    if out is not None and not args.json:  # stdout is the JSON alone under --json
        args.stdout.write(f"rare: {out} (replay a run: parksuite replay {out} --run K)\n")
    failing = out_d["failures"] if out_d["method"] == "falsify" else est.p
    return EXIT_NEGATIVE if failing else EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser("rare", help="a spec's failure probability (Monte Carlo, subset "
                       "simulation, cross-entropy) or its worst cases (falsify)",
                       allow_abbrev=False)
    p.add_argument("--spec", required=True, metavar="FILE.toml",
                   help="campaign spec: its params' distributions are the probability model")
    p.add_argument("--method", choices=METHODS, default="auto",
                   help=f"auto (the default) runs {AUTO} simulation: on the flat-with-jump "
                   "margins of parking runs its interval holds or it flags itself; ce only for "
                   "smooth margins with one failure mode (docs/campaigns.md)")
    p.add_argument("--budget", type=int, default=5000, metavar="RUNS",
                   help="Monte Carlo's runs, subset simulation's or falsification's most "
                   "(default 5000)")
    p.add_argument("--level-size", type=int, default=500, metavar="N",
                   help="runs per subset level, cross-entropy iteration or CMA-ES "
                   "generation (default 500)")
    p.add_argument("--target-cov", type=float, metavar="C",
                   help="Monte Carlo: stop once the CoV is at most C (checked per chunk of "
                   "--level-size runs)")
    p.add_argument("--controller", type=controller_spec,
                   help="the controller (default: the spec's first)")
    p.add_argument("--out", metavar="DIR",
                   help="write spec.json, rare.json, runs.jsonl (every run, with its stage "
                   "and weight) and estimate.json here; an interrupted estimate resumes")
    p.add_argument("--force", action="store_true",
                   help="start --out over if it holds another estimate")
    add_seed(p, None, "root seed (default the spec's)")
    add_executor(p)
    add_json(p)
    p.set_defaults(func=cmd_rare)
