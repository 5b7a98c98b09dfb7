"""``parksuite plugins``: the controllers and planners a name selects."""

from __future__ import annotations

import argparse

from parksuite.control.plugin import available_controllers
from parksuite.experiments.cli.common import EXIT_OK, add_json
from parksuite.experiments.io import to_json
from parksuite.planner.planners import PLANNERS
from parksuite.planner.plugin import available_planners


def cmd_plugins(args: argparse.Namespace) -> int:
    """The controllers and planners a name selects: built-ins and installed entry points."""

    out = {"controllers": [{"name": n, "source": src} for n, src in available_controllers()],
           "planners": [{"name": n, "source": src} for n, src in available_planners(PLANNERS)],
           "by_path": "FILE.py:ATTR or module:ATTR (see docs/plugins.md)"}
    if args.json:
        args.stdout.write(to_json(out) + "\n")
        return EXIT_OK
    lines = []
    for kind in ("controllers", "planners"):
        lines.append(f"{kind}:")
        lines += [f"  {d['name']:<14} {d['source']}" for d in out[kind]]
    lines.append(f"any other: {out['by_path']}")
    args.stdout.write("\n".join(lines) + "\n")
    return EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser("plugins", help="list the controllers and planners by name (built-in "
                       "and installed entry points)", allow_abbrev=False)
    add_json(p)
    p.set_defaults(func=cmd_plugins)
