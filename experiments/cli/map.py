"""``parksuite map``: the feasible-start map over a grid of start poses."""

from __future__ import annotations

import argparse
import math

from parksuite.experiments.cli.common import (
    EXIT_NEGATIVE,
    EXIT_OK,
    InputError,
    add_executor,
    add_json,
    add_quiet,
    add_scenario,
    add_seed,
    add_sim,
    budget,
    check_executor,
    controller_spec,
    executor_from,
    out_dir,
)
from parksuite.experiments.cli.text import map_text
from parksuite.experiments.io import to_json
from parksuite.experiments.progress import Progress
from parksuite.experiments.startmap import MAX_MAP_CELLS, Axis, default_axes, start_map, write_map
from parksuite.models import load_scenario


def parse_axis(option: str, text: str) -> Axis:
    """``A:B:N`` (or a single value ``A``), with a one-line error naming ``option``."""
    parts = text.split(":")
    try:
        if len(parts) == 1:
            v = float(parts[0])
            axis = Axis(v, v, 1)
        elif len(parts) == 3:
            axis = Axis(float(parts[0]), float(parts[1]), int(parts[2]))
        else:
            raise ValueError
    except ValueError:
        raise InputError(f"{option}: expected A:B:N (N values from A to B) or one value, got "
                            f"{text!r}") from None
    if not (math.isfinite(axis.low) and math.isfinite(axis.high)):
        raise InputError(f"{option}: must be finite, got {text!r}")
    if axis.n < 1 or axis.n > 500:
        raise InputError(f"{option}: N must be in [1, 500], got {axis.n}")
    if axis.low > axis.high:
        raise InputError(f"{option}: A = {axis.low} is above B = {axis.high}; swap them")
    return axis


def cmd_map(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    dx, dy = default_axes(sc)
    xs = parse_axis("--x", args.x) if args.x else dx
    ys = parse_axis("--y", args.y) if args.y else dy
    yaws = parse_axis("--yaw", args.yaw) if args.yaw else None
    n_cells = xs.n * ys.n * (yaws.n if yaws else 1)
    if n_cells > MAX_MAP_CELLS:
        raise InputError(f"--x, --y, --yaw: {n_cells:,} cells is over the limit of "
                         f"{MAX_MAP_CELLS:,}; use fewer values per axis")
    check_executor(args)
    executor = executor_from(args)  # an unreachable cluster: before any folder
    try:
        out_dir("--out", args.out)
        with Progress("map", n_cells, unit="cell", quiet=args.quiet) as prog:
            result = start_map(args.scenario, xs, ys, yaws, track=args.track,
                               controller=args.controller, sim=args.sim, seed=args.seed,
                                   step_budget_s=args.step_budget,
                               executor=executor, on_cells=prog.update)
    finally:
        executor.close()
    paths = write_map(result, args.out)
    if args.json:
        args.stdout.write(to_json(result) + "\n")
    else:
        args.stdout.write(map_text(result) + "".join(f"{k}: {v}\n" for k, v in paths.items()))
    return EXIT_OK if result["counts"]["feasible"] else EXIT_NEGATIVE


def add_parser(sub) -> None:
    p = sub.add_parser("map", help="feasible-start map over a grid of start poses",
                       allow_abbrev=False)
    add_quiet(p)
    add_scenario(p)
    p.add_argument("--x", metavar="A:B:N", help="start x values, m")
    p.add_argument("--y", metavar="A:B:N", help="start y values, m")
    p.add_argument("--yaw", metavar="A:B:N", help="start yaw offsets, rad (tracked runs only)")
    p.add_argument("--track", action="store_true",
                   help="also run and judge the closed loop from each feasible start")
    p.add_argument("--controller", type=controller_spec, default="mpc",
                   metavar="NAME|FILE.py:ATTR|module:ATTR")
    add_sim(p)
    p.add_argument("--step-budget", type=budget, metavar="S",
                   help="wall time a controller step may take, s (tracked runs)")
    add_seed(p)
    add_executor(p)
    p.add_argument("--out", default="startmap", help="output folder (default startmap)")
    add_json(p, "the map as JSON on stdout")
    p.set_defaults(func=cmd_map)
