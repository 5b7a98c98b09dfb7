"""Vehicle, parking slot, margins and scenario: frozen, validated parameter records.

Frame (docs/method.md, paper Fig. 2): x along the kerb, y away from it. The slot is the box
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
from dataclasses import dataclass, field

from parksuite.models.criteria import KERB_GAP_M, CriteriaConfig
from parksuite.models.input_error import ScenarioError, heading, short  # noqa: F401
from parksuite.models.paper_numbers import PAPER_CAR, PAPER_CAR_LENGTH_M
from parksuite.models.scene import Obstacle, ObstacleKind

MAX_COORD_M = 200.0  # start and goal within this distance of the slot's corner, m
NEIGHBOUR_HEIGHT_M = 1.0  # parked neighbours' body height at the paper car's scale, m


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
        Front-wheel steer-rate limit ``w_max``, rad/s (the paper gives none; see docs/method.md).
    wheel_radius, wheel_width : float
        Tyre radius and width, m.
    mass : float
        Kerb mass, kg.
    track : float
        Lateral distance between wheel centres on one axle, m (0: derived as width - wheel_width).
    max_accel : float
        Longitudinal acceleration limit used for the speed profile, m/s^2.
    front_overhang_clearance_m, rear_overhang_clearance_m, body_clearance_m : float
        Ground clearance of the front overhang (front axle to bumper), the rear overhang and
        the body between the axles, m; the tyres have none. An obstacle at least as tall as a
        part's clearance collides with it (:mod:`parksuite.planner.geometry.car_parts`). The paper
        car's are assumed, a saloon's within the usual ranges (bumper lower edges 0.20-0.35 m, sills
        0.13-0.20 m): bumpers 0.20 / 0.25 m, sills 0.14 m; a kerb of 0.15 m passes under both
        bumpers, never under a tyre.
    """

    wheelbase: float = PAPER_CAR["wheelbase_m"]
    front_overhang: float = PAPER_CAR["front_overhang_m"]
    rear_overhang: float = PAPER_CAR["rear_overhang_m"]
    width: float = PAPER_CAR["width_m"]
    max_steer: float = PAPER_CAR["max_steer_rad"]
    max_steer_rate: float = 1.0
    wheel_radius: float = 0.31
    wheel_width: float = 0.205
    mass: float = 1500.0
    track: float = 0.0
    max_accel: float = 1.0
    front_overhang_clearance_m: float = 0.20
    rear_overhang_clearance_m: float = 0.25
    body_clearance_m: float = 0.14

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
    neighbour_length: float = PAPER_CAR_LENGTH_M  # the neighbours are paper cars, m
    neighbour_width: float = PAPER_CAR["width_m"]
    kerb_depth: float = 0.15
    kerb_height: float = 0.15
    kerb: bool = True  # the slot has a kerb at y = 0
    # the kerb as a wall of the whole outline (the rule before the 2.5-D check): a kerb of any
    # height then collides with the bumpers too
    kerb_is_wall: bool = False


@dataclass(frozen=True)
class Margins:
    """Paper Fig. 2 margins, m: e1 rear end to slot rear line (goal), e2 car side to slot's
    lane-side line (goal), e3 car side to the slot line (start)."""

    e1: float = 0.25
    e2: float = 0.20
    e3: float = 0.30


@dataclass(frozen=True)
class Box:
    """Axis-aligned obstacle rectangle in the ground plane, m, of height ``height_m`` (m;
    infinite: as tall as anything) and a kind (:class:`parksuite.models.scene.ObstacleKind`)."""

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    height_m: float = math.inf
    kind: ObstacleKind = ObstacleKind.OBSTACLE

    @property
    def polygon(self) -> tuple[tuple[float, float], ...]:
        """The corners, counter-clockwise."""
        return ((self.xmin, self.ymin), (self.xmax, self.ymin), (self.xmax, self.ymax),
                (self.xmin, self.ymax))

    @property
    def pieces(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        return (self.polygon,)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return self.xmin, self.xmax, self.ymin, self.ymax

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind.value, "height_m": self.height_m,
                "polygon": [list(p) for p in self.polygon]}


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
    goal_yaw: float = 0.0  # heading at the goal, rad (0: along the kerb)
    # obstacles beyond the slot's own (the layout "slot") or the whole scene (layout "scene":
    # no slot, kerb or neighbours of the builder; start and goal given), in the internal frame
    extra_obstacles: tuple[Obstacle, ...] = ()
    layout: str = "slot"
    # where the internal frame's origin lies in the scenario's own frame, m: a scene is
    # re-centred on its goal (and turned to its heading), results reported back in its frame
    origin: tuple[float, float] = (0.0, 0.0)
    frame_yaw: float = 0.0  # the internal frame's heading in the scenario's own, rad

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

    def obstacles(self) -> tuple[Box | Obstacle, ...]:
        """Every obstacle, in the world (the internal frame): for the layout ``slot`` the kerb
        (where the slot has one) and the two parked neighbours as rectangles (m; mirrored
        y -> -y for a slot on the left), then the scenario's other obstacles; for ``scene``
        those alone."""
        if self.layout == "scene":
            return self.extra_obstacles
        s = self.slot
        reach = s.neighbour_length + 1.0
        kerb_h = math.inf if s.kerb_is_wall else s.kerb_height
        kerb = (Box("kerb", -reach, s.length + reach, -s.kerb_depth, 0.0, kerb_h,
                    ObstacleKind.KERB),) if s.kerb else ()
        parked_h = NEIGHBOUR_HEIGHT_M * self.vehicle.wheel_radius / 0.31
        boxes = (
            *kerb,
            Box("car_behind", -s.neighbour_length, 0.0, s.depth - s.neighbour_width, s.depth,
                parked_h, ObstacleKind.CAR),
            Box("car_ahead", s.length, s.length + s.neighbour_length,
                s.depth - s.neighbour_width, s.depth, parked_h, ObstacleKind.CAR),
        )
        if self.side == "left":
            boxes = tuple(dataclasses.replace(b, ymin=-b.ymax, ymax=-b.ymin) for b in boxes)
        return (*boxes, *self.extra_obstacles)

    @property
    def family_start(self) -> tuple[float, float]:
        """The start the margins derive (the paper's family), whatever ``start_xy`` says, m."""
        return dataclasses.replace(self, start_xy=None).start

    def recentred(self) -> Scenario:
        """A scene (layout ``scene``) moved and turned so that its goal is the origin of the
        internal frame, heading along +x; ``origin`` and ``frame_yaw`` keep where that frame
        lies in the scenario's own."""
        if self.layout != "scene" or self.goal_xy is None or self.start_xy is None:
            return self
        (gx, gy), th = self.goal_xy, self.goal_yaw
        x, y = self.start_xy
        if math.hypot(x - gx, y - gy) > MAX_COORD_M:  # said as given, before the move
            raise ScenarioError("start", f"({short(x)}, {short(y)}) lies over {MAX_COORD_M:g} "
                                f"m from the goal ({short(gx)}, {short(gy)}); a parking "
                                "manoeuvre starts within a few car lengths of it")
        c, s = math.cos(th), math.sin(th)

        def inward(p: tuple[float, float]) -> tuple[float, float]:
            dx, dy = p[0] - gx, p[1] - gy
            return (c * dx + s * dy, -s * dx + c * dy)
        ox, oy = self.in_own_frame(gx, gy)
        return dataclasses.replace(
            self, origin=(ox, oy), frame_yaw=self.frame_yaw + th, goal_xy=(0.0, 0.0),
            goal_yaw=0.0, start_xy=inward(self.start_xy), start_yaw=self.start_yaw - th,
            extra_obstacles=tuple(o.mapped(inward) for o in self.extra_obstacles))

    def in_own_frame(self, x: float, y: float) -> tuple[float, float]:
        """A point of the internal frame in the scenario's own frame, m."""
        c, s = math.cos(self.frame_yaw), math.sin(self.frame_yaw)
        return self.origin[0] + c * x - s * y, self.origin[1] + s * x + c * y

    def yaw_in_own_frame(self, yaw: float) -> float:
        """A heading of the internal frame in the scenario's own frame, rad."""
        return yaw + self.frame_yaw

    def with_start(self, start: tuple[float, float], yaw: float | None = None) -> Scenario:
        """Copy with another start (and heading, rad), validated."""
        out = dataclasses.replace(self, start_xy=(float(start[0]), float(start[1])),
                                  start_yaw=self.start_yaw if yaw is None
                                  else heading("start_yaw", yaw))
        validate(out)
        return out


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
    for label, yaw in (("start_yaw", sc.start_yaw), ("goal_yaw", sc.goal_yaw)):
        if not math.isfinite(yaw):
            raise ScenarioError(label, f"must be a finite heading in rad, got {short(yaw)}")
    if sc.layout not in ("slot", "scene"):
        raise ScenarioError("layout", f"must be \"slot\" or \"scene\", got {sc.layout!r}")
    if sc.layout == "scene" and (sc.start_xy is None or sc.goal_xy is None):
        raise ScenarioError("start" if sc.start_xy is None else "goal",
                            "a scene (layout \"scene\") must give its start and goal")
    if sc.layout == "scene" and not sc.extra_obstacles:
        raise ScenarioError("obstacles", "a scene (layout \"scene\") needs at least one "
                            "obstacle: add an [[obstacles]] table with a polygon")
    for label, pt in (("start", sc.start), ("goal", sc.goal)):
        if len(pt) != 2 or not all(math.isfinite(c) for c in pt):
            raise ScenarioError(label, "must be two finite numbers [x, y] in m, got "
                                f"({', '.join(short(c) for c in pt)})")
        if max(abs(c) for c in pt) > MAX_COORD_M:
            raise ScenarioError(label, f"({', '.join(short(c) for c in pt)}) lies over "
                                f"{MAX_COORD_M:g} m from the slot; a parking manoeuvre starts "
                                "within a few car lengths of it")
    for k, ob in enumerate(sc.extra_obstacles):
        far = max(abs(c) for p in ob.polygon for c in p)
        if far > 10 * MAX_COORD_M:
            raise ScenarioError(f"obstacles[{k}]", f"{ob.name} lies {far:.0f} m from the "
                                "goal; give the scene's obstacles around its slot")
    if sc.layout == "scene":
        return sc
    (x1, y1), (x2, y2) = sc.start, sc.goal
    if 0.0 <= x1 <= s.length and 0.0 <= y1 <= s.depth:
        raise ScenarioError("start", f"({x1}, {y1}) lies inside the slot; the start must be in "
                            f"the lane, y > {s.depth} m")
    if not (0.0 < x2 < s.length and 0.0 < y2 < s.depth):
        raise ScenarioError("goal", f"({x2}, {y2}) lies outside the slot "
                            f"[0, {s.length}] x [0, {s.depth}] m")
    return sc


