"""Regenerate the committed MJCF of the built-in scenarios: ``python -m
parksuite.models.mjcf.generate``."""

from __future__ import annotations

import sys

from parksuite.models.builtin_scenarios import builtin_names, get_scenario
from parksuite.models.mjcf.scene import model_dir, write_model


def main() -> int:
    for name in builtin_names():
        path = write_model(get_scenario(name), model_dir(name))
        sys.stdout.write(f"{path}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
