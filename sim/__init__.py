"""What stands between the car's software and the world: the closed loop (``loop`` for one
car, ``batch`` for many, its cusps and the run's assembly in ``runner``), the plants
(``kinematic``; MuJoCo in ``physics``), the error sources (``errors``), the verdict against
the standards (``verdict``) and the isolation of plugins (``plugin_guard``, ``plugin_process``)."""

from parksuite.sim.batch import run_closed_loop
from parksuite.sim.kinematic import KinematicPlant
from parksuite.sim.loop import RunResult, Status
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import make_controller, track
from parksuite.sim.verdict import VerdictLabel

__all__ = ["KinematicPlant", "RunResult", "Status", "TrackRequest", "VerdictLabel",
           "make_controller",
           "run_closed_loop", "track"]
