"""``parksuite sweep``, ``replay`` and ``map``: Monte Carlo campaigns, the replay of one of
their runs, and the feasible-start map, from the command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.cli_args import (
    EXIT_NEGATIVE,
    EXIT_OK,
    InputError,
    _check_executor,
    _controller_spec,
    _executor,
    _out_dir,
    _planner_spec,
    _seed,
)
from experiments.cli_matrix import _specs
from experiments.io import to_json
from models import load_scenario
from planner.planners import PLANNERS


def _sweep_spec(args: argparse.Namespace):
    """The spec file (if any) with the command line's shortcuts laid over it."""
    import tomllib

    from experiments.spec import spec_from_dict

    data: dict = {}
    source = "<command line>"
    if args.spec:
        spec_path = Path(args.spec)
        if spec_path.suffix != ".toml" or not spec_path.is_file():
            raise InputError(f"--spec: expected an existing FILE.toml, got {args.spec!r}")
        try:
            data = tomllib.loads(spec_path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"--spec: {args.spec} is not valid TOML ({exc})") from None
        source = str(spec_path)
    for key in ("scenario", "sim", "errors"):
        if getattr(args, key) is not None:
            data[key] = getattr(args, key)
    if args.controller is not None:
        data["controllers"] = (["mpc", "pp"] if args.controller == "both"
                               else list(_specs("--controller", args.controller,
                                                _controller_spec)))
    if args.planner is not None:
        planners = _specs("--planner", args.planner, _planner_spec)
        if len(planners) > 1:
            raise InputError(f"--planner: a campaign runs one planner, got {args.planner!r}")
        data["planner"] = planners[0]
    if args.seed is not None:
        if args.seed < 0:
            raise InputError(f"--seed: must be >= 0, got {args.seed}")
        data["seed"] = args.seed
    if args.n is not None:
        if args.n < 1:
            raise InputError(f"--n: must be >= 1, got {args.n}")
        data.setdefault("sampler", {})
        if not isinstance(data["sampler"], dict):
            raise InputError("--spec: sampler must be a table [sampler]")
        data["sampler"]["n"] = args.n
    return spec_from_dict(data, source=source)


def cmd_sweep(args: argparse.Namespace) -> int:
    from experiments.campaign import run_campaign
    from experiments.summary import summary_text

    spec = _sweep_spec(args)
    if args.videos < 0:
        raise InputError(f"--videos: must be >= 0, got {args.videos}")
    if args.videos and spec.sim != "mujoco":
        raise InputError("--videos: the worst runs are rendered in MuJoCo; use sim = mujoco")
    _check_executor(args)
    out = _out_dir("--out", args.out)
    executor = _executor(args)
    try:
        from experiments.progress import Progress

        with Progress("campaign", spec.runs * len(spec.controllers), quiet=args.quiet) as prog:
            res = run_campaign(spec, out, executor=executor, force=args.force,
                               on_record=lambda rec: prog.update(), videos=args.videos)
    finally:
        executor.close()
    if args.json:
        sys.stdout.write(to_json(res.summary) + "\n")
    else:
        sys.stdout.write(summary_text(res.summary)
                         + f"records: {out / 'runs.jsonl'}\nsummary: {out / 'summary.json'}\n"
                         f"junit: {out / 'junit.xml'}\n")
    failed = any(d["passed"] < d["runs"] for d in res.summary["controllers"].values())
    return EXIT_NEGATIVE if failed or res.stopped else EXIT_OK


def cmd_replay(args: argparse.Namespace) -> int:
    from experiments.campaign import compare_records, replay
    from experiments.cli import _track_summary

    if args.run < 0:
        raise InputError(f"--run: a run index is >= 0, got {args.run}")
    if args.video and not args.video.endswith(".mp4"):
        raise InputError(f"--video: expected a FILE.mp4 path, got {args.video!r}")
    stored, res, new = replay(args.dir, args.run, args.controller, video=args.video)
    diff = compare_records(stored, new)
    if args.json:
        sys.stdout.write(to_json(res.to_dict()) + "\n")
    else:
        sys.stdout.write(_track_summary(res.to_dict()))
        sys.stdout.write(f"replay of run {args.run} ({stored['controller']}): "
                         + ("same as the record\n" if not diff else
                            f"DIFFERS from the record in {', '.join(diff)}\n"))
    return EXIT_OK if not diff else EXIT_NEGATIVE


def cmd_map(args: argparse.Namespace) -> int:
    from experiments.startmap import default_axes, map_text, parse_axis, start_map, write_map

    sc = load_scenario(args.scenario)
    dx, dy = default_axes(sc)
    xs = parse_axis("--x", args.x) if args.x else dx
    ys = parse_axis("--y", args.y) if args.y else dy
    yaws = parse_axis("--yaw", args.yaw) if args.yaw else None
    _check_executor(args)
    _out_dir("--out", args.out)
    executor = _executor(args)
    try:
        from experiments.progress import Progress

        n_cells = xs.n * ys.n * (yaws.n if yaws else 1)
        with Progress("map", n_cells, unit="cell", quiet=args.quiet) as prog:
            result = start_map(args.scenario, xs, ys, yaws, track=args.track,
                               controller=args.controller, sim=args.sim, seed=args.seed,
                               executor=executor, on_cells=prog.update)
    finally:
        executor.close()
    paths = write_map(result, args.out)
    if args.json:
        sys.stdout.write(to_json(result) + "\n")
    else:
        sys.stdout.write(map_text(result) + "".join(f"{k}: {v}\n" for k, v in paths.items()))
    return EXIT_OK if result["counts"]["feasible"] else EXIT_NEGATIVE


def add_parsers(sub, executor_args, errors_arg) -> None:
    """The three commands' parsers (the shared option groups come from the main parser)."""
    p = sub.add_parser("sweep", help="Monte Carlo campaign: sampled runs, success rates with "
                       "intervals, counterexamples, junit.xml", allow_abbrev=False)
    p.add_argument("--spec", metavar="FILE.toml", help="campaign spec (see README)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--n", type=int, help="parameter samples (runs per controller)")
    p.add_argument("--seed", type=_seed, help="root seed S (run i's seed derives from S, i)")
    executor_args(p)
    p.add_argument("--out", default="campaign", help="campaign folder (default campaign)")
    p.add_argument("--json", action="store_true", help="the summary as JSON on stdout")
    p.add_argument("--videos", type=int, default=0, metavar="K",
                   help="render the K worst runs as MP4 (MuJoCo)")
    p.add_argument("--force", action="store_true",
                   help="start over in a folder that holds another campaign")
    p.add_argument("--scenario", help="built-in name or FILE.toml (overrides the spec)")
    p.add_argument("--controller", metavar="C[,C]",
                   help="mpc, pp, both, or controller plugins (FILE.py:ATTR), comma-separated "
                   "(overrides the spec)")
    p.add_argument("--sim", choices=("kinematic", "mujoco"))
    p.add_argument("--planner", metavar="NAME|FILE.py:ATTR",
                   help=f"planner, of {', '.join(PLANNERS)} or a plugin (overrides the spec)")
    errors_arg(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("replay", help="re-run one run of a campaign from its record",
                       allow_abbrev=False)
    p.add_argument("dir", metavar="DIR", help="the campaign folder")
    p.add_argument("--run", type=int, required=True, metavar="I", help="run index")
    p.add_argument("--controller", type=_controller_spec, metavar="NAME|FILE.py:ATTR",
                   help="which controller's run (needed when the campaign ran several)")
    p.add_argument("--video", metavar="FILE.mp4", help="render the run (MuJoCo)")
    p.add_argument("--json", action="store_true", help="the run JSON (as track --json)")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("map", help="feasible-start map over a grid of start poses",
                       allow_abbrev=False)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--scenario", default="paper",
                   help="built-in name (paper, apollo-kit, max-vehicle) or FILE.toml")
    p.add_argument("--x", metavar="A:B:N", help="start x values, m")
    p.add_argument("--y", metavar="A:B:N", help="start y values, m")
    p.add_argument("--yaw", metavar="A:B:N", help="start yaw offsets, rad (tracked runs only)")
    p.add_argument("--track", action="store_true",
                   help="also run and judge the closed loop from each feasible start")
    p.add_argument("--controller", type=_controller_spec, default="mpc",
                   metavar="NAME|FILE.py:ATTR|module:ATTR")
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default="kinematic")
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    executor_args(p)
    p.add_argument("--out", default="startmap", help="output folder (default startmap)")
    p.add_argument("--json", action="store_true", help="the map as JSON on stdout")
    p.set_defaults(func=cmd_map)
