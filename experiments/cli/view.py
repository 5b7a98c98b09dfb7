"""``parksuite view``: the scenario's MuJoCo scene in the interactive viewer."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from parksuite.experiments.cli.common import EXIT_NEGATIVE, EXIT_OK, add_scenario, scenario_from
from parksuite.models import builtin_names
from parksuite.models.mjcf.scene import model_dir, write_model


def cmd_view(args: argparse.Namespace) -> int:

    sc = scenario_from(args)
    folder = model_dir(sc.name) if args.scenario in builtin_names() \
        else Path(args.out or "results/model") / sc.name
    scene = write_model(sc, folder)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        sys.stderr.write(f"parksuite: no display (DISPLAY is unset); the scene is {scene}: open "
                         f"it on a machine with a screen with: python -m mujoco.viewer "
                         f"--mjcf={scene}\n")
        return EXIT_NEGATIVE
    import mujoco.viewer

    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "start"))
    mujoco.viewer.launch(m, d)  # the car at the scenario's start (the scene's "start" key)
    return EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="open the scenario's MuJoCo scene in the viewer",
                       allow_abbrev=False)
    add_scenario(p)
    p.add_argument("--out", help="folder for the model of a TOML scenario")
    p.set_defaults(func=cmd_view, start=None)
