"""What a tracking run is asked to do: :class:`TrackRequest`, the one argument of
:func:`parksuite.sim.runner.track`."""

from __future__ import annotations

from dataclasses import dataclass, field

from parksuite.control import MPCConfig
from parksuite.models import Scenario
from parksuite.planner import PlanResult
from parksuite.sim.errors.profiles import ErrorProfile


@dataclass(frozen=True)
class TrackRequest:
    """One tracking run: plan (unless ``plan_result`` is given), then track ``scenario`` in
    ``sim`` and judge the run against the scenario's criteria.

    Parameters
    ----------
    scenario : Scenario
        The scene, the car and its criteria.
    controller : str or class
        ``mpc``, ``pp``, a controller plugin (``NAME``, ``FILE.py:ATTR``, ``module:ATTR``;
        :mod:`parksuite.control.plugin`) or a plugin class.
    sim : str
        ``kinematic`` (the paper's loop) or ``mujoco`` (physics with tyre contact).
    np_, ld, mpc_config
        The MPC's horizon (steps) or whole configuration, pure pursuit's preview (m): given to
        any controller that takes an option of that name (``np_``, ``config``, ``ld``).
    seed : int
        Seeds the planner's annealing and, independently, every error draw of the run.
    plan_result : PlanResult, optional
        A plan to track instead of planning.
    plant_options : dict, optional
        Keyword options of the plant (MuJoCo: ``video``, ``camera``, ``friction``, ...).
    errors : ErrorProfile, optional
        The imperfections of a real car (default ``ideal``: none). Its MuJoCo-only sections
        (vehicle, road) are refused in the kinematic loop unless the profile is built in, in
        which case they are left out and listed in ``info["errors_not_applied"]``.
    compensate_latency : bool, optional
        Predict the state over the actuation latency before solving (default: the profile's
        ``estimator.compensate_latency``).
    steer_ramp : bool
        Kinematic loop only: ramp each steering change over the control period as MuJoCo's
        servos do (for like-for-like comparisons of the two plants).
    start_offset : (dx, dy, dyaw)
        m, m, rad: a fixed start-pose offset from the plan's start, added to the profile's
        random start error (a campaign's sampled start pose).
    planner : str
        ``paper``, ``search``, ``search-raw``, ``auto`` or a planner plugin
        (:mod:`parksuite.planner.plugin`), when no ``plan_result`` is given.
    controller_options : dict, optional
        Keyword options for the controller's constructor (each one it takes).
    step_budget_s : float, optional
        Wall time one controller step may take, s (default: no limit); a step over it ends
        the run with status ``plugin_error``.
    """

    scenario: Scenario
    controller: str | type = "mpc"
    sim: str = "kinematic"
    np_: int | None = None
    ld: float | None = None
    seed: int = 0
    plan_result: PlanResult | None = None
    mpc_config: MPCConfig | None = None
    plant_options: dict = field(default_factory=dict)
    errors: ErrorProfile = field(default_factory=ErrorProfile)
    compensate_latency: bool | None = None
    steer_ramp: bool = False
    start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    planner: str = "paper"
    controller_options: dict | None = None
    step_budget_s: float | None = None

    def __post_init__(self) -> None:
        # None stands for the defaults, as callers pass through optional arguments
        if self.plant_options is None:
            object.__setattr__(self, "plant_options", {})
        if self.errors is None:
            object.__setattr__(self, "errors", ErrorProfile())
        if self.sim not in ("kinematic", "mujoco"):
            raise ValueError(f"sim: unknown {self.sim!r}; use kinematic or mujoco")
