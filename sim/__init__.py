"""Closed-loop simulation: the paper's kinematic loop and MuJoCo physics."""

from sim.kinematic import KinematicPlant
from sim.loop import RunResult, Status, run_closed_loop
from sim.runner import make_controller, track
from sim.verdict import VerdictLabel

__all__ = ["KinematicPlant", "RunResult", "Status", "VerdictLabel", "make_controller",
           "run_closed_loop", "track"]
