"""The front tyres turned: whether they clear every obstacle while the wheels turn on the spot
(steering at standstill), and at each pose of a path at that pose's steering angle.

Where a manoeuvre's curvature steps (at a cusp, or where a segment could not be smoothed), the
trackers stop and turn the wheels to the next segment's curvature before they move
(:mod:`parksuite.sim.cusps`), as production park assists do. A turned tyre sticks out of the car's
outline: at the paper car's lock (0.64 rad on the inner wheel) MuJoCo's ellipsoid tyre reaches
sqrt((r sin a)^2 + (b cos a)^2) = 0.20 m sideways from its centre, against b = 0.10 m straight,
and a tyre's outer edge is the outline's side. So a car standing within 0.10 m of a wall
beside its front axle touches it when it steers to lock there (MuJoCo: at 0.100 m, not at
0.105 m; tested), and TPCAP case 5 did, with 0.026 m of body clearance and 2.7 mm of tracking
error. The footprint checks of the planners (:mod:`parksuite.planner.geometry.car_parts`) hold the
tyres straight; this module checks them turned.

Each front tyre is the ground-plane outline of MuJoCo's ellipsoid tyre at its widest (semi-axes
the wheel radius r and half the tyre width b) covered by an octagon: the rectangle
|x| <= r, |y| <= b with its corners cut by the ellipse's tangents at 45 deg in its own scaled
frame, |x| / r + |y| / b <= sqrt(2). The octagon lies at most 0.018 m outside the ellipse
sideways at the paper car's lock, where the rectangle's corner lies 0.064 m outside. It turns
about its wheel centre by the wheel's Ackermann angle
(:func:`parksuite.models.ackermann.ackermann`). The sweep from one bicycle angle to another is
sampled every ``SWEEP_STEP_RAD`` and each sample grown by the most a tyre point moves between
samples, 2 rho sin(step / 4) for the octagon's farthest vertex rho and the wheels' largest angle
step: so every point of the real sweep is within that of some sample. Tyres touch every obstacle,
whatever its height (their ground clearance is 0). The distance is the exact one of convex
polygons, the octagon to each convex piece of each obstacle, in a compiled loop
(:func:`parksuite.planner.geometry.kernels.nearest_piece`; it agrees with shapely's distance to
the whole polygon to rounding, tested).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from parksuite.models import Vehicle
from parksuite.models.ackermann import ackermann_many
from parksuite.models.deferred import Deferred
from parksuite.planner.arcs import Arc, Pose, chain_end

kernels = Deferred("parksuite.planner.geometry.kernels")  # numba: 0.4 s; only a tyre check needs it

SWEEP_STEP_RAD = 0.02  # spacing of the sampled bicycle angles, rad
_CUT = math.sqrt(2.0) - 1.0  # where the octagon's cut meets the rectangle's side, a share


def tyre_octagon(vehicle: Vehicle) -> np.ndarray:
    """The tyre's octagon (8, 2) in its own frame (x along the wheel), m, counter-clockwise."""
    r, b = vehicle.wheel_radius, vehicle.wheel_width / 2.0
    return np.array([(r, -_CUT * b), (r, _CUT * b), (_CUT * r, b), (-_CUT * r, b),
                     (-r, _CUT * b), (-r, -_CUT * b), (-_CUT * r, -b), (_CUT * r, -b)])


@functools.lru_cache(maxsize=64)
def _pieces(obstacles: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                       tuple[str, ...]]:
    """Every obstacle's convex pieces for :func:`parksuite.planner.geometry.kernels.nearest_piece`:
    their vertices (p, v, 2, m, padded), vertex counts, bounding boxes' lower and upper
    corners (p, 2, m), and the name of each piece's obstacle."""
    pieces = [(np.asarray(piece, dtype=float), o.name) for o in obstacles for piece in o.pieces]
    width = max(len(v) for v, _ in pieces)
    verts = np.zeros((len(pieces), width, 2))
    for j, (v, _) in enumerate(pieces):
        verts[j, :len(v)] = v
    return (verts, np.array([len(v) for v, _ in pieces], dtype=np.int64),
            np.array([v.min(axis=0) for v, _ in pieces]),
            np.array([v.max(axis=0) for v, _ in pieces]), tuple(name for _, name in pieces))


def front_tyres(vehicle: Vehicle, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
                delta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The front tyres' frames (centre x, y in m; heading in rad) of the car at rear-axle
    poses ``x, y, yaw`` with bicycle angles ``delta`` (rad): the left tyre's then the right's
    at each pose, interleaved."""
    c, s = np.cos(yaw), np.sin(yaw)
    half, wb = vehicle.track_width / 2.0, vehicle.wheelbase
    left, right = ackermann_many(delta, wb, vehicle.track_width)
    out = []
    for lat, angle in ((half, left), (-half, right)):
        out.append((x + wb * c - lat * s, y + wb * s + lat * c, yaw + angle))
    return tuple(np.stack([a, b], axis=1).ravel() for a, b in zip(*out, strict=True))


def tyre_frames(vehicle: Vehicle, pose: Pose, delta0: float, delta1: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`front_tyres` over the sweep of the bicycle angle from ``delta0`` to
    ``delta1`` (rad) at rear-axle ``pose``, sampled every ``SWEEP_STEP_RAD``, both ends
    included."""
    n = max(2, int(math.ceil(abs(delta1 - delta0) / SWEEP_STEP_RAD)) + 1)
    ones = np.ones(n)
    return front_tyres(vehicle, pose[0] * ones, pose[1] * ones, pose[2] * ones,
                       np.linspace(delta0, delta1, n))


def _tyres_clearance(vehicle: Vehicle, obstacles: tuple, x: np.ndarray, y: np.ndarray,
                     yaw: np.ndarray, error_m: float, cutoff_m: float) -> tuple[float, str]:
    """The tyres' octagons in frames ``x, y, yaw``: their smallest distance to the obstacles
    less ``error_m`` (at most ``cutoff_m``), and the nearest one's name."""
    if not obstacles:
        return cutoff_m, "none"
    verts, counts, lo, hi, names = _pieces(obstacles)
    octagon = tyre_octagon(vehicle)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    ox, oy = octagon[None, :, 0], octagon[None, :, 1]
    dist, piece = kernels.nearest_piece(x[:, None] + ox * c - oy * s, y[:, None] + ox * s + oy * c,
                                        verts, counts, lo, hi, cutoff_m + error_m)
    k = int(np.argmin(dist))
    if piece[k] < 0:
        return cutoff_m, "none"
    return min(float(dist[k]) - error_m, cutoff_m), names[int(piece[k])]


def sweep_clearance(vehicle: Vehicle, obstacles: Sequence, pose: Pose, delta0: float,
                    delta1: float, cutoff_m: float = 1.0) -> tuple[float, str]:
    """A lower bound on the front tyres' distance to the obstacles (m, at most ``cutoff_m``;
    0 or less where they touch) while the wheels turn from ``delta0`` to ``delta1`` (rad) at
    rear-axle ``pose``, and the nearest obstacle's name (``"none"`` beyond the cut-off): the
    sampled octagons' smallest distance less the sampling's error."""
    x, y, yaw = tyre_frames(vehicle, pose, delta0, delta1)
    # the most a tyre point moves between two samples (the wheels' own angle steps; the
    # inner wheel turns up to 1.3-1.6x the bicycle angle), m
    step = max(float(np.abs(np.diff(yaw[0::2])).max()), float(np.abs(np.diff(yaw[1::2])).max()))
    octagon = tyre_octagon(vehicle)
    error = 2.0 * float(np.hypot(octagon[:, 0], octagon[:, 1]).max()) * math.sin(step / 4.0)
    return _tyres_clearance(vehicle, tuple(obstacles), x, y, yaw, error, cutoff_m)


def path_tyre_clearance(vehicle: Vehicle, obstacles: Sequence, path,
                        cutoff_m: float = 1.0) -> tuple[float, str]:
    """The front tyres' smallest distance to the obstacles (m, at most ``cutoff_m``) at every
    sampled pose of ``path`` (a :class:`parksuite.planner.path.Path`), turned to its curvature's
    angle, and the nearest obstacle: the moving counterpart of :func:`sweep_clearance`,
    exact at the samples as the plan's own clearance is."""
    x, y, yaw = front_tyres(vehicle, path.x, path.y, path.yaw,
                            np.arctan(vehicle.wheelbase * path.kappa))
    return _tyres_clearance(vehicle, tuple(obstacles), x, y, yaw, 0.0, cutoff_m)


def sweep_blocked(vehicle: Vehicle, obstacles: Sequence, pose: Pose, delta0: float,
                  delta1: float, margin: float = 0.0) -> str | None:
    """The obstacle a front tyre comes within ``margin`` (m) of while the wheels turn from
    ``delta0`` to ``delta1`` (rad) at ``pose`` (:func:`sweep_clearance`); None where the
    sweep keeps it."""
    clr, name = sweep_clearance(vehicle, obstacles, pose, delta0, delta1,
                                cutoff_m=max(margin, 0.0) + 0.01)
    return name if clr < margin else None


def steer_angle(vehicle: Vehicle, kappa: float) -> float:
    """The bicycle angle of curvature ``kappa`` (1/m), rad."""
    return math.atan(vehicle.wheelbase * kappa)


Stop = tuple[Pose, float, float]  # where the car steers at standstill: pose, from, to (rad)


def arc_stops(vehicle: Vehicle, start: Pose, arcs: Sequence[Arc],
              steer0: float = 0.0) -> list[Stop]:
    """Where a manoeuvre of arcs from ``start`` steers at standstill: at the start from
    ``steer0`` (rad) to the first arc's angle, and wherever the curvature steps between two
    arcs (a cusp, or a step the smoother may or may not remove: checked either way)."""
    out: list[Stop] = []
    pose, delta = start, steer0
    for a in arcs:
        target = steer_angle(vehicle, a.kappa)
        if target != delta:
            out.append((pose, delta, target))
        pose, delta = chain_end(pose, [a]), target
    return out


def segment_stops(vehicle: Vehicle, segments: Sequence, steer0: float = 0.0) -> list[Stop]:
    """Where a plan's driving segments (:class:`parksuite.planner.segments.Segment`) steer at
    standstill as the trackers drive them (:mod:`parksuite.sim.cusps`): at each segment's first
    pose, from the angle of the previous segment's last curvature (``steer0`` before the first) to
    that of its own first."""
    out: list[Stop] = []
    delta = steer0
    for seg in segments:
        p = seg.path
        if not p.kappa.size:
            continue
        target = steer_angle(vehicle, float(p.kappa[0]))
        if target != delta:
            out.append(((float(p.x[0]), float(p.y[0]), float(p.yaw[0])), delta, target))
        delta = steer_angle(vehicle, float(p.kappa[-1]))
    return out


def stops_blocked(vehicle: Vehicle, obstacles: Sequence, stops: Sequence[Stop],
                  margin: float) -> tuple[Pose, str] | None:
    """The first stop whose sweep comes within ``margin`` (m) of an obstacle, and the
    obstacle; None where every sweep keeps it."""
    for pose, d0, d1 in stops:
        hit = sweep_blocked(vehicle, obstacles, pose, d0, d1, margin)
        if hit is not None:
            return pose, hit
    return None


def stops_clearance(vehicle: Vehicle, obstacles: Sequence, stops: Sequence[Stop],
                    cutoff_m: float = 1.0) -> tuple[float, str, Pose | None]:
    """The smallest :func:`sweep_clearance` over ``stops`` (m, at most ``cutoff_m``), its
    obstacle and its stop's pose (None without stops)."""
    best: tuple[float, str, Pose | None] = (cutoff_m, "none", None)
    for pose, d0, d1 in stops:
        clr, name = sweep_clearance(vehicle, obstacles, pose, d0, d1, best[0])
        if clr < best[0]:
            best = (clr, name, pose)
    return best


__all__ = ["SWEEP_STEP_RAD", "Stop", "arc_stops", "segment_stops", "steer_angle",
           "front_tyres", "path_tyre_clearance", "stops_blocked",
           "stops_clearance", "sweep_blocked", "sweep_clearance", "tyre_frames", "tyre_octagon"]
