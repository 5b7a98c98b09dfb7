"""What every ``parksuite`` command shares: exit codes, the one-line input error and the parser
that raises it, the argument types and checks, and the options several commands take (defined
once here: ``--json``, ``--quiet``, ``--seed``, ``--sim``, ``--scenario``, ``--errors`` and the
executor options)."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

from parksuite.control.plugin import resolve_controller
from parksuite.experiments.executors import Executor, make_executor
from parksuite.models import Scenario, builtin_names, load_scenario
from parksuite.planner import PlannerError
from parksuite.planner.planners import BUILTIN_PLANNERS, plan_with
from parksuite.planner.plugin import resolve_planner
from parksuite.planner.plugin_loader import PluginSpecError, absolute_spec
from parksuite.sim.batch import BATCH_CARS
from parksuite.sim.errors.profiles import ErrorProfile, is_builtin, load_profile

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")
SIMS = ("kinematic", "mujoco")


class InputError(Exception):
    """Bad command-line input; the message is one line naming the option and the fix."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one-line :class:`InputError` (no usage dump)."""

    def error(self, message: str) -> None:
        if message.endswith("expected one argument"):
            message += " (a value that starts with '-' goes as --option=VALUE)"
        raise InputError(message)


# --------------------------------------------------------------------------- argument types

def pair(text: str) -> tuple[float, float]:
    """``X,Y`` in metres (argparse type)."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y in metres (for example 8.05,3.60), got {text!r}") from None
    return x, y


def seed(text: str) -> int:
    """A random seed: a non-negative integer (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0 or str(value) != text.strip().lstrip("+"):
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}")
    return value


def budget(text: str) -> float:
    """A per-step wall-time budget, s: a positive number (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive time in s, got {text!r}")
    return value


def option(text: str) -> tuple[str, object]:
    """KEY=VALUE, the value read as JSON where it parses (numbers, true/false), else text."""
    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE (for example decay_wb=0.8), "
                                         f"got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def controller_spec(text: str) -> str:
    """A controller: mpc, pp, NAME (entry point), FILE.py:ATTR or module:ATTR (argparse
    type); a file path is made absolute, so workers in other folders load the same file."""
    try:
        resolve_controller(text)
    except PluginSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return absolute_spec(text)


def planner_spec(text: str) -> str:
    """A planner: a built-in name, NAME (entry point), FILE.py:ATTR or module:ATTR."""
    try:
        resolve_planner(text, BUILTIN_PLANNERS)
    except PluginSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return absolute_spec(text)


def version_spec(text: str) -> str:
    """A campaign's version, as its records name it: a controller, or ``CONTROLLER @ PLANNER``
    where the campaign lists several planners (argparse type; each part checked as a plugin
    spec, file paths made absolute and options put in canonical form, as the spec stores
    them)."""
    ctrl, sep, planner = (t.strip() for t in text.partition(" @ "))
    return f"{controller_spec(ctrl)} @ {planner_spec(planner)}" if sep else controller_spec(ctrl)


def version_label(text: str) -> str:
    """:func:`version_spec` without loading the plugins (a label to look up in stored runs,
    whose code need not be importable here)."""
    try:
        return " @ ".join(absolute_spec(t.strip()) for t in text.split(" @ ", 1))
    except PluginSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def spec_list(option_name: str, text: str, check: Callable[[str], str]) -> tuple[str, ...]:
    """A comma-separated list of plugin specs, each checked (``check``: an argparse type); a
    comma inside a spec's options, ``mpc(np_=12, nc=3)``, does not split."""
    items = [t.strip() for t in re.split(r",(?![^()]*\))", text) if t.strip()]
    if not items:
        raise InputError(f"{option_name}: expected a comma-separated list, got {text!r}")
    out = []
    for t in items:
        try:
            out.append(check(t))
        except argparse.ArgumentTypeError as exc:
            raise InputError(f"{option_name}: {exc}") from None
    if len(set(out)) != len(out):
        raise InputError(f"{option_name}: {text!r} names a value twice")
    return tuple(out)


def canon(token: str) -> str:
    """A number as the axis labels write it (1.0 -> 1); anything else unchanged."""
    try:
        return f"{float(token):g}"
    except ValueError:
        return token


def choice_list(option_name: str, text: str, allowed: tuple[str, ...], *,
                numeric: bool = True) -> tuple[str, ...]:
    """A comma-separated list of values of ``allowed`` (numbers written as the labels are)."""
    items = tuple(canon(t.strip()) if numeric else t.strip() for t in text.split(",")
                  if t.strip())
    bad = [t for t in items if t not in allowed]
    if not items or bad:
        raise InputError(f"{option_name}: expected a comma-separated list of "
                         f"{', '.join(allowed)}, got {text!r}")
    if len(set(items)) != len(items):
        raise InputError(f"{option_name}: {text!r} names a value twice")
    return items


# --------------------------------------------------------------------------- checks

def out_dir(option_name: str, folder: str) -> Path:
    """``folder`` created (before any work is done), or a one-line error naming the option."""
    path = Path(folder)
    if path.is_symlink():
        raise InputError(f"{option_name}: {folder!r} is a symbolic link; give the folder it "
                         "points to, or another (nothing is written through a link)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".parksuite_write_probe.", dir=path)  # O_EXCL
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{option_name}: cannot write to {folder!r} ({exc.strerror}); choose "
                         "a writable folder") from None
    return path


def figure_path(option_name: str, path: str | None) -> None:
    """A figure file ``path`` that can be written (checked before any work), or a one-line
    error naming the option."""
    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() not in FIGURE_SUFFIXES:
        raise InputError(f"{option_name}: expected a {'/'.join(FIGURE_SUFFIXES)} file, got "
                         f"{path!r}")
    if p.is_dir():
        raise InputError(f"{option_name}: {path!r} is a folder; give a file name in it")
    out_dir(option_name, str(p.parent) if str(p.parent) else ".")


def video_path(option_name: str, path: str | None) -> None:
    """A ``FILE.mp4`` that can be written (checked before any work), or a one-line error."""
    if path is None:
        return
    if not path.endswith(".mp4"):
        raise InputError(f"{option_name}: expected a FILE.mp4 path, got {path!r}")
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{option_name}: {path!r} is a folder; give a file name in it")
    out_dir(option_name, str(p.parent) if str(p.parent) else ".")


def check_executor(args: argparse.Namespace) -> None:
    """The executor options, checked before any folder is made or work done."""
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be >= 1, got {args.workers}")
    if args.address is not None and args.executor != "ray":
        raise InputError("--address: joins a Ray cluster; add --executor ray")
    if args.batch < 1:
        raise InputError(f"--batch: must be >= 1 car, got {args.batch}")


def executor_from(args: argparse.Namespace) -> Executor:
    """The executor the options ask for (checked first)."""
    check_executor(args)
    try:
        return make_executor(args.executor, args.workers, args.address, args.batch)
    except ImportError as exc:
        raise InputError(f"--executor ray: {exc}") from None
    except ValueError as exc:  # an address that is not one
        raise InputError(f"--{exc}") from None
    except ConnectionError as exc:  # Ray's AuthenticationError is one too
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"--address: cannot join the Ray cluster at {args.address} "
                         f"({first[:160]}); check the address, and give the cluster's token "
                         "in RAY_AUTH_TOKEN or ~/.ray/auth_token") from None


# --------------------------------------------------------------------------- shared options

def scenario_help() -> str:
    """``--scenario``'s help: every built-in by name, or a file."""
    return f"built-in name ({', '.join(builtin_names())}) or FILE.toml"


def add_json(p: argparse.ArgumentParser, what: str = "one JSON object on stdout") -> None:
    p.add_argument("--json", action="store_true", help=what)


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def add_seed(p: argparse.ArgumentParser, default: int | None = 0,
             what: str = "random seed (default 0)") -> None:
    p.add_argument("--seed", type=seed, default=default, help=what)


def add_scenario(p: argparse.ArgumentParser, default: str | None = "paper",
                 what: str | None = None) -> None:
    p.add_argument("--scenario", default=default, help=what or scenario_help())


def add_sim(p: argparse.ArgumentParser, default: str | None = "kinematic") -> None:
    p.add_argument("--sim", choices=SIMS, default=default)


def add_errors(p: argparse.ArgumentParser) -> None:
    p.add_argument("--errors", metavar="NAME|FILE.toml", default=None,
                   help="error profile: ideal (default), apollo-kit-real or a TOML file")


def add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local process pool (default) or Ray")
    p.add_argument("--address", metavar="HOST:PORT",
                   help="join this Ray cluster (token from RAY_AUTH_TOKEN or "
                   "~/.ray/auth_token); default: a private local Ray on loopback")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--batch", type=int, default=BATCH_CARS, metavar="K",
                   help="cars each worker steps together, one control period at a time "
                   f"(default {BATCH_CARS}; the same records at any K)")


PAPER_HINT = ("--planner auto (the paper's curve where feasible, else the search) or search "
              "may plan it")


def add_plan_options(p: argparse.ArgumentParser, default_planner: str = "auto") -> None:
    """The options of the commands that plan (plan, track, tune)."""
    add_quiet(p)
    add_scenario(p)
    p.add_argument("--start", type=pair, metavar="X,Y", help="start P1 override, m")
    add_seed(p)
    add_json(p)
    p.add_argument("--start-yaw", type=float, metavar="RAD",
                   help="heading where the car stopped, rad (default 0: along the lane)")
    p.add_argument("--planner", type=planner_spec, default=default_planner,
                   metavar="NAME|FILE.py:ATTR|module:ATTR",
                   help="paper (the paper's curve), search (Hybrid A*, smoothed), "
                   "search-raw, auto (paper where feasible, else search) or a planner "
                   f"plugin (see parksuite plugins); default {default_planner}")
    p.add_argument("--max-gear-changes", type=gear_budget, metavar="N",
                   help="the search's gear budget (default: the limit of the scenario's "
                   "verdict, by its slot class); the verdict keeps its own limit")
    p.add_argument("--single", action="store_true",
                   help="the paper's single reverse curve only: no approach from a start "
                   "outside its feasible window (plans with the paper's curve, not auto)")


# --------------------------------------------------------------------------- shared steps

def scenario_from(args: argparse.Namespace) -> Scenario:
    """The ``--scenario`` with ``--start`` and ``--start-yaw`` applied."""
    sc = load_scenario(args.scenario)
    if getattr(args, "start", None) is not None:
        sc = sc.with_start(args.start)
    if getattr(args, "start_yaw", None) is not None:
        sc = sc.with_start(sc.start, args.start_yaw)
    return sc


def plan_from(args: argparse.Namespace, sc: Scenario):
    """The plan ``--planner`` asks for (the paper's curve, in ``paper`` and ``auto``, honours
    ``--single``); where the paper's planner finds no curve, the error says what may."""
    budget = getattr(args, "max_gear_changes", None)
    if args.single and args.planner == "auto":  # --single asks for the paper's curve alone
        args.planner = "paper"
    if args.planner in ("paper", "auto"):
        try:
            return plan_with(sc, args.planner, seed=args.seed, approach=not args.single,
                             max_gear_changes=budget)
        except PlannerError as exc:
            if args.planner == "paper" and "--planner" not in str(exc):
                raise PlannerError(f"{exc}; {PAPER_HINT}") from None
            raise
    if args.single:
        raise InputError("--single: applies to --planner paper only")
    return plan_with(sc, args.planner, seed=args.seed, max_gear_changes=budget)


def gear_budget(text: str) -> int:
    """A gear budget (argparse type): a whole number >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of gear changes, got "
                                         f"{text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"a gear budget is >= 1, got {n}")
    return n


def errors_from(args: argparse.Namespace, sim: str) -> ErrorProfile:
    """The ``--errors`` profile; a file's MuJoCo-only keys on a kinematic run are bad input."""
    profile = load_profile(getattr(args, "errors", None))
    if sim == "kinematic" and not is_builtin(args.errors) and profile.mujoco_only_keys():
        key = profile.mujoco_only_keys()[0]
        raise InputError(f"--errors: {key} applies only in MuJoCo; run with --sim mujoco or "
                         f"remove it from {args.errors}")
    return profile
