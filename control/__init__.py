"""Path-tracking control (paper section 4): linear MPC on OSQP, pure pursuit, PID speed loop."""

from control.base import Command, Observation
from control.mpc import MPCConfig, MPCController, prediction_matrices
from control.pid import PID, split_longitudinal
from control.pure_pursuit import PurePursuit
from control.reference import Reference, SpeedProfile

__all__ = [
    "PID",
    "Command",
    "MPCConfig",
    "MPCController",
    "Observation",
    "PurePursuit",
    "Reference",
    "SpeedProfile",
    "prediction_matrices",
    "split_longitudinal",
]
