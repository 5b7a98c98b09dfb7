"""Vehicle, parking slot, margins and scenario: frozen, validated parameter records.

Frame (SPEC.md, paper Fig. 2): x along the kerb, y away from it. The slot is the box
x in [0, slot.length], y in [0, slot.depth]; the lane is y > slot.depth; the kerb is at y = 0.
The reference point is the centre of the rear axle; the car faces +x (yaw 0) at start and goal
and reverses from the start P1 in the lane to the goal P2 in the slot.

Start and goal, when a scenario does not give them, follow the margins of paper Fig. 2:

- goal  x2 = rear_overhang + e1            (rear end e1 ahead of the slot's rear line)
- goal  y2 = depth - e2 - width / 2        (lane side e2 inside the slot's lane-side line)
- start y1 = depth + e3 + width / 2        (kerb side e3 beyond the slot's lane-side line)
- start x1 = length + rear_overhang + e1   (rear end e1 ahead of the slot's front line)

The paper states no rule for x1; the last line is this project's (it gives 8.20 m for the paper
car, inside the paper's feasible range 8.01-8.41 m) and is documented as such.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from models.criteria import KERB_GAP_M, CriteriaConfig, CriteriaError, criteria_from_dict

MAX_COORD_M = 200.0  # start and goal within this distance of the slot's corner, m


class ScenarioError(ValueError):
    """Bad scenario input. ``str(err)`` is one line naming the field and the fix."""

    def __init__(self, field_name: str, message: str) -> None:
        self.field = field_name
        super().__init__(f"{field_name}: {message}")


@dataclass(frozen=True)
class Vehicle:
    """Car geometry and limits (SI units).

    Attributes
    ----------
    wheelbase : float
        Rear-axle to front-axle distance ``l``, m.
    front_overhang : float
        Front axle to front bumper ``l_f``, m.
    rear_overhang : float
        Rear axle to rear bumper ``l_r``, m.
    width : float
        Body width ``W``, m.
    max_steer : float
        Front-wheel (bicycle) steer limit ``delta_max``, rad.
    max_steer_rate : float
        Front-wheel steer-rate limit ``w_max``, rad/s (the paper gives none; see SPEC.md).
    wheel_radius, wheel_width : float
        Tyre radius and width, m.
    mass : float
        Kerb mass, kg.
    track : float
        Lateral distance between wheel centres on one axle, m (0: derived as width - wheel_width).
    max_accel : float
        Longitudinal acceleration limit used for the speed profile, m/s^2.
    """

    wheelbase: float = 2.6
    front_overhang: float = 0.75
    rear_overhang: float = 0.95
    width: float = 1.64
    max_steer: float = 0.5546
    max_steer_rate: float = 1.0
    wheel_radius: float = 0.31
    wheel_width: float = 0.205
    mass: float = 1500.0
    track: float = 0.0
    max_accel: float = 1.0

    @property
    def length(self) -> float:
        """Overall length l_f + l + l_r, m."""
        return self.front_overhang + self.wheelbase + self.rear_overhang

    @property
    def track_width(self) -> float:
        """Wheel-centre track, m."""
        return self.track if self.track > 0 else self.width - self.wheel_width

    @property
    def kappa_limit(self) -> float:
        """Largest path curvature the car can follow, tan(delta_max) / l, 1/m."""
        return math.tan(self.max_steer) / self.wheelbase


@dataclass(frozen=True)
class Slot:
    """Parallel slot and its neighbours (m).

    ``neighbour_length`` x ``neighbour_width`` are the parked cars behind (x < 0) and ahead
    (x > length). They stand flush with the slot's ends and with its lane-side line (the worst
    case the paper's slot-line constraint allows); ``kerb_depth`` is the kerb block below y = 0.
    ``kerb = false`` is a slot without a kerb (a marked bay beside a flat verge): no kerb block,
    and GB/T 41630-2022's lateral criterion measures to the neighbours' side line instead.
    """

    length: float = 7.0
    depth: float = 2.5
    neighbour_length: float = 4.30
    neighbour_width: float = 1.64
    kerb_depth: float = 0.15
    kerb_height: float = 0.15
    kerb: bool = True  # the slot has a kerb at y = 0


@dataclass(frozen=True)
class Margins:
    """Paper Fig. 2 margins, m: e1 rear end to slot rear line (goal), e2 car side to slot's
    lane-side line (goal), e3 car side to the slot line (start)."""

    e1: float = 0.25
    e2: float = 0.20
    e3: float = 0.30


@dataclass(frozen=True)
class Box:
    """Axis-aligned obstacle rectangle in the ground plane, m."""

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float


@dataclass(frozen=True)
class Scenario:
    """One parking problem. ``start``/``goal`` of None are derived from the margins."""

    name: str = "paper"
    vehicle: Vehicle = field(default_factory=Vehicle)
    slot: Slot = field(default_factory=Slot)
    margins: Margins = field(default_factory=Margins)
    start_xy: tuple[float, float] | None = None
    goal_xy: tuple[float, float] | None = None
    start_yaw: float = 0.0  # heading at the start (where the car stopped), rad
    speed: float = -1.0  # reference speed, m/s (negative: reversing)
    criteria: CriteriaConfig = field(default_factory=CriteriaConfig)
    side: str = "right"  # the slot on the car's right (the frame above), or "left": y -> -y

    @property
    def mirror(self) -> float:
        """+1 for a slot on the right, -1 on the left (the mirror image y -> -y of the scene:
        the kerb at y = 0, the slot at -depth < y < 0, the lane at y < -depth)."""
        return -1.0 if self.side == "left" else 1.0

    @property
    def canonical(self) -> Scenario:
        """The same scenario with the slot on the right: the frame that :attr:`start`,
        :attr:`goal` and the planners work in (a left-side run mirrors their results)."""
        return self if self.side == "right" else dataclasses.replace(self, side="right")

    @property
    def goal(self) -> tuple[float, float]:
        """Rear-axle goal P2, m (see :attr:`goal_source`)."""
        if self.goal_xy is not None:
            return self.goal_xy
        return self._derived_goal()[0]

    @property
    def goal_source(self) -> str:
        """Where the goal comes from: ``given`` (the scenario's own), ``margins`` (paper
        Fig. 2) or ``kerb_gap`` (a short or shallow slot, where the margins would put the car
        against the kerb or outside the slot: see :meth:`_derived_goal`)."""
        return "given" if self.goal_xy is not None else self._derived_goal()[1]

    def _derived_goal(self) -> tuple[tuple[float, float], str]:
        """The margins' goal where it leaves the car inside the slot, its kerb-side tyres at
        least GB/T 41630-2022's 0.05 m from the kerb and its front end at least ``e1`` inside
        the slot's front line; otherwise the goal from the verdicts' kerb-gap criterion: the
        car centred across the slot depth with its tyre gap clamped to [0.05, 0.35] m (and the
        car kept inside the depth), and centred along the slot where the front end would not
        clear by ``e1``."""
        v, s, e = self.vehicle, self.slot, self.margins
        x2, y2 = v.rear_overhang + e.e1, s.depth - e.e2 - v.width / 2
        tyre = v.track_width / 2 + v.wheel_width / 2  # axle line to the tyre's outer edge, m
        front_gap = s.length - (x2 + v.wheelbase + v.front_overhang)
        fits = (y2 - tyre >= KERB_GAP_M[0] and y2 - v.width / 2 >= 0.0
                and y2 + v.width / 2 <= s.depth and front_gap >= e.e1)
        if fits:
            return (x2, y2), "margins"
        lo, hi = KERB_GAP_M
        y = tyre + min(max(s.depth / 2 - tyre, lo), hi)
        y = min(y, s.depth - v.width / 2)
        x = x2 if front_gap >= e.e1 else (s.length - v.length) / 2 + v.rear_overhang
        return (x, y), "kerb_gap"

    @property
    def start(self) -> tuple[float, float]:
        """Rear-axle start P1, m."""
        if self.start_xy is not None:
            return self.start_xy
        v, s, e = self.vehicle, self.slot, self.margins
        return (s.length + v.rear_overhang + e.e1, s.depth + e.e3 + v.width / 2)

    def obstacles(self) -> tuple[Box, ...]:
        """Kerb (where the slot has one) and the two parked neighbours as rectangles (m), in
        the world: mirrored (y -> -y) for a slot on the left."""
        s = self.slot
        reach = s.neighbour_length + 1.0
        kerb = (Box("kerb", -reach, s.length + reach, -s.kerb_depth, 0.0),) if s.kerb else ()
        boxes = (
            *kerb,
            Box("car_behind", -s.neighbour_length, 0.0, s.depth - s.neighbour_width, s.depth),
            Box("car_ahead", s.length, s.length + s.neighbour_length,
                s.depth - s.neighbour_width, s.depth),
        )
        if self.side == "left":
            boxes = tuple(dataclasses.replace(b, ymin=-b.ymax, ymax=-b.ymin) for b in boxes)
        return boxes

    @property
    def family_start(self) -> tuple[float, float]:
        """The start the margins derive (the paper's family), whatever ``start_xy`` says, m."""
        return dataclasses.replace(self, start_xy=None).start

    def with_start(self, start: tuple[float, float], yaw: float | None = None) -> Scenario:
        """Copy with another start (and heading, rad), validated."""
        out = dataclasses.replace(self, start_xy=(float(start[0]), float(start[1])),
                                  start_yaw=self.start_yaw if yaw is None else float(yaw))
        validate(out)
        return out


# --------------------------------------------------------------------------- built-ins

# The paper's goal (paper Fig. 2 margins) leaves the kerb-side tyres far from the kerb, so
# GB/T 41630-2022's kerb gap fails by the paper's own design: shown, not required.
def _kerb_note(vehicle: Vehicle, goal_y: float) -> str:
    gap = goal_y - vehicle.track_width / 2 - vehicle.wheel_width / 2  # kerb-side tyre edge, m
    return (f"kerb gap not required: the paper's goal margins (e2 from the slot's lane-side "
            f"line) put the kerb-side tyres {gap:.2f} m from the kerb, beyond GB/T "
            f"41630-2022's 0.35 m, by design")


def _paper() -> Scenario:
    return Scenario(name="paper", start_xy=(8.05, 3.60), goal_xy=(1.20, 1.48),
                    criteria=CriteriaConfig(kerb_gap=False, note=_kerb_note(Vehicle(), 1.48)))


def _apollo_kit() -> Scenario:
    # Apollo D-KIT (paper section 5.2): 1.43 m x 0.89 m. Wheelbase, overhangs and steer limit are
    # not published in the paper; these are this project's choices: a wheelbase of 0.85 m (59 % of
    # the length, the paper car's ratio is 60 %) and overhangs split 0.30 front / 0.28 rear; a
    # steer limit of 0.60 rad (34 deg), usual for small Ackermann platforms. Margins scale with the
    # slot depth (1.5 / 2.5 = 0.6) of the paper's 0.25 / 0.20 / 0.30 m.
    vehicle = Vehicle(
        wheelbase=0.85, front_overhang=0.30, rear_overhang=0.28, width=0.89,
        max_steer=0.60, max_steer_rate=1.5, wheel_radius=0.16, wheel_width=0.10,
        mass=300.0, max_accel=0.5,
    )
    slot = Slot(length=3.0, depth=1.5, neighbour_length=1.43, neighbour_width=0.89,
                kerb_depth=0.10, kerb_height=0.10)
    sc = Scenario(name="apollo-kit", vehicle=vehicle, slot=slot,
                  margins=Margins(e1=0.15, e2=0.12, e3=0.18), speed=-0.5)
    return dataclasses.replace(sc, criteria=CriteriaConfig(
        kerb_gap=False, note=_kerb_note(vehicle, sc.goal[1])))


def _max_vehicle() -> Scenario:
    # Paper Fig. 17: the paper car stretched to 4.45 m x 1.84 m. Wheelbase and steer limit are
    # kept; the extra 0.15 m of length goes to the overhangs in proportion to their size.
    base = Vehicle()
    extra = 4.45 - base.length
    share = base.front_overhang / (base.front_overhang + base.rear_overhang)
    vehicle = dataclasses.replace(
        base, width=1.84,
        front_overhang=base.front_overhang + extra * share,
        rear_overhang=base.rear_overhang + extra * (1 - share),
    )
    return Scenario(name="max-vehicle", vehicle=vehicle, start_xy=(8.05, 3.60),
                    goal_xy=(1.20, 1.48),
                    criteria=CriteriaConfig(kerb_gap=False, note=_kerb_note(vehicle, 1.48)))


# Stops outside the paper's feasible start window (``parksuite plan --scan-start``: paper car
# 7.907-8.419 m at y = 3.60 m, Apollo kit 3.168-3.864 m at y = 2.125 m): the planner adds an
# approach. "far": 4 m past the window (scaled by length for the kit); "behind": the rear axle
# beside the middle of the car parked behind the slot, so the car must pull forward first.
FAR_PAST_WINDOW_M = 4.0  # paper car; x L / 4.30 m for another car


def _paper_far() -> Scenario:
    return dataclasses.replace(_paper(), name="paper-far",
                               start_xy=(8.419 + FAR_PAST_WINDOW_M, 3.60))


def _paper_behind() -> Scenario:
    sc = _paper()
    return dataclasses.replace(sc, name="paper-behind",
                               start_xy=(-sc.slot.neighbour_length / 2, 3.60))


def _apollo_kit_far() -> Scenario:
    sc = _apollo_kit()
    far = FAR_PAST_WINDOW_M * sc.vehicle.length / 4.30
    return dataclasses.replace(sc, name="apollo-kit-far", start_xy=(3.864 + far, sc.start[1]))


def _apollo_kit_behind() -> Scenario:
    sc = _apollo_kit()
    return dataclasses.replace(sc, name="apollo-kit-behind",
                               start_xy=(-sc.slot.neighbour_length / 2, sc.start[1]))


_BUILTINS = {"paper": _paper, "apollo-kit": _apollo_kit, "max-vehicle": _max_vehicle,
             "paper-far": _paper_far, "paper-behind": _paper_behind,
             "apollo-kit-far": _apollo_kit_far, "apollo-kit-behind": _apollo_kit_behind}


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in scenarios."""
    return tuple(_BUILTINS)


def get_scenario(name: str) -> Scenario:
    """A built-in scenario by name."""
    try:
        return _BUILTINS[name]()
    except KeyError:
        raise ScenarioError(
            "scenario", f"unknown scenario {name!r}; use one of {', '.join(_BUILTINS)} "
            "or a path to a .toml file") from None


# --------------------------------------------------------------------------- validation

def _check_positive(field_name: str, value: float) -> None:
    if not math.isfinite(value) or value <= 0:
        raise ScenarioError(field_name, f"must be a positive finite number, got {value!r}")


def validate(sc: Scenario) -> Scenario:
    """Raise ScenarioError naming the first bad field; return ``sc`` unchanged if sound."""
    v, s, e = sc.vehicle, sc.slot, sc.margins
    for f in dataclasses.fields(Vehicle):
        if f.name != "track":
            _check_positive(f"vehicle.{f.name}", getattr(v, f.name))
    if not math.isfinite(v.track) or v.track < 0:
        raise ScenarioError("vehicle.track", "must be >= 0 (0 derives it from the width)")
    if v.max_steer >= math.pi / 2:
        raise ScenarioError("vehicle.max_steer", f"must be below pi/2 rad, got {v.max_steer}")
    for f in dataclasses.fields(Slot):
        if f.type in (bool, "bool"):
            if not isinstance(getattr(s, f.name), bool):
                raise ScenarioError(f"slot.{f.name}", "must be true or false")
            continue
        _check_positive(f"slot.{f.name}", getattr(s, f.name))
    for f in dataclasses.fields(Margins):
        val = getattr(e, f.name)
        if not math.isfinite(val) or val < 0:
            raise ScenarioError(f"margins.{f.name}", f"must be a finite number >= 0, got {val!r}")
    if s.length < v.length:
        raise ScenarioError("slot.length", f"{s.length} m is shorter than the car "
                            f"({v.length:.3f} m); lengthen the slot or shorten the car")
    if s.depth < v.width:
        raise ScenarioError("slot.depth", f"{s.depth} m is narrower than the car "
                            f"({v.width:.3f} m); widen the slot or narrow the car")
    if sc.side not in ("right", "left"):
        raise ScenarioError("side", f"must be \"right\" (the slot on the car's right) or "
                            f"\"left\", got {sc.side!r}")
    if not math.isfinite(sc.speed) or sc.speed >= 0:
        raise ScenarioError("speed", f"must be negative (reversing), m/s; got {sc.speed!r}")
    for label, pt in (("start", sc.start), ("goal", sc.goal)):
        if len(pt) != 2 or not all(math.isfinite(c) for c in pt):
            raise ScenarioError(label, f"must be two finite numbers [x, y] in m, got {pt!r}")
        if max(abs(c) for c in pt) > MAX_COORD_M:
            raise ScenarioError(label, f"{pt!r} lies over {MAX_COORD_M:g} m from the slot; a "
                                "parking manoeuvre starts within a few car lengths of it")
    (x1, y1), (x2, y2) = sc.start, sc.goal
    if 0.0 <= x1 <= s.length and 0.0 <= y1 <= s.depth:
        raise ScenarioError("start", f"({x1}, {y1}) lies inside the slot; the start must be in "
                            f"the lane, y > {s.depth} m")
    if not math.isfinite(sc.start_yaw) or abs(sc.start_yaw) >= math.pi / 2:
        raise ScenarioError("start_yaw", f"must be a finite heading within (-pi/2, pi/2) rad "
                            f"of the lane, got {sc.start_yaw!r}")
    if not (0.0 < x2 < s.length and 0.0 < y2 < s.depth):
        raise ScenarioError("goal", f"({x2}, {y2}) lies outside the slot "
                            f"[0, {s.length}] x [0, {s.depth}] m")
    return sc


# --------------------------------------------------------------------------- TOML files

_TOP_KEYS = {"base", "name", "start", "start_yaw", "goal", "speed", "vehicle", "slot",
             "margins", "criteria", "side"}
_SECTIONS = {"vehicle": Vehicle, "slot": Slot, "margins": Margins}


def _number(field_name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(field_name, f"must be a number, got {type(value).__name__} "
                            f"{value!r}")
    return float(value)


def _flag(field_name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(field_name, f"must be true or false, got {value!r}")
    return value


def _point(field_name: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(field_name, f"must be a list [x, y] in metres, got {value!r}")
    return (_number(f"{field_name}[0]", value[0]), _number(f"{field_name}[1]", value[1]))


def _section_changes(sc: Scenario, data: dict[str, Any]) -> dict[str, Any]:
    """The vehicle, slot and margins tables of ``data`` applied to ``sc``'s records."""
    changes: dict[str, Any] = {}
    for section, cls in _SECTIONS.items():
        if section not in data:
            continue
        table = data[section]
        if not isinstance(table, dict):
            raise ScenarioError(section, f"must be a table [{section}], got {table!r}")
        allowed = {f.name for f in dataclasses.fields(cls)}
        bad = set(table) - allowed
        if bad:
            key = sorted(bad)[0]
            raise ScenarioError(f"{section}.{key}", f"unknown key; allowed: "
                                f"{', '.join(sorted(allowed))}")
        kinds = {f.name: f.type for f in dataclasses.fields(cls)}
        values = {k: _flag(f"{section}.{k}", val) if kinds[k] in (bool, "bool")
                  else _number(f"{section}.{k}", val) for k, val in table.items()}
        changes[section] = dataclasses.replace(getattr(sc, section), **values)
    return changes


def with_overrides(sc: Scenario, data: dict[str, Any]) -> Scenario:
    """``sc`` with ``{"vehicle": {...}, "slot": {...}, "margins": {...}}`` applied, validated;
    a changed car or slot re-derives the start and goal (as in a TOML file)."""
    bad = set(data) - set(_SECTIONS)
    if bad:
        key = sorted(bad)[0]
        raise ScenarioError(key, f"unknown section; allowed: {', '.join(sorted(_SECTIONS))}")
    changes = _section_changes(sc, data)
    if changes:
        changes.update(start_xy=None, goal_xy=None)
    return validate(dataclasses.replace(sc, **changes))


def scenario_from_dict(data: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Build a scenario from the TOML shape: a ``base`` built-in plus overrides."""
    unknown = set(data) - _TOP_KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise ScenarioError(key, f"unknown key in {source}; allowed: "
                            f"{', '.join(sorted(_TOP_KEYS))}")
    if "base" not in data:
        raise ScenarioError("base", f"missing in {source}; add base = \"paper\" (or "
                            f"{', '.join(_BUILTINS)})")
    if not isinstance(data["base"], str):
        raise ScenarioError("base", f"must be a string, got {data['base']!r}")
    sc = get_scenario(data["base"])
    changes: dict[str, Any] = _section_changes(sc, data)
    if "name" in data:
        if not isinstance(data["name"], str):
            raise ScenarioError("name", f"must be a string, got {data['name']!r}")
        changes["name"] = data["name"]
    else:
        changes["name"] = Path(source).stem if source != "<dict>" else sc.name
    if "speed" in data:
        changes["speed"] = _number("speed", data["speed"])
    if "start_yaw" in data:
        changes["start_yaw"] = _number("start_yaw", data["start_yaw"])
    if "side" in data:
        changes["side"] = data["side"]
    if "criteria" in data:
        try:
            changes["criteria"] = criteria_from_dict(data["criteria"], source, sc.criteria)
        except CriteriaError as exc:
            key, _, msg = str(exc).partition(": ")
            raise ScenarioError(key, msg) from None
    # A changed car or slot re-derives start/goal unless the file gives them.
    geometry_changed = any(k in data for k in _SECTIONS)
    changes["start_xy"] = _point("start", data["start"]) if "start" in data else (
        None if geometry_changed else sc.start_xy)
    changes["goal_xy"] = _point("goal", data["goal"]) if "goal" in data else (
        None if geometry_changed else sc.goal_xy)
    return validate(dataclasses.replace(sc, **changes))


def load_scenario(spec: str) -> Scenario:
    """A built-in name, or a path to a TOML scenario file."""
    if spec in _BUILTINS:
        return validate(get_scenario(spec))
    path = Path(spec)
    if path.suffix != ".toml":
        get_scenario(spec)  # raises the 'unknown scenario' error
    if not path.is_file():
        raise ScenarioError("scenario", f"file {spec!r} not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("scenario", f"{spec} is not valid TOML ({exc})") from None
    return scenario_from_dict(data, source=str(path))
