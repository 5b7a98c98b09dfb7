"""What a tracker sees and what it returns."""

from __future__ import annotations

from typing import NamedTuple


class Observation(NamedTuple):
    """Measured state at a control instant (rear-axle pose, SI units).

    The per-step messages are immutable named tuples: building one costs a fraction of a
    frozen dataclass, and the loop builds two every 50 ms of simulated time."""

    t: float  # s
    x: float  # m
    y: float  # m
    yaw: float  # rad
    v: float  # m/s, signed along the heading (negative: reversing)
    steer: float  # rad, actual bicycle front-wheel angle


class Command(NamedTuple):
    """A tracker's output: bicycle steer angle and the speed target for the PID.

    ``solver_status`` is "solved" for MPC steps that solved, OSQP's status text otherwise, and
    "n/a" for controllers without a solver. ``failed`` marks a step that fell back to the
    previous plan; ``give_up`` asks the loop to stop (too many consecutive failures).
    """

    steer: float  # rad
    speed: float  # m/s
    solver_status: str = "n/a"
    solver_code: int = 0  # OSQP's status value (1: solved); 0 without a solver
    solve_ms: float = 0.0
    failed: bool = False
    give_up: bool = False
