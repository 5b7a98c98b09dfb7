"""``parksuite matrix``: the parking test matrix from the command line."""

from __future__ import annotations

import argparse

from parksuite.experiments.cli.common import (
    EXIT_NEGATIVE,
    EXIT_OK,
    add_executor,
    check_executor,
    choice_list,
    controller_spec,
    executor_from,
    out_dir,
    planner_spec,
    seed,
    spec_list,
)
from parksuite.experiments.cli.text import matrix_text
from parksuite.experiments.io import to_json
from parksuite.experiments.matrix import (
    GAPS_PAPER_M,
    KERBS,
    MatrixSpec,
    cells_of,
    d_values,
    run_matrix,
    write_matrix,
)
from parksuite.experiments.progress import Progress
from parksuite.models import load_scenario
from parksuite.models.paper_numbers import PAPER_CAR_LENGTH_M
from parksuite.planner.planners import PLANNERS


def add_parser(sub) -> None:
    p = sub.add_parser("matrix", help="the parking test matrix: slot length L + d, depth, start "
                       "gap and side, per car, planner and controller", allow_abbrev=False)
    p.add_argument("--vehicle", action="append", metavar="NAME|FILE.toml",
                   help="car and base scenario (repeatable; default paper)")
    p.add_argument("--planner", default="paper,search", metavar="P[,P]",
                   help=f"planners, of {', '.join(PLANNERS)} (default paper,search)")
    p.add_argument("--controller", default="mpc", metavar="C[,C]",
                   help="mpc (default), pp, both, or controller plugins (FILE.py:ATTR), "
                   "comma-separated")
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default="kinematic")
    p.add_argument("--d", metavar="D[,D]",
                   help="slot-length labels (default all: "
                   + ", ".join(str(d) for d, _ in d_values(PAPER_CAR_LENGTH_M)) + ")")
    p.add_argument("--depth", choices=("iso", "own", "both"), default="both",
                   help="slot depth: ISO 16787's W + 0.2 m, the scenario's own, or both")
    p.add_argument("--gap", default="all", metavar="G[,G]",
                   help="start gaps to the parked row, m, of " + ", ".join(
                       f"{g:g}" for g in GAPS_PAPER_M) + " (scaled for a car under 4 m; "
                   "default all)")
    p.add_argument("--side", choices=("right", "left", "both"), default="both")
    p.add_argument("--kerb", choices=(*KERBS, "both"), default="own",
                   help="the scenario's own kerb, with or without one, or both (ISO 16787 "
                   "tests both)")
    p.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    p.add_argument("--out", default="matrix", help="output folder (default matrix)")
    p.add_argument("--json", action="store_true",
                   help="{cells, smallest_passing_d_m} as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_executor(p)
    p.set_defaults(func=cmd_matrix)


def spec_of(args: argparse.Namespace) -> MatrixSpec:
    vehicles = tuple(args.vehicle or ["paper"])
    for v in vehicles:
        load_scenario(v)  # a bad name or file: its one-line error
    labels = tuple(str(d) for d, _ in d_values(PAPER_CAR_LENGTH_M))
    gaps = ("all",) if args.gap == "all" else choice_list(
        "--gap", args.gap, tuple(f"{g:g}" for g in GAPS_PAPER_M))
    return MatrixSpec(
        vehicles=vehicles, planners=spec_list("--planner", args.planner, planner_spec),
        controllers=(("mpc", "pp") if args.controller == "both"
                     else spec_list("--controller", args.controller, controller_spec)),
        sim=args.sim,
        depths=("iso", "own") if args.depth == "both" else (args.depth,),
        gaps=tuple(range(len(GAPS_PAPER_M))) if gaps == ("all",) else tuple(
            [f"{g:g}" for g in GAPS_PAPER_M].index(g) for g in gaps),
        sides=("right", "left") if args.side == "both" else (args.side,),
        d_labels=() if args.d is None else choice_list("--d", args.d, labels),
        kerbs=("with", "without") if args.kerb == "both" else (args.kerb,),
        seed=args.seed)


def cmd_matrix(args: argparse.Namespace) -> int:
    spec = spec_of(args)
    check_executor(args)
    executor = executor_from(args)  # an unreachable cluster: before any folder
    try:
        out = out_dir("--out", args.out)
        cells = cells_of(spec)
        with Progress("matrix", len(cells), unit="cell", quiet=args.quiet) as prog:
            result = run_matrix(cells, executor=executor, on_cell=lambda rec: prog.update())
    finally:
        executor.close()
    path = write_matrix(result, out)
    if args.json:
        args.stdout.write(to_json(result) + "\n")
    else:
        args.stdout.write(matrix_text(result) + f"matrix: {path}\n")
    return EXIT_OK if all(c["passed"] for c in result["cells"]) else EXIT_NEGATIVE
