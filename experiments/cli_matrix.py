"""``parksuite matrix``: the parking test matrix (:mod:`experiments.matrix`) from the command
line."""

from __future__ import annotations

import argparse
import sys

from experiments.cli_args import _controller_spec, _planner_spec
from experiments.io import to_json
from experiments.matrix import GAPS_PAPER_M, KERBS, MatrixSpec, cells_of, d_values
from planner.planners import PLANNERS


def add_parser(sub, executor_args) -> None:
    from experiments.cli_args import _seed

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
                   + ", ".join(str(d) for d, _ in d_values(4.3)) + ")")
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
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    p.add_argument("--out", default="matrix", help="output folder (default matrix)")
    p.add_argument("--json", action="store_true",
                   help="{cells, smallest_passing_d_m} as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    executor_args(p)
    p.set_defaults(func=cmd_matrix)


def _canon(token: str) -> str:
    """A number as the axis labels write it (1.0 -> 1); anything else unchanged."""
    try:
        return f"{float(token):g}"
    except ValueError:
        return token


def _specs(option: str, text: str, check) -> tuple[str, ...]:
    """A comma-separated list of plugin specs, each checked (``check``: an argparse type)."""
    import argparse

    from experiments.cli_args import InputError

    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"{option}: expected a comma-separated list, got {text!r}")
    out = []
    for t in items:
        try:
            out.append(check(t))
        except argparse.ArgumentTypeError as exc:
            raise InputError(f"{option}: {exc}") from None
    if len(set(out)) != len(out):
        raise InputError(f"{option}: {text!r} names a value twice")
    return tuple(out)


def _list(option: str, text: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    from experiments.cli_args import InputError

    items = tuple(_canon(t.strip()) if option != "--planner" else t.strip()
                  for t in text.split(",") if t.strip())
    bad = [t for t in items if t not in allowed]
    if not items or bad:
        raise InputError(f"{option}: expected a comma-separated list of {', '.join(allowed)}, "
                         f"got {text!r}")
    if len(set(items)) != len(items):
        raise InputError(f"{option}: {text!r} names a value twice")
    return items


def spec_of(args: argparse.Namespace) -> MatrixSpec:
    from models import load_scenario

    vehicles = tuple(args.vehicle or ["paper"])
    for v in vehicles:
        load_scenario(v)  # a bad name or file: its one-line error
    labels = tuple(str(d) for d, _ in d_values(4.3))
    gaps = ("all",) if args.gap == "all" else _list(
        "--gap", args.gap, tuple(f"{g:g}" for g in GAPS_PAPER_M))
    return MatrixSpec(
        vehicles=vehicles, planners=_specs("--planner", args.planner, _planner_spec),
        controllers=(("mpc", "pp") if args.controller == "both"
                     else _specs("--controller", args.controller, _controller_spec)),
        sim=args.sim,
        depths=("iso", "own") if args.depth == "both" else (args.depth,),
        gaps=tuple(range(len(GAPS_PAPER_M))) if gaps == ("all",) else tuple(
            [f"{g:g}" for g in GAPS_PAPER_M].index(g) for g in gaps),
        sides=("right", "left") if args.side == "both" else (args.side,),
        d_labels=() if args.d is None else _list("--d", args.d, labels),
        kerbs=("with", "without") if args.kerb == "both" else (args.kerb,),
        seed=args.seed)


def cmd_matrix(args: argparse.Namespace) -> int:
    from experiments.cli_args import EXIT_NEGATIVE, EXIT_OK, _check_executor, _executor, _out_dir
    from experiments.matrix import matrix_text, run_matrix, write_matrix

    spec = spec_of(args)
    _check_executor(args)
    out = _out_dir("--out", args.out)
    from experiments.progress import Progress

    cells = cells_of(spec)
    executor = _executor(args)
    try:
        with Progress("matrix", len(cells), unit="cell", quiet=args.quiet) as prog:
            result = run_matrix(cells, executor=executor, on_cell=lambda rec: prog.update())
    finally:
        executor.close()
    path = write_matrix(result, out)
    if args.json:
        sys.stdout.write(to_json(result) + "\n")
    else:
        sys.stdout.write(matrix_text(result) + f"matrix: {path}\n")
    return EXIT_OK if all(c["passed"] for c in result["cells"]) else EXIT_NEGATIVE
