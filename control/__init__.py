"""Path-tracking control (paper section 4): linear MPC on OSQP, pure pursuit, PID speed loop."""

from parksuite.control.base import Command, Observation
from parksuite.control.mpc import MPCConfig, MPCController, prediction_matrices
from parksuite.control.pid import PID, split_longitudinal
from parksuite.control.pure_pursuit import PurePursuit
from parksuite.control.reference import Reference, SpeedProfile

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
