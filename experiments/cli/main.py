"""The ``parksuite`` command line: one module per command, each with its ``add_parser``.

Exit codes: 0 success (a feasible plan, a run with status ok), 1 the tool ran and the result is
negative (no feasible path, a run that collided or timed out), 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from experiments.cli import map as map_cmd
from experiments.cli import (
    matrix,
    plan,
    plugins,
    replay,
    sweep,
    track,
    tune,
    validate,
    view,
)
from experiments.cli.common import EXIT_BAD_INPUT, EXIT_NEGATIVE, InputError, Parser
from models import ScenarioError
from planner import PlannerError
from sim import gl
from sim.gl import RenderError

COMMANDS = (plan, track, validate, plugins, view, tune, sweep, replay, map_cmd, matrix)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="parksuite", allow_abbrev=False,
                    description="Parallel-parking planning, tracking and physics validation.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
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
