"""Path planners for parking, by idea:

- ``paper``: the paper's method (section 3): quintic polynomial and improved sigmoid, blended
  and tuned by simulated annealing, with the feasible start range;
- ``search``: the search planner for slots the paper's curve cannot park in (exit-first,
  Hybrid A*, Reeds-Shepp shots, reversed trials, ramps, smoothing);
- ``geometry``: clearance of the car's footprint, parts and steered tyres against obstacles;
- here: what every planner hands on (``path``, ``segments``, ``arcs``), the planners by name
  (``planners``) and the planner plugin protocol (``plugin``, ``plugin_loader``).

The names below are the paper planner's and the clearance checks' most used ones."""

from parksuite.planner.geometry.footprint import (
    Clearance,
    car_corners,
    clearance,
    clearance_bruteforce,
)
from parksuite.planner.geometry.pose_check import PoseCheck, pose_clearance
from parksuite.planner.paper.annealing import AnnealResult, StopReason, anneal
from parksuite.planner.paper.curves import Hybrid, PlannerError, Quintic, Sigmoid, curvature
from parksuite.planner.paper.objective import CurveStats
from parksuite.planner.paper.plan import PlanResult, plan
from parksuite.planner.paper.start_range import (
    StartCell,
    StartOutcome,
    StartRange,
    scan_start_range,
    start_cell,
)
from parksuite.planner.path import Path, sample_path

__all__ = [
    "AnnealResult",
    "Clearance",
    "CurveStats",
    "Hybrid",
    "Path",
    "PlanResult",
    "PlannerError",
    "PoseCheck",
    "Quintic",
    "Sigmoid",
    "StartCell",
    "StartOutcome",
    "StartRange",
    "StopReason",
    "anneal",
    "car_corners",
    "clearance",
    "clearance_bruteforce",
    "curvature",
    "plan",
    "pose_clearance",
    "sample_path",
    "scan_start_range",
    "start_cell",
]
