"""Parallel-parking path planner: quintic + improved sigmoid, blended and tuned by simulated
annealing (paper section 3)."""

from planner.annealing import AnnealResult, StopReason, anneal
from planner.curves import Hybrid, PlannerError, Quintic, Sigmoid, curvature
from planner.footprint import (
    Clearance,
    car_corners,
    clearance,
    clearance_bruteforce,
)
from planner.objective import CurveStats
from planner.path import Path, sample_path
from planner.plan import PlanResult, plan
from planner.pose_check import PoseCheck, pose_clearance
from planner.start_range import (
    StartCell,
    StartOutcome,
    StartRange,
    scan_start_range,
    start_cell,
)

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
