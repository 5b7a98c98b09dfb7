"""Error profiles: the imperfections of a real car put into the loop (SI units, zero by default).

A profile is a TOML file (or a built-in name) of the sections below; every key is optional and
zero or off by default; unknown keys are rejected. ``ideal`` (every value at its default) leaves
every run bit for bit what it is without a profile.

- ``[localisation]`` fixes of the rear-axle pose at ``rate_hz``, ``latency_s`` old, with white
  noise ``position_sigma_m`` (1 sigma, per axis) and ``heading_sigma_rad``, a position bias
  (a random walk, ``bias_walk_m_per_sqrt_s``) and a wander (``wander_sigma_m``, ``wander_tau_s``).
- ``[odometry]`` wheel-speed noise ``speed_sigma_m_s`` (1 sigma) and a wheel-radius error
  ``wheel_radius_error`` (fraction: the measured speed is (1 + e) times the true one); the
  resolutions of the chassis reports, ``speed_step_m_s`` (wheel speed) and ``steer_step_rad``
  (steering angle): each reading is rounded to a multiple of its step (0: continuous).
- ``[actuation]`` command latency ``latency_s``; steering misalignment ``steer_offset_rad`` (the
  wheels sit that far from what the command and the steering sensor say), a deadband
  ``steer_deadband_rad`` (command changes smaller than it do not move the actuator), backlash
  ``steer_backlash_rad`` (total play between actuator and wheels); drive and brake gain errors
  (fractions); ``steer_command_step_rad``, the resolution of the steering command on the bus
  (each command rounded to a multiple of it; 0: continuous); ``per_seed`` (bool): each seed
  draws its own car from these values as ranges (:func:`.actuators.draw_per_seed`).
- ``[vehicle]``, ``[road]`` (MuJoCo only): payload ``payload_kg`` at ``payload_x_m`` ahead of
  the rear axle, friction per axle; slope ``slope_deg`` (rising towards +x) and cross-slope
  ``cross_slope_deg`` (rising away from the kerb).
- ``[start]`` where the car stops before the parking request, 1 sigma about the nominal start:
  ``x_sigma_m``, ``y_sigma_m``, ``yaw_sigma_rad``; ``replan`` (bool): the path is planned from
  where the car believes it stands (its first fix), as the paper ran its kit; false (the
  default): the path is planned from the nominal start and the car is placed off it (a start
  offset that the tracker must take out).
- ``[estimator]`` ``compensate_latency`` (bool, default false): the trackers predict the state
  forward over the actuation latency before solving.

All random draws come from the run's seed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from parksuite.models import ScenarioError
from parksuite.models.fields import number
from parksuite.models.toml_file import read_toml
from parksuite.sim.errors.sources import BUILTIN_SOURCES, UNSOURCED, Assumed, Source


@dataclass(frozen=True)
class Localisation:
    position_sigma_m: float = 0.0  # 1 sigma per axis, m
    heading_sigma_rad: float = 0.0  # 1 sigma, rad
    bias_walk_m_per_sqrt_s: float = 0.0  # random-walk intensity per axis, m/sqrt(s)
    rate_hz: float = 20.0  # fix rate, Hz (at most the 20 Hz control rate)
    latency_s: float = 0.0  # age of a fix when it arrives, s
    wander_sigma_m: float = 0.0  # time-correlated (Gauss-Markov) error per axis, 1 sigma, m
    wander_tau_s: float = 10.0  # its correlation time, s (sim/errors/gauss_markov.py)


@dataclass(frozen=True)
class Odometry:
    speed_sigma_m_s: float = 0.0  # wheel-speed noise, 1 sigma, m/s
    wheel_radius_error: float = 0.0  # fraction
    speed_step_m_s: float = 0.0  # resolution of the wheel-speed report, m/s (0: continuous)
    steer_step_rad: float = 0.0  # resolution of the steering-angle report, rad (0: continuous)


@dataclass(frozen=True)
class Actuation:
    latency_s: float = 0.0  # command latency, s
    steer_offset_rad: float = 0.0  # wheel misalignment, rad (signed)
    steer_deadband_rad: float = 0.0  # rad
    steer_backlash_rad: float = 0.0  # total play, rad
    drive_gain_error: float = 0.0  # fraction (signed)
    brake_gain_error: float = 0.0  # fraction (signed)
    steer_command_step_rad: float = 0.0  # resolution of the steering command, rad
    # each seed draws its own car: offset and gains uniform in +-(the value), deadband and
    # backlash uniform in [0, the value] (sim/actuators.draw_per_seed); false: the values as given
    per_seed: bool = False


@dataclass(frozen=True)
class VehicleErrors:  # MuJoCo only
    payload_kg: float = 0.0  # kg
    payload_x_m: float = 0.0  # ahead of the rear axle, m
    friction_front: float = 1.0  # tyre-road sliding friction, front axle, dimensionless
    friction_rear: float = 1.0  # rear axle, dimensionless


@dataclass(frozen=True)
class Road:  # MuJoCo only
    slope_deg: float = 0.0  # longitudinal, deg (positive: the road rises towards +x)
    cross_slope_deg: float = 0.0  # deg (positive: the road rises away from the kerb, +y)


@dataclass(frozen=True)
class StartErrors:
    x_sigma_m: float = 0.0  # m
    y_sigma_m: float = 0.0  # m
    yaw_sigma_rad: float = 0.0  # rad
    replan: bool = False  # plan from the pose the car believes it stopped at (paper sec. 5.2)


@dataclass(frozen=True)
class EstimatorOptions:
    compensate_latency: bool = False


SECTIONS = {"localisation": Localisation, "odometry": Odometry, "actuation": Actuation,
            "vehicle": VehicleErrors, "road": Road, "start": StartErrors,
            "estimator": EstimatorOptions}
MUJOCO_ONLY = ("vehicle", "road")
# keys that may be negative (signed errors); every other number must be >= 0
SIGNED = {"actuation.steer_offset_rad", "actuation.drive_gain_error",
          "actuation.brake_gain_error", "odometry.wheel_radius_error", "vehicle.payload_x_m",
          "road.slope_deg", "road.cross_slope_deg"}


@dataclass(frozen=True)
class ErrorProfile:
    """Every error source of a run; the default is ``ideal``."""

    name: str = "ideal"
    localisation: Localisation = field(default_factory=Localisation)
    odometry: Odometry = field(default_factory=Odometry)
    actuation: Actuation = field(default_factory=Actuation)
    vehicle: VehicleErrors = field(default_factory=VehicleErrors)
    road: Road = field(default_factory=Road)
    start: StartErrors = field(default_factory=StartErrors)
    estimator: EstimatorOptions = field(default_factory=EstimatorOptions)
    source: str = ""  # where the magnitudes come from (documentation)
    sources: tuple[tuple[str, Source | Assumed], ...] = ()  # per magnitude (sim/error_sources)

    def magnitudes(self) -> list[str]:
        """The ``section.key`` of every magnitude that differs from its default (the
        estimator's options aside: they are the car's software, not an error)."""
        flags = {f"{s}.{f.name}" for s, cls in SECTIONS.items() for f in dataclasses.fields(cls)
                 if f.type in (bool, "bool")}
        keys = [k for s in SECTIONS if s != "estimator" for k in self.non_default(s)
                if k not in flags]
        # a magnitude's own parameters count with it, default or not (the wander's tau)
        keys += [p for k, params in PARAMETERS_OF.items() if k in keys for p in params
                 if p not in keys]
        return keys

    def provenance(self) -> dict[str, dict[str, str]]:
        """Each magnitude's source, assumption or ``unsourced``."""
        given = dict(self.sources)
        return {k: given[k].to_dict() if k in given else dict(UNSOURCED)
                for k in self.magnitudes()}

    def unsourced(self) -> list[str]:
        return [k for k, v in self.provenance().items() if v["kind"] == "unsourced"]

    @property
    def senses_truth(self) -> bool:
        """Whether the controller sees the true state (no localisation or odometry error)."""
        return (self.localisation == Localisation() and self.odometry == Odometry())

    @property
    def actuates_exactly(self) -> bool:
        return self.actuation == Actuation()

    def non_default(self, section: str) -> list[str]:
        """The ``section.key`` names whose values differ from their defaults."""
        cur, ref = getattr(self, section), SECTIONS[section]()
        return [f"{section}.{f.name}" for f in dataclasses.fields(ref)
                if getattr(cur, f.name) != getattr(ref, f.name)]

    def mujoco_only_keys(self) -> list[str]:
        """Non-default keys that only the MuJoCo plant can apply."""
        return [k for s in MUJOCO_ONLY for k in self.non_default(s)]

    def without_mujoco_only(self) -> ErrorProfile:
        return dataclasses.replace(self, vehicle=VehicleErrors(), road=Road())

    def scaled(self, factor: float, name: str | None = None) -> ErrorProfile:
        """Lengths (position noise, bias walk, odometry speed noise, start x/y) scaled by
        ``factor``: the same profile for a car ``factor`` times as long. Angles, times,
        fractions and the road are kept; the payload scales with the car's mass elsewhere."""
        loc, odo, st = self.localisation, self.odometry, self.start
        return dataclasses.replace(
            self, name=name or f"{self.name} x{factor:.3g}",
            localisation=dataclasses.replace(
                loc, position_sigma_m=loc.position_sigma_m * factor,
                bias_walk_m_per_sqrt_s=loc.bias_walk_m_per_sqrt_s * factor,
                wander_sigma_m=loc.wander_sigma_m * factor),
            odometry=dataclasses.replace(odo, speed_sigma_m_s=odo.speed_sigma_m_s * factor),
            start=dataclasses.replace(st, x_sigma_m=st.x_sigma_m * factor,
                                      y_sigma_m=st.y_sigma_m * factor),
            vehicle=VehicleErrors(), road=Road())

    def isolated(self, keys: tuple[str, ...], factor: float = 1.0,
                 name: str | None = None) -> tuple[ErrorProfile, bool]:
        """This profile with only the magnitudes ``keys`` (``section.key``), each times
        ``factor``, every other magnitude at its default; the settings that are not errors
        (fix rate, the wander's tau, the flags) kept. Values beyond a key's bound are held at
        it (latencies 1 s, fractions 0.9); the flag says whether any was."""
        changes: dict[str, dict[str, Any]] = {}
        held = False
        for sec in SECTIONS:
            cur, ref = getattr(self, sec), SECTIONS[sec]()
            kept = {f.name: getattr(cur, f.name) for f in dataclasses.fields(ref)
                    if f.name in KEPT_SETTINGS or f.type in (bool, "bool")}
            changes[sec] = kept
        for key in keys:
            sec, _, attr = key.partition(".")
            value = getattr(getattr(self, sec), attr) * factor
            top = BOUNDS.get(attr.rsplit("_", 1)[-1], None)
            if top is not None and abs(value) > top:
                value, held = math.copysign(top, value), True
            changes[sec][attr] = value
        prof = ErrorProfile(name=name or self.name,
                            **{sec: SECTIONS[sec](**vals) for sec, vals in changes.items()},
                            source=self.source, sources=self.sources)
        return prof, held

    def to_dict(self) -> dict:
        out = {"name": self.name, **{s: dataclasses.asdict(getattr(self, s)) for s in SECTIONS}}
        if self.sources:  # the TOML shape of [sources]
            out["sources"] = {k: ({"assumed": v.reason} if isinstance(v, Assumed)
                                  else dataclasses.asdict(v)) for k, v in self.sources}
        return out


PARAMETERS_OF = {"localisation.wander_sigma_m": ("localisation.wander_tau_s",)}
KEPT_SETTINGS = {"rate_hz", "wander_tau_s"}  # not errors: kept by ErrorProfile.isolated
BOUNDS = {"s": 1.0, "error": 0.9}  # by the key's last word: latencies (s), fractions

MAX_MAGNITUDE = 1e6  # bound on any magnitude, in its own unit (beyond it squares overflow)


def _number(key: str, value: Any) -> float:
    """A profile magnitude: finite, at most ``MAX_MAGNITUDE`` in size, and >= 0 unless ``key``
    is signed (:data:`SIGNED`)."""
    value = number(key, value, finite=True, nonneg=key not in SIGNED)
    if abs(value) > MAX_MAGNITUDE:
        raise ScenarioError(key, f"{value!r} is beyond any physical error; give at most "
                            f"{MAX_MAGNITUDE:g} in the key's unit")
    return value


def _check(profile: ErrorProfile) -> ErrorProfile:
    loc = profile.localisation
    if not 0 < loc.rate_hz <= 20.0:
        raise ScenarioError("localisation.rate_hz", f"must be in (0, 20] Hz (the control rate), "
                            f"got {loc.rate_hz!r}")
    if not loc.wander_tau_s > 0:
        raise ScenarioError("localisation.wander_tau_s", f"the wander's correlation time must be "
                            f"> 0 s, got {loc.wander_tau_s!r}")
    for key, val, top in (("localisation.latency_s", loc.latency_s, 1.0),
                          ("actuation.latency_s", profile.actuation.latency_s, 1.0)):
        if val > top:
            raise ScenarioError(key, f"must be at most {top} s, got {val!r}")
    for key in ("drive_gain_error", "brake_gain_error"):
        if getattr(profile.actuation, key) <= -1.0:
            raise ScenarioError(f"actuation.{key}", "must be above -1 (a fraction; -1 is no "
                                "force at all)")
    if profile.odometry.wheel_radius_error <= -1.0:
        raise ScenarioError("odometry.wheel_radius_error", "must be above -1 (a fraction)")
    for key in ("friction_front", "friction_rear"):
        if getattr(profile.vehicle, key) <= 0:
            raise ScenarioError(f"vehicle.{key}", "must be > 0 (a friction coefficient)")
    for key in ("slope_deg", "cross_slope_deg"):
        if abs(getattr(profile.road, key)) >= 30:
            raise ScenarioError(f"road.{key}", "must be within +-30 deg")
    return profile


def _sources(table: Any) -> tuple[tuple[str, Source | Assumed], ...]:
    """A ``[sources]`` table: per ``section.key``, a document (document, section, figure,
    derivation) or ``assumed = "reason"``."""
    if not isinstance(table, dict):
        raise ScenarioError("sources", f"must be a table [sources], got {table!r}")
    out = []
    for key, entry in table.items():
        section, _, name = key.partition(".")
        if section not in SECTIONS or name not in {f.name for f in
                                                   dataclasses.fields(SECTIONS[section])}:
            raise ScenarioError(f"sources.{key}", "names no magnitude; use section.key")
        if not isinstance(entry, dict):
            raise ScenarioError(f"sources.{key}", "must be a table")
        if set(entry) == {"assumed"} and isinstance(entry["assumed"], str):
            out.append((key, Assumed(entry["assumed"])))
        elif set(entry) == {"document", "section", "figure", "derivation"} and all(
                isinstance(v, str) for v in entry.values()):
            out.append((key, Source(**entry)))
        else:
            raise ScenarioError(f"sources.{key}", "give document, section, figure and "
                                "derivation (strings), or assumed = \"reason\"")
    return tuple(out)


def profile_from_dict(data: dict[str, Any], source: str = "<dict>",
                      name: str | None = None) -> ErrorProfile:
    """An :class:`ErrorProfile` from the TOML shape; unknown keys and bad values rejected."""
    allowed = set(SECTIONS) | {"name", "source", "sources"}
    for key in data:
        if key not in allowed:
            raise ScenarioError(key, f"unknown section in {source}; allowed: "
                                f"{', '.join(sorted(allowed))}")
    changes: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        if section not in data:
            continue
        table = data[section]
        if not isinstance(table, dict):
            raise ScenarioError(section, f"must be a table [{section}], got {table!r}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        values = {}
        for key, val in table.items():
            if key not in fields:
                raise ScenarioError(f"{section}.{key}", f"unknown key in {source}; allowed: "
                                    f"{', '.join(sorted(fields))}")
            if fields[key].type in ("bool", bool):
                if not isinstance(val, bool):
                    raise ScenarioError(f"{section}.{key}", f"must be true or false, got {val!r}")
                values[key] = val
            else:
                values[key] = _number(f"{section}.{key}", val)
        changes[section] = cls(**values)
    for key in ("name", "source"):
        if key in data:
            if not isinstance(data[key], str):
                raise ScenarioError(key, f"must be a string, got {data[key]!r}")
            changes[key] = data[key]
    if "sources" in data:
        changes["sources"] = _sources(data["sources"])
    changes.setdefault("name", name or (Path(source).stem if source != "<dict>" else "custom"))
    return _check(ErrorProfile(**changes))


# --------------------------------------------------------------------------- built-ins

def _apollo_kit_real() -> ErrorProfile:
    """The Apollo D-KIT's sensing and actuation, each magnitude from a document or marked
    assumed with its reason (:mod:`parksuite.sim.errors.sources`; never fitted to 0.057 m).

    - Localisation: 20 Hz fixes 20 ms old; the RTK figure of 1 cm RMS (the kit's class of
      unit) split into a white part (0.5 cm) and a wander correlated over 10 s (0.87 cm), so
      that their sum is 1 cm RMS; heading 0.25 deg; a slow bias walk of 1 mm/sqrt(s).
    - Odometry: the devkit's CAN reports, wheel speed at 0.001 m/s and steering angle in whole
      degrees; 0.01 m/s speed noise; a 1 % rolling-radius error.
    - Actuation: the steering command in whole degrees (the devkit's CAN); 0.05 s latency;
      per seed, a steering offset within +-0.5 deg, deadband up to 0.1 deg, backlash up to
      0.25 deg, drive and brake gains within +-5 %.
    - Start: planned from where the car stopped, as the paper ran it."""
    deg = math.pi / 180.0  # rad per degree
    return ErrorProfile(
        name="apollo-kit-real",
        localisation=Localisation(position_sigma_m=0.005, heading_sigma_rad=0.25 * deg,
                                  bias_walk_m_per_sqrt_s=0.001, rate_hz=20.0, latency_s=0.02,
                                  wander_sigma_m=0.0087, wander_tau_s=10.0),
        odometry=Odometry(speed_sigma_m_s=0.01, wheel_radius_error=0.01,
                          speed_step_m_s=0.001, steer_step_rad=1.0 * deg),
        actuation=Actuation(latency_s=0.05, steer_offset_rad=0.5 * deg,
                            steer_deadband_rad=0.1 * deg, steer_backlash_rad=0.25 * deg,
                            drive_gain_error=-0.05, brake_gain_error=0.05,
                            steer_command_step_rad=1.0 * deg, per_seed=True),
        start=StartErrors(replan=True),
        source="the kit's devkit CAN code and D-kit guide, its class of RTK GNSS/INS; "
               "sim/errors/sources.py",
        sources=tuple(BUILTIN_SOURCES["apollo-kit-real"].items()),
    )


def _apollo_kit_start_offset() -> ErrorProfile:
    """``apollo-kit-real`` with the old start error (no source): planned from the nominal start,
    the car placed off it by 0.05 m per axis and 1 deg, 1 sigma."""
    real = _apollo_kit_real()
    return dataclasses.replace(
        real, name="apollo-kit-start-offset",
        start=StartErrors(x_sigma_m=0.05, y_sigma_m=0.05, yaw_sigma_rad=0.0175, replan=False),
        sources=tuple(BUILTIN_SOURCES["apollo-kit-start-offset"].items()))


_BUILTINS = {"ideal": ErrorProfile, "apollo-kit-real": _apollo_kit_real,
             "apollo-kit-start-offset": _apollo_kit_start_offset}


def builtin_profiles() -> tuple[str, ...]:
    return tuple(_BUILTINS)


def load_profile(spec: str | None) -> ErrorProfile:
    """A built-in profile name or a TOML file (None: ``ideal``)."""
    if spec is None:
        return ErrorProfile()
    if spec in _BUILTINS:
        return _BUILTINS[spec]()
    path = Path(spec)
    if path.suffix != ".toml":
        raise ScenarioError("errors", f"unknown profile {spec!r}; use one of "
                            f"{', '.join(_BUILTINS)} or a path to a .toml file")
    data = read_toml(spec, "errors", what="profile FILE.toml")
    return profile_from_dict(data, source=str(path))


def is_builtin(spec: str | None) -> bool:
    return spec is None or spec in _BUILTINS
