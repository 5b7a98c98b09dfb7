"""The controller plugin: what a path tracker is given, what it must return, and the built-ins.

A controller plugin is a class. The run builds one instance per driving segment of the plan
(a plan with gear changes has several; the paper's has one)::

    tracker = Plugin(reference, vehicle, dt=0.05, **options)

- ``reference`` (:class:`parksuite.control.Reference`): the segment's path and speed profile. Its
  ``path`` holds arc-length samples in the order of travel (``x``, ``y`` m; ``yaw`` rad, the
  car's heading, which faces +x when reversing into the paper's slot; ``kappa`` 1/m, with
  d(yaw)/dt = v kappa; ``s`` m from the segment's start). ``direction`` is +1 forward, -1
  reverse. ``nearest(x, y)`` gives ``(index, s, lateral error m, positive left of the
  heading)``; ``point_at(s)`` gives ``(x, y, yaw, delta_ref)``; ``speed_command(s, dt)`` the
  profile's signed speed, m/s.
- ``vehicle`` (:class:`parksuite.models.Vehicle`): ``wheelbase`` m, ``max_steer`` rad,
  ``max_steer_rate`` rad/s, ``max_accel`` m/s^2, the outline and the rest, all SI.
- ``dt``: the control period, s (0.05: the run calls ``step`` at 20 Hz).
- ``options``: the keyword arguments the user gave for this plugin (none by default).

Each control instant the loop calls ``step(obs)`` with an :class:`parksuite.control.Observation`
(``t`` s, the rear-axle centre ``x``, ``y`` m, ``yaw`` rad, the signed speed ``v`` m/s, negative
reversing, and the bicycle front-wheel angle ``steer`` rad; what the car believes, so with
noise and latency where the run's error profile has them) and drives what it returns: a
:class:`parksuite.control.Command` with ``steer`` (the bicycle front-wheel angle, rad, positive
left; the plant clips it to the car's limit and rate) and ``speed`` (the signed target speed for
the PID speed loop, m/s: the segment's ``direction`` times a magnitude). ``reset()`` is called
once before the run. The instance may keep any state between steps; the next segment gets a
new instance, and nothing is shared between runs.

A plugin that raises, returns anything but a ``Command``, returns a non-finite value or takes
longer than the run's per-step budget ends its run with a status
(:mod:`parksuite.sim.plugin_guard`).

Plugins are given as ``NAME`` (a built-in below or an entry point of the group
``parksuite.controllers``), ``FILE.py:ATTR`` or ``module:ATTR``; a controller in any language is
``exec:PROGRAM [ARGS]``, a program speaking the line protocol
(:mod:`parksuite.control.exec_controller`, docs/protocol.md).
"""

from __future__ import annotations

import inspect
import math

from parksuite.control.base import Command, Observation
from parksuite.control.exec_controller import exec_controller_class, is_exec
from parksuite.control.mpc import MPCConfig, MPCController
from parksuite.control.pure_pursuit import PurePursuit
from parksuite.control.reference import Reference
from parksuite.models import Vehicle
from parksuite.models.paper_numbers import PAPER_LD_M, PAPER_NP
from parksuite.planner import plugin_loader
from parksuite.planner.plugin_loader import PluginRef, PluginSpecError, load_plugin

ENTRY_POINT_GROUP = "parksuite.controllers"
DEFAULT_NP = PAPER_NP  # the paper's tuned MPC horizon Np, steps
DEFAULT_LD_M = PAPER_LD_M  # the paper's pure-pursuit preview distance, m (negative: reversing)


class MPC(MPCController):
    """The paper's linear MPC (:mod:`parksuite.control.mpc`) as a plugin.

    Options: ``np_`` (horizon, steps; default 46, with Nc = round(0.2 Np)) or ``config`` (a
    whole :class:`parksuite.control.MPCConfig`, whose ``dt`` must be the loop's)."""

    def __init__(self, reference: Reference, vehicle: Vehicle, *, dt: float,
                 np_: int | None = None, config: MPCConfig | None = None) -> None:
        if config is not None:
            if not math.isclose(config.dt, dt):
                raise ValueError(f"mpc_config.dt: the MPC predicts with {config.dt} s steps "
                                 f"but the loop controls every {dt} s; set dt = {dt}")
            if np_ is not None and np_ != config.np_:
                raise ValueError(f"np_: {np_} contradicts mpc_config.np_ = {config.np_}; give "
                                 "the horizon in one of them")
        speed = reference.profile.cruise
        cfg = config or MPCConfig.from_np(DEFAULT_NP if np_ is None else np_,
                                          v_max=max(2.0, 2 * speed), dt=dt)
        super().__init__(reference, wheelbase=vehicle.wheelbase, max_steer=vehicle.max_steer,
                         max_steer_rate=vehicle.max_steer_rate, max_accel=vehicle.max_accel,
                         config=cfg)


class PP(PurePursuit):
    """The paper's pure pursuit (:mod:`parksuite.control.pure_pursuit`) as a plugin.

    Option: ``ld`` (preview distance, m; default -0.5; its sign follows each segment's
    direction, so one value serves a plan with gear changes)."""

    def __init__(self, reference: Reference, vehicle: Vehicle, *, dt: float,
                 ld: float | None = None) -> None:
        ld = DEFAULT_LD_M if ld is None else ld
        super().__init__(reference, wheelbase=vehicle.wheelbase, max_steer=vehicle.max_steer,
                         preview=math.copysign(ld, reference.direction), dt=dt)


BUILTIN_CONTROLLERS: dict[str, type] = {"mpc": MPC, "pp": PP}


def check_controller(cls: type, spec: str) -> str | None:
    """Why ``cls`` is not a controller plugin, or None."""
    for meth in ("step", "reset"):
        if not callable(getattr(cls, meth, None)):
            return f"{cls.__name__} has no {meth}() method; a controller has reset() and step(obs)"
    try:
        inspect.signature(cls).bind(None, None, dt=0.05)
    except TypeError as exc:
        return (f"{cls.__name__}(reference, vehicle, dt=...) cannot be called ({exc}); take "
                "those arguments")
    except ValueError:  # no signature to inspect (a builtin type): let the call decide
        return None
    return None


def resolve_controller(spec: str | type) -> PluginRef:
    """The controller plugin ``spec`` names (a class is taken as it is, after the check)."""
    if is_exec(spec):
        try:
            cls = exec_controller_class(spec)
        except ValueError as exc:
            raise PluginSpecError(f"controller {exc}") from None
        return PluginRef(spec, cls, f"exec {cls.argv[0]}")
    if isinstance(spec, type):
        why = check_controller(spec, spec.__name__)
        if why:
            raise PluginSpecError(f"controller {spec.__name__}: {why}")
        return PluginRef(spec.__name__, spec, "class")
    return load_plugin(spec, kind="controller", group=ENTRY_POINT_GROUP,
                       builtins=BUILTIN_CONTROLLERS, check=check_controller)


def available_controllers() -> list[tuple[str, str]]:
    """(name, source) of every controller a name selects: built-ins, then entry points."""
    out = [(n, "built-in") for n in BUILTIN_CONTROLLERS]
    eps = plugin_loader.entry_points(ENTRY_POINT_GROUP)
    out += [(n, f"entry point {ep.value}") for n, ep in sorted(eps.items())
            if n not in BUILTIN_CONTROLLERS]
    return out


def option_names(cls: type) -> set[str] | None:
    """The keyword options ``cls`` takes beyond (reference, vehicle, dt); None: any."""
    try:
        params = inspect.signature(cls).parameters
    except ValueError:
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params.values()):
        return None
    return {n for n, p in params.items() if p.kind is p.KEYWORD_ONLY and n != "dt"}


__all__ = ["BUILTIN_CONTROLLERS", "DEFAULT_NP", "MPC", "PP", "Command", "Observation",
           "available_controllers", "check_controller", "option_names", "resolve_controller"]
