"""``parksuite validate``: the full validation run and its report."""

from __future__ import annotations

import argparse
from pathlib import Path

from parksuite.experiments.cli.common import EXIT_OK, InputError, add_quiet, add_seed, out_dir
from parksuite.experiments.progress import Progress
from parksuite.experiments.tpcap.command import case_files
from parksuite.experiments.validate.registry import STAGE_NAMES, select_stages
from parksuite.experiments.validate.run import Validation


def _selected(args: argparse.Namespace) -> list[str] | None:
    """The stages ``--only`` or ``--skip`` select (None: every stage)."""
    if args.only is not None and args.skip is not None:
        raise InputError("--only, --skip: give one of them")
    if args.only is not None:
        try:
            return list(select_stages(n.strip() for n in args.only.split(",") if n.strip()))
        except ValueError as exc:
            raise InputError(f"--only: {exc}") from None
    if args.skip is not None:
        skip = [n.strip() for n in args.skip.split(",") if n.strip()]
        unknown = [n for n in skip if n not in STAGE_NAMES]
        if unknown:
            raise InputError(f"--skip: unknown stage {unknown[0]!r}; the stages are "
                             f"{', '.join(STAGE_NAMES)}")
        return [n for n in STAGE_NAMES if n not in skip]
    return None


def cmd_validate(args: argparse.Namespace) -> int:
    stages = _selected(args)
    out_dir("--out", args.out)
    if args.tpcap is not None:  # a folder of readable cases, or a one-line error
        try:
            case_files([args.tpcap])
        except InputError as exc:
            raise InputError(f"--tpcap: {str(exc).removeprefix('CASE: ')}") from None
    prog = Progress("validate", len(stages or STAGE_NAMES), unit="stage", quiet=args.quiet)
    try:
        val = Validation(args.out, seed=args.seed, quick=args.quick, video=not args.no_video,
                         log=prog.message, stages=stages, on_stages_done=prog.update,
                         tpcap=args.tpcap)
    except ValueError as exc:  # the folder's results do not fit the selection
        raise InputError(f"--only/--skip: {exc}") from None
    with prog:
        val.run()
    args.stdout.write(f"report: {Path(args.out) / 'report.html'}\n"
                     f"markdown: {Path(args.out) / 'report.md'}\n"
                     f"results: {Path(args.out) / 'results.json'}\n")
    return EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser("validate", help="reproduce the paper's figures and tables, the Apollo "
                       "kit in MuJoCo and robustness sweeps; write a report", allow_abbrev=False)
    p.add_argument("--out", default="results", help="output folder (default results)")
    add_seed(p)
    p.add_argument("--quick", action="store_true",
                   help="a smoke test: smaller sweeps and campaigns, no SA tuning of Np and ld, "
                   "videos at 2 frames/s")
    p.add_argument("--no-video", action="store_true", help="do not render MP4s")
    add_quiet(p)
    p.add_argument("--only", metavar="STAGE[,STAGE]",
                   help="run only these stages, keeping the others' results in --out; "
                   "stages: " + ", ".join(STAGE_NAMES))
    p.add_argument("--skip", metavar="STAGE[,STAGE]", help="run every stage but these")
    p.add_argument("--tpcap", metavar="DIR", help="a folder of TPCAP case files (Case1.csv "
                   "...) for the tpcap stage (without it the stage records that none was given)")
    p.set_defaults(func=cmd_validate)
