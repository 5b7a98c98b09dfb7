"""The ``parksuite`` command line.

Exit codes: 0 success (a feasible plan, a run with status ok), 1 the tool ran and the result is
negative (no feasible path, a run that collided or timed out), 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from experiments.cli_args import (  # noqa: F401 - re-exported for the command modules
    EXIT_BAD_INPUT,
    EXIT_NEGATIVE,
    EXIT_OK,
    FIGURE_SUFFIXES,
    InputError,
    _budget,
    _check_executor,
    _controller_spec,
    _executor,
    _figure_path,
    _option,
    _out_dir,
    _pair,
    _Parser,
    _planner_spec,
    _seed,
)
from experiments.io import to_json
from models import Scenario, ScenarioError, load_scenario
from planner import PlannerError
from planner.planners import PLANNERS
from sim import gl
from sim.gl import RenderError


def _scenario(args: argparse.Namespace) -> Scenario:
    sc = load_scenario(args.scenario)
    if getattr(args, "start", None) is not None:
        sc = sc.with_start(args.start)
    if getattr(args, "start_yaw", None) is not None:
        sc = sc.with_start(sc.start, args.start_yaw)
    return sc


def _plan_for(args: argparse.Namespace, sc: Scenario):
    """The plan ``--planner`` asks for (the paper's honours ``--single``)."""
    from planner.planners import plan_with

    if args.planner == "paper":
        return plan_with(sc, seed=args.seed, approach=not args.single)
    if args.single:
        raise InputError("--single: applies to --planner paper only")
    return plan_with(sc, args.planner, seed=args.seed)


def cmd_plan(args: argparse.Namespace) -> int:
    from planner import scan_start_range

    _figure_path("--plot", args.plot)
    sc = _scenario(args)
    if args.scan_start and args.planner != "paper":
        raise InputError("--scan-start: scans the paper planner's start window; use "
                         "--planner paper")
    try:
        result = _plan_for(args, sc)
    except PlannerError as exc:  # no curve at all: a negative result, not bad input
        out = {"scenario": sc.name, "start": list(sc.start), "goal": list(sc.goal),
               "feasible": False, "reason": str(exc)}
        sys.stdout.write(to_json(out) + "\n" if args.json else f"no path: {exc}\n")
        return EXIT_NEGATIVE
    out = result.to_dict()
    if result.planner != "paper":
        if args.plot:
            from experiments.plots import plot_plan

            out["plot"] = str(plot_plan(result, args.plot))
        sys.stdout.write(to_json(out) + "\n" if args.json else _search_summary(out))
        return EXIT_OK if result.feasible else EXIT_NEGATIVE
    if not args.json:
        out.pop("sa_history")
    if args.scan_start:
        from planner.plan import scan_bounds

        try:
            out["start_x_range"] = scan_start_range(sc).to_dict()
        except PlannerError as exc:  # no feasible start: still one JSON object, exit 1
            out["start_x_range"] = {"feasible": False, "reason": str(exc),
                                    "scanned_x": list(scan_bounds(sc)), "start_y": sc.start[1]}
            if args.json:
                sys.stdout.write(to_json({**out, "feasible": False,
                                          "reason": f"start range: {exc}"}) + "\n")
            else:
                sys.stdout.write(_plan_summary(out))
            return EXIT_NEGATIVE
    if args.plot:
        from experiments.plots import plot_plan

        out["plot"] = str(plot_plan(result, args.plot))
    if args.json:
        sys.stdout.write(to_json(out) + "\n")
    else:
        sys.stdout.write(_plan_summary(out))
    return EXIT_OK if result.feasible else EXIT_NEGATIVE


def _plan_summary(d: dict) -> str:
    c = d["curves"]
    lines = [
        f"scenario {d['scenario']}: start ({d['start'][0]:.3f}, {d['start'][1]:.3f}) m -> "
        f"goal ({d['goal'][0]:.3f}, {d['goal'][1]:.3f}) m",
        "quintic  a0..a5 = " + ", ".join(f"{a:.6g}" for a in d["quintic"]),
        "sigmoid  b0..b3 = " + ", ".join(f"{b:.4f}" for b in d["sigmoid"]),
        f"w1 (SA) = {d['w1']:.4f}, J1 = {d['J1']:.6f} at iteration {d['sa_best_iteration']}; "
        f"exact minimiser w1 = {d['w1_exact']:.4f}, J1 = {d['J1_exact']:.6f}",
        "curvature |k| start / goal / max (1/m):",
    ]
    for name in ("quintic", "sigmoid", "hybrid"):
        s = c[name]
        lines.append(f"  {name:8s} {s['kappa_start']:.4f} / {s['kappa_goal']:.4f} / "
                     f"{s['kappa_max']:.4f}")
    lines.append(f"curvature limit {d['kappa_limit']:.4f} 1/m: "
                 f"{'ok' if d['curvature_ok'] else 'EXCEEDED'}")
    lines.append(f"min clearance {d['min_clearance_m']:.3f} m ({d['nearest_obstacle']}): "
                 f"{'collision free' if d['collision_free'] else 'COLLISION'}")
    lines.append(f"path length {d['path_length_m']:.3f} m; feasible: {d['feasible']}"
                 + (f" ({d['reason']})" if d["reason"] else ""))
    if "start_x_range" in d:
        r = d["start_x_range"]
        lines.append(f"feasible start x: {r['min']:.3f} m ({r['binds_min']}) to "
                     f"{r['max']:.3f} m ({r['binds_max']}) at y = {r['start_y']:.3f} m"
                     if "min" in r else f"feasible start x: none ({r['reason']})")
    if "plot" in d:
        lines.append(f"plot: {d['plot']}")
    return "\n".join(lines) + "\n"


def _search_summary(d: dict) -> str:
    se = d["search"]
    lines = [
        f"scenario {d['scenario']}: start ({d['start'][0]:.3f}, {d['start'][1]:.3f}) m, "
        f"{d['start_yaw']:+.3f} rad -> goal ({d['goal'][0]:.3f}, {d['goal'][1]:.3f}) m "
        f"(goal from {d['goal_source']})",
        f"planner {d['planner']}: {se['stop']} after {se['expansions']} expansions in "
        f"{se['time_s']:.2f} s",
    ]
    if d["segments"]:
        lines.append(f"{len(d['segments'])} segments, {d['gear_changes']} gear changes, "
                     f"path length {d['path_length_m']:.3f} m, max |kappa| "
                     f"{d['kappa_max']:.4f} of {d['kappa_limit']:.4f} 1/m, min clearance "
                     f"{d['min_clearance_m']:.3f} m ({d['nearest_obstacle']})")
        for k, (seg, how) in enumerate(zip(d["segments"], d["smoothing"], strict=True)):
            lines.append(f"  {k + 1:2d} {seg['direction']:8s} {seg['length_m']:6.3f} m  {how}")
    lines.append(f"feasible: {d['feasible']}" + (f" ({d['reason']})" if d["reason"] else ""))
    if "plot" in d:
        lines.append(f"plot: {d['plot']}")
    return "\n".join(lines) + "\n"


TRACK_KEYS = (
    "controller", "sim", "scenario", "status", "reason", "max_lateral_error_m",
    "mean_lateral_error_m", "final_lateral_error_m", "total_lateral_error_m", "max_steer_rad",
    "max_steer_error_rad", "mean_steer_error_rad", "final_steer_error_rad", "max_yaw_error_rad",
    "mean_yaw_error_rad", "final_yaw_rad", "final_position_error_m", "min_clearance_m", "J2",
    "J3", "duration_s", "Np", "Nc", "ld", "mpc_step_ms_median", "mpc_step_ms_p99")


def _errors(args: argparse.Namespace, sim: str):
    """The ``--errors`` profile; a file's MuJoCo-only keys on a kinematic run are bad input."""
    from sim.errors import is_builtin, load_profile

    profile = load_profile(getattr(args, "errors", None))
    if sim == "kinematic" and not is_builtin(args.errors) and profile.mujoco_only_keys():
        key = profile.mujoco_only_keys()[0]
        raise InputError(f"--errors: {key} applies only in MuJoCo; run with --sim mujoco or "
                         f"remove it from {args.errors}")
    return profile


def _check_controller_args(args: argparse.Namespace) -> None:
    """--option, --np and --ld against what the chosen controller takes."""
    from control.plugin import option_names, resolve_controller
    from sim.runner import options_for

    ref = resolve_controller(args.controller)
    try:
        options_for(ref, dict(args.option or []))
    except ValueError as exc:
        raise InputError(f"--option: {exc}") from None
    names = option_names(ref.cls)
    for flag, key, value in (("--np", "np_", args.np), ("--ld", "ld", args.ld)):
        if value is not None and names is not None and key not in names:
            raise InputError(f"{flag}: controller {ref.name} takes no {key}; leave {flag} out "
                             "or give its own options with --option KEY=VALUE")


def cmd_plugins(args: argparse.Namespace) -> int:
    """The controllers and planners a name selects: built-ins and installed entry points."""
    from control.plugin import available_controllers
    from planner.plugin import available_planners

    out = {"controllers": [{"name": n, "source": src} for n, src in available_controllers()],
           "planners": [{"name": n, "source": src} for n, src in available_planners(PLANNERS)],
           "by_path": "FILE.py:ATTR or module:ATTR (see the README, Plugins)"}
    if args.json:
        sys.stdout.write(to_json(out) + "\n")
        return EXIT_OK
    lines = []
    for kind in ("controllers", "planners"):
        lines.append(f"{kind}:")
        lines += [f"  {d['name']:<14} {d['source']}" for d in out[kind]]
    lines.append(f"any other: {out['by_path']}")
    sys.stdout.write("\n".join(lines) + "\n")
    return EXIT_OK


def cmd_track(args: argparse.Namespace) -> int:
    from sim import track

    sc = _scenario(args)
    errors = _errors(args, args.sim)
    if args.np is not None and not 2 <= args.np <= 200:
        raise InputError(f"--np: prediction horizon must be an integer in [2, 200], got {args.np}")
    if args.ld is not None and not (math.isfinite(args.ld) and -20 <= args.ld < 0):
        raise InputError(f"--ld: the preview distance must be negative, m, within 20 m (behind "
                         f"the car as it reverses, the paper's -0.5; a forward segment uses its "
                         f"magnitude ahead), got {args.ld}")
    _figure_path("--plot", args.plot)
    _check_controller_args(args)
    plant_options = {}
    if args.sim == "mujoco":
        if args.video and not args.video.endswith(".mp4"):
            raise InputError(f"--video: expected a FILE.mp4 path, got {args.video!r}")
        plant_options = {"video": args.video, "camera": args.camera, "seed": args.seed,
                         "progress": bool(args.video) and sys.stderr.isatty()
                         and not args.quiet}

    elif args.video:
        raise InputError("--video: needs --sim mujoco")
    plan_result = _plan_for(args, sc)
    if not plan_result.path_segments:
        out = plan_result.to_dict()
        sys.stdout.write(to_json(out) + "\n" if args.json else f"no path: {out['reason']}\n")
        return EXIT_NEGATIVE
    result = track(sc, args.controller, sim=args.sim, np_=args.np, ld=args.ld, seed=args.seed,
                   plan_result=plan_result, controller_options=dict(args.option or []),
                   step_budget_s=args.step_budget,
                   plant_options=plant_options, errors=errors,
                   compensate_latency=True if args.compensate_latency else None)
    out = result.to_dict()
    if args.video and not args.quiet and not sys.stderr.isatty():  # the terminal had a bar
        sys.stderr.write(f"parksuite: rendered {args.video} ({out.get('wall_s', 0):.1f} s)\n")
    if args.plot:
        from experiments.plots import plot_tracking

        out["plot"] = str(plot_tracking(result, sc, args.plot))
    if args.json:
        sys.stdout.write(to_json(out) + "\n")
    else:
        sys.stdout.write(_track_summary(out))
    return EXIT_OK if out["verdict"] == "pass" else EXIT_NEGATIVE


def criteria_table(criteria: list[dict]) -> list[str]:
    """The verdict's criteria as aligned text rows."""
    rows = [f"  {'criterion':16s} {'actual':>10s} {'limit':>15s} {'unit':6s} result"]
    for c in criteria:
        lim = c["limit"]
        lim_s = f"[{lim[0]:.3g}, {lim[1]:.3g}]" if isinstance(lim, list) else f"{lim:.4g}"
        res = ("pass" if c["pass"] else "FAIL") + ("" if c["required"] else " (not required)")
        rows.append(f"  {c['name']:16s} {c['actual']:10.4g} {lim_s:>15s} {c['unit']:6s} {res}")
    return rows


def _track_summary(d: dict) -> str:
    head = (f"{d['controller']} on {d['scenario']} ({d['sim']}, errors {d['errors']}): "
            f"{d['status']}" + (f" ({d['reason']})" if d.get("reason") else ""))
    lines = [head, f"verdict {d['verdict'].upper()} (margin {d['margin']:+.3f})"]
    lines += criteria_table(d["criteria"])
    for key, val in d.items():
        if key in ("controller", "sim", "scenario", "status", "reason", "verdict", "margin",
                   "criteria", "errors") or val is None:
            continue
        lines.append(f"  {key:30s} {val:.6g}" if isinstance(val, float) else
                     f"  {key:30s} {val}")
    return "\n".join(lines) + "\n"


def cmd_tune(args: argparse.Namespace) -> int:
    from experiments.tuning import table2, tune_ld, tune_np
    from planner import plan

    sc = _scenario(args)
    errors = _errors(args, "kinematic")
    from experiments.progress import Progress

    pr = plan(sc, seed=args.seed)
    with Progress(f"tune {args.parameter}", unit="simulation", quiet=args.quiet) as prog:
        res = (tune_np if args.parameter == "np" else tune_ld)(
            sc, seed=args.seed, plan_result=pr, errors=errors, on_run=prog.update)
    out = {"scenario": sc.name, **res.to_dict()}
    if args.parameter == "np":
        out["Nc"] = max(1, round(0.2 * res.best))
        if args.table2:
            out["table2"] = table2(sc, plan_result=pr)
    if args.json:
        sys.stdout.write(to_json(out) + "\n")
    else:
        sys.stdout.write(
            f"{out['parameter']} on {sc.name}: best {out['best']} (fitness {out['fitness']:.6g}, "
            f"iteration {out['best_iteration']}), {out['n_simulations']} distinct simulations "
            f"({out['failed_runs']} not ok), {out['n_evaluations']} evaluations\n")
        for row in out.get("table2", []):
            sys.stdout.write(f"  ({row['Np']}, {row['Nc']}): max {row['max_lateral_error_m']:.6f}"
                             f" m, total {row['total_lateral_error_m']:.6f} m\n")
    return EXIT_OK if math.isfinite(res.fitness) else EXIT_NEGATIVE


def cmd_view(args: argparse.Namespace) -> int:
    import os

    from models.mjcf import model_dir, write_model

    sc = _scenario(args)
    folder = model_dir(sc.name) if args.scenario in ("paper", "apollo-kit", "max-vehicle") \
        else Path(args.out or "results/model") / sc.name
    scene = write_model(sc, folder)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        sys.stderr.write(f"parksuite: no display (DISPLAY is unset); the scene is {scene}: open "
                         f"it on a machine with a screen with: python -m mujoco.viewer "
                         f"--mjcf={scene}\n")
        return EXIT_NEGATIVE
    import mujoco
    import mujoco.viewer

    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "start"))
    mujoco.viewer.launch(m, d)  # the car at the scenario's start (the scene's "start" key)
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from experiments.progress import Progress
    from experiments.stages import STAGES
    from experiments.validate import Validation

    if args.only is not None and args.skip is not None:
        raise InputError("--only, --skip: give one of them")
    stages = None
    try:
        if args.only is not None:
            from experiments.stages import select_stages

            stages = list(select_stages(n.strip() for n in args.only.split(",") if n.strip()))
        elif args.skip is not None:
            skip = [n.strip() for n in args.skip.split(",") if n.strip()]
            unknown = [n for n in skip if n not in STAGES]
            if unknown:
                raise ValueError(f"--skip: unknown stage {unknown[0]!r}; the stages are "
                                 f"{', '.join(STAGES)}")
            stages = [n for n in STAGES if n not in skip]
        _out_dir("--out", args.out)
        prog = Progress("validate", len(stages or STAGES), unit="stage", quiet=args.quiet)
        val = Validation(args.out, seed=args.seed, quick=args.quick, video=not args.no_video,
                         log=prog.message, stages=stages, on_stages_done=prog.update)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    with prog:
        val.run()
    sys.stdout.write(f"report: {Path(args.out) / 'report.html'}\n"
                     f"markdown: {Path(args.out) / 'report.md'}\n"
                     f"results: {Path(args.out) / 'results.json'}\n")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="parksuite", allow_abbrev=False,
                     description="Parallel-parking planning, tracking and physics validation.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--quiet", action="store_true", help="no progress on stderr")
        p.add_argument("--scenario", default="paper",
                       help="built-in name (paper, apollo-kit, max-vehicle) or FILE.toml")
        p.add_argument("--start", type=_pair, metavar="X,Y", help="start P1 override, m")
        p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
        p.add_argument("--json", action="store_true", help="one JSON object on stdout")
        p.add_argument("--start-yaw", type=float, metavar="RAD",
                       help="heading where the car stopped, rad (default 0: along the lane)")
        p.add_argument("--planner", type=_planner_spec, default="paper",
                       metavar="NAME|FILE.py:ATTR|module:ATTR",
                       help="paper (the paper's curve), search (Hybrid A*, smoothed), "
                       "search-raw, auto (paper where feasible, else search) or a planner "
                       "plugin (see parksuite plugins)")
        p.add_argument("--single", action="store_true",
                       help="the paper's single reverse curve only: no approach from a start "
                       "outside its feasible window")

    def errors_arg(p: argparse.ArgumentParser) -> None:
        p.add_argument("--errors", metavar="NAME|FILE.toml", default=None,
                       help="error profile: ideal (default), apollo-kit-real or a TOML file")

    p = sub.add_parser("plan", help="plan the hybrid parking path", allow_abbrev=False)
    common(p)
    p.add_argument("--plot", metavar="FILE.png", help="write path and curvature figure")
    p.add_argument("--scan-start", action="store_true",
                   help="also find the feasible start-x range (Figs. 10-11)")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("track", help="plan, then track the path in closed loop",
                       allow_abbrev=False)
    common(p)
    p.add_argument("--controller", type=_controller_spec, default="mpc",
                   metavar="NAME|FILE.py:ATTR|module:ATTR",
                   help="mpc (default), pp or a controller plugin (see parksuite plugins)")
    p.add_argument("--option", type=_option, action="append", metavar="KEY=VALUE",
                   help="an option for the controller's constructor (repeatable)")
    p.add_argument("--step-budget", type=_budget, metavar="S",
                   help="wall time a controller step may take, s (default: no limit)")
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default="kinematic")
    p.add_argument("--np", type=int, help="MPC prediction horizon Np (Nc = round(0.2 Np))")
    p.add_argument("--ld", type=float, help="pure-pursuit preview distance, m (default -0.5)")
    p.add_argument("--plot", metavar="FILE.png", help="write the tracking figure")
    p.add_argument("--video", metavar="FILE.mp4", help="render the MuJoCo run off-screen")
    p.add_argument("--camera", choices=("top", "chase"), default="top")
    errors_arg(p)
    p.add_argument("--compensate-latency", action="store_true",
                   help="predict the state over the actuation latency before solving")
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("validate", help="reproduce the paper's figures and tables, the Apollo "
                       "kit in MuJoCo and robustness sweeps; write a report", allow_abbrev=False)
    p.add_argument("--out", default="results", help="output folder (default results)")
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    p.add_argument("--quick", action="store_true", help="skip the SA tuning of Np and ld")
    p.add_argument("--no-video", action="store_true", help="do not render MP4s")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    from experiments.stages import STAGES

    p.add_argument("--only", metavar="STAGE[,STAGE]",
                   help="run only these stages, keeping the others' results in --out; "
                   "stages: " + ", ".join(STAGES))
    p.add_argument("--skip", metavar="STAGE[,STAGE]", help="run every stage but these")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("plugins", help="list the controllers and planners by name (built-in "
                       "and installed entry points)", allow_abbrev=False)
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser("view", help="open the scenario's MuJoCo scene in the viewer",
                       allow_abbrev=False)
    p.add_argument("--scenario", default="paper",
                   help="built-in name (paper, apollo-kit, max-vehicle) or FILE.toml")
    p.add_argument("--out", help="folder for the model of a TOML scenario")
    p.set_defaults(func=cmd_view, start=None)

    p = sub.add_parser("tune", help="tune Np or ld by simulated annealing", allow_abbrev=False)
    p.add_argument("parameter", choices=("np", "ld"))
    common(p)
    p.add_argument("--table2", action="store_true", help="also run the Table 2 sweep (np)")
    errors_arg(p)
    p.set_defaults(func=cmd_tune)

    def executor_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--executor", choices=("local", "ray"), default="local",
                       help="local process pool (default) or Ray")
        p.add_argument("--address", metavar="HOST:PORT",
                       help="join this Ray cluster (token from RAY_AUTH_TOKEN or "
                       "~/.ray/auth_token); default: a private local Ray on loopback")
        p.add_argument("--workers", type=int, help="worker processes (default: every core)")

    from experiments import cli_campaign, cli_matrix

    cli_campaign.add_parsers(sub, executor_args, errors_arg)
    cli_matrix.add_parser(sub, executor_args)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    gl.configure()  # MUJOCO_GL must be chosen before anything imports mujoco
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (InputError, ScenarioError, RenderError) as exc:
        sys.stderr.write(f"parksuite: error: {exc}\n")
        return EXIT_BAD_INPUT
    except PlannerError as exc:
        sys.stderr.write(f"parksuite: no path: {exc}\n")
        return EXIT_NEGATIVE
    except KeyboardInterrupt:
        sys.stderr.write("parksuite: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
