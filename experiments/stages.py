"""The stages of ``parksuite validate``, in run order, and how they are scheduled (a light
module: the command line lists them without importing the stages' code)."""

from __future__ import annotations

from collections.abc import Iterable

# stages that use one core each run side by side in two worker processes (``LANES``, in
# order within a lane; ``vehicle`` reads ``planner``'s results); the rest, which spread
# their runs over every core themselves or read the lanes' results, run after them
# (rendering happens in the lanes or last: a process that has rendered holds GL threads,
# and a pool forked from it must not render)
LANES = (("planner", "vehicle", "tracking", "steer_rate", "start_errors", "third_tracker",
          "iso_video"),
         ("max_vehicle", "mujoco", "apollo_kit", "friction", "behind_video"))
AFTER = ("verdicts", "real_car", "campaign", "start_map", "matrix", "stops")
STAGES = (*LANES[0], *LANES[1], *AFTER)
NEEDS = {"vehicle": ("planner",),  # stages that read other stages' results
         "verdicts": ("tracking", "mujoco", "apollo_kit", "max_vehicle")}


def select_stages(names: Iterable[str]) -> tuple[str, ...]:
    """``names`` checked against :data:`STAGES`, in run order."""
    names = list(names)
    bad = [n for n in names if n not in STAGES]
    if bad or not names:
        raise ValueError(f"--only/--skip: unknown stage {bad[0]!r}; the stages are "
                         f"{', '.join(STAGES)}" if bad else "--only: name at least one stage")
    return tuple(n for n in STAGES if n in names)
