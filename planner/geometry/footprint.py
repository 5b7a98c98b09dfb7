"""Car outline along a path (paper Eq. 2) and its clearance to obstacles: boxes and convex
pieces of polygons, under the 2.5-D rule of :mod:`parksuite.planner.geometry.car_parts` (an obstacle
lower than a part's ground clearance does not touch that part).

:func:`clearance` is the fast, vectorised check used by the planner: separating-axis test for
overlap, and the exact convex-polygon distance (minimum over vertex-edge pairs) otherwise.
:func:`parksuite.planner.geometry.pose_check.pose_clearance` is the same check for one pose in
scalar arithmetic (re-exported here).
:func:`clearance_bruteforce` is an independent slow reference (polygon clipping for overlap and
dense boundary sampling for distance), used to test the fast ones.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parksuite.models import Box, Vehicle
from parksuite.planner.geometry.car_parts import parts_touching
from parksuite.planner.geometry.convex import (
    piece_axes,
    rect_corners,
    signed_clearance,
)
from parksuite.planner.geometry.distance_field import CarCover
from parksuite.planner.geometry.overlap import is_whole_box, overlaps
from parksuite.planner.geometry.pose_check import pose_clearance  # noqa: F401 - re-exported


def car_corners(vehicle: Vehicle, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Outline corners a, b, c, d of Eq. (2) for rear-axle poses, shape (n, 4, 2), m.

    a front-left, b rear-left, c rear-right, d front-right (counter-clockwise order a-b-c-d).
    """
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    c, s = np.cos(yaw), np.sin(yaw)
    front = vehicle.wheelbase + vehicle.front_overhang
    rear = vehicle.rear_overhang
    half = vehicle.width / 2.0
    lon = np.array([front, -rear, -rear, front])
    lat = np.array([half, half, -half, -half])
    px = x[:, None] + lon[None, :] * c[:, None] - lat[None, :] * s[:, None]
    py = y[:, None] + lon[None, :] * s[:, None] + lat[None, :] * c[:, None]
    return np.stack([px, py], axis=-1)


@dataclass(frozen=True)
class Clearance:
    """Result of a footprint check.

    Attributes
    ----------
    min_clearance_m : float
        Smallest distance between the car outline and any obstacle over all poses, m; negative
        when they overlap (minus the smallest separating-axis overlap, a penetration depth).
    per_pose_m : numpy.ndarray
        Clearance of each pose, m.
    nearest_obstacle : str
        Name of the obstacle at the minimum.
    first_collision : int or None
        Index of the first pose that overlaps an obstacle.
    per_obstacle_m : dict
        The minimum clearance to each obstacle over all poses, by name, m.
    """

    min_clearance_m: float
    per_pose_m: np.ndarray | None  # None where only the minima were asked for
    nearest_obstacle: str
    first_collision: int | None
    per_obstacle_m: dict[str, float] | None = None  # each obstacle's minimum, m

    @property
    def collision_free(self) -> bool:
        return self.first_collision is None


def obstacle_clearance(vehicle: Vehicle, obstacle, x: np.ndarray, y: np.ndarray,
                       yaw: np.ndarray, corners: np.ndarray | None = None) -> np.ndarray:
    """Signed clearance (m) of each rear-axle pose to one obstacle, over the parts it can
    touch and each of its convex pieces."""
    if is_whole_box(vehicle, obstacle):
        return signed_clearance(car_corners(vehicle, x, y, yaw) if corners is None
                                else corners, obstacle.polygon)
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    parts = parts_touching(vehicle, obstacle.height_m)
    # every part at every pose in one array (part-major), one call per convex piece
    rc = np.concatenate([rect_corners(rect, x, y, yaw) for rect in parts])
    out = np.full(rc.shape[0], np.inf)
    for piece in obstacle.pieces:
        out = np.minimum(out, signed_clearance(rc, piece))
    return out.reshape(len(parts), x.size).min(axis=0)


def clearance(vehicle: Vehicle, obstacles: Sequence, x: np.ndarray, y: np.ndarray,
              yaw: np.ndarray, *, per_pose: bool = True) -> Clearance:
    """Clearance of the car at rear-axle poses (x, y, yaw) to ``obstacles``.

    Without ``per_pose`` (``per_pose_m`` None), the same minima, nearest obstacle and first
    collision, computed exactly but only where they can be (:func:`_least_clearance`): a plan
    or a run asks for these alone, over thousands of poses."""
    if not per_pose:
        return _clearance_minima(vehicle, obstacles, x, y, yaw)
    corners = car_corners(vehicle, x, y, yaw)
    per_box = np.stack([obstacle_clearance(vehicle, b, x, y, yaw, corners)
                        for b in obstacles])  # (obstacles, n)
    per_pose = per_box.min(axis=0)
    i_box, i_pose = np.unravel_index(np.argmin(per_box), per_box.shape)
    hits = np.nonzero(per_pose < 0.0)[0]
    return Clearance(float(per_box[i_box, i_pose]), per_pose, obstacles[i_box].name,
                     int(hits[0]) if hits.size else None,
                     {o.name: float(per_box[k].min()) for k, o in enumerate(obstacles)})


def _least_clearance(vehicle: Vehicle, obstacle, x: np.ndarray, y: np.ndarray,
                     yaw: np.ndarray, lower: np.ndarray, chunk: int = 64) -> float:
    """The smallest of :func:`obstacle_clearance` over the poses, exactly, by branch and
    bound: poses in order of ``lower`` (a lower bound on each pose's clearance wherever it is
    positive), the exact clearance in chunks (``chunk`` poses, then twice as many each time),
    until the next bound exceeds the best found (or 0, while the best is an overlap: a
    penetration depth has no bound here)."""
    order = np.argsort(lower, kind="stable")
    best, k = math.inf, 0
    while k < order.size:
        idx = order[k:k + chunk]
        if lower[idx[0]] > max(best, 0.0):
            break
        best = min(best, float(obstacle_clearance(vehicle, obstacle, x[idx], y[idx],
                                                  yaw[idx]).min()))
        k, chunk = k + chunk, 2 * chunk
    return best


@functools.lru_cache(maxsize=16)
def _cover(vehicle: Vehicle) -> CarCover:
    return CarCover(vehicle, 0.0)


def _half_plane_gap(obstacle, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """A lower bound on the distance (m) from points to a polygon obstacle: for each convex
    piece the largest signed distance to one of its edges' lines (the piece lies inside every
    edge's half-plane), the smallest over the pieces; 0 inside."""
    out = np.full(px.shape, np.inf)
    for piece in obstacle.pieces:
        nrm, _, hi = piece_axes(np.asarray(piece, dtype=float))
        d = px[..., None] * nrm[:, 0] + py[..., None] * nrm[:, 1] - hi  # (..., edges)
        out = np.minimum(out, np.maximum(d.max(axis=-1), 0.0))
    return out


def _clearance_minima(vehicle: Vehicle, obstacles: Sequence, x: np.ndarray, y: np.ndarray,
                      yaw: np.ndarray) -> Clearance:
    """:func:`clearance` without ``per_pose_m``: each obstacle's minimum by
    :func:`_least_clearance`, its bound the distance from the nearest disc of the car's cover
    (:class:`~parksuite.planner.geometry.distance_field.CarCover`, outline and tyres) to the
    obstacle's bounding box, less the disc's radius; the first collision from the overlap test,
    confirmed by the clearance's sign."""
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    cover = _cover(vehicle)
    cx = x[:, None] + cover.lon[None, :] * np.cos(yaw)[:, None]
    cy = y[:, None] + cover.lon[None, :] * np.sin(yaw)[:, None]
    per_obstacle: dict[str, float] = {}
    for o in obstacles:
        x0, x1, y0, y1 = (o.xmin, o.xmax, o.ymin, o.ymax) if isinstance(o, Box) else o.bounds
        gap = np.hypot(np.maximum(np.maximum(x0 - cx, cx - x1), 0.0),
                       np.maximum(np.maximum(y0 - cy, cy - y1), 0.0))
        lower = gap.min(axis=1) - cover.radius_m
        if not isinstance(o, Box):
            # a turned polygon's box is loose: its pieces' half-planes bound the poses the
            # search may reach (those within 1 m of the nearest by the box), the rest keep
            # the box's bound (any valid bound gives the same exact minimum)
            near = np.flatnonzero(lower < lower.min() + 1.0)
            lower[near] = np.maximum(gap[near], _half_plane_gap(o, cx[near], cy[near])).min(
                axis=1) - cover.radius_m
        per_obstacle[o.name] = _least_clearance(vehicle, o, x, y, yaw, lower)
    name = min(per_obstacle, key=per_obstacle.__getitem__)  # the first at the minimum
    first = None
    for i in np.flatnonzero(overlaps(vehicle, obstacles, x, y, yaw, 0.0)).tolist():
        if min(float(obstacle_clearance(vehicle, o, x[i:i + 1], y[i:i + 1], yaw[i:i + 1])[0])
               for o in obstacles) < 0.0:
            first = i
            break
    return Clearance(per_obstacle[name], None, name, first, per_obstacle)


# --------------------------------------------------------------------------- brute force
# The reference the tests compare the fast checks with: `make mutate` leaves it alone (a
# mutant here tests the tests, not the planner).
# pragma: no mutate start

def _clip_polygon(poly: list[tuple[float, float]], box: Box) -> list[tuple[float, float]]:
    """Sutherland-Hodgman clip of a polygon by an axis-aligned box."""
    def clip(pts, inside, cut):
        out = []
        for i, cur in enumerate(pts):
            prev = pts[i - 1]
            if inside(cur):
                if not inside(prev):
                    out.append(cut(prev, cur))
                out.append(cur)
            elif inside(prev):
                out.append(cut(prev, cur))
        return out

    def cut_x(xc):
        return lambda p, q: (xc, p[1] + (q[1] - p[1]) * (xc - p[0]) / (q[0] - p[0]))

    def cut_y(yc):
        return lambda p, q: (p[0] + (q[0] - p[0]) * (yc - p[1]) / (q[1] - p[1]), yc)

    pts = poly
    for inside, cut in ((lambda p: p[0] >= box.xmin, cut_x(box.xmin)),
                        (lambda p: p[0] <= box.xmax, cut_x(box.xmax)),
                        (lambda p: p[1] >= box.ymin, cut_y(box.ymin)),
                        (lambda p: p[1] <= box.ymax, cut_y(box.ymax))):
        if not pts:
            break
        pts = clip(pts, inside, cut)
    return pts


def _area(poly: list[tuple[float, float]]) -> float:
    return 0.5 * abs(sum(p[0] * q[1] - q[0] * p[1] for p, q in zip(poly, poly[1:] + poly[:1],
                                                                  strict=True)))


def _boundary_points(poly: np.ndarray, per_edge: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, per_edge, endpoint=False)[:, None]
    return np.concatenate([a + t * (b - a) for a, b in zip(poly, np.roll(poly, -1, axis=0),
                                                           strict=True)])


def clearance_bruteforce(vehicle: Vehicle, box: Box, x: float, y: float, yaw: float,
                         per_edge: int = 20000) -> tuple[bool, float]:
    """Reference check of one pose against one box: (overlaps, distance_m).

    Overlap means a clipped intersection of positive area (touching is not overlap); distance
    is the minimum, over densely sampled points of the car's boundary, of the point-to-box
    distance (accurate to about the sampling step, edge length / per_edge).
    """
    car = car_corners(vehicle, x, y, yaw)[0]
    inter = _clip_polygon([tuple(p) for p in car], box)
    if len(inter) >= 3 and _area(inter) > 1e-12:
        return True, 0.0
    pts = _boundary_points(car, per_edge)
    dx = np.maximum(np.maximum(box.xmin - pts[:, 0], pts[:, 0] - box.xmax), 0.0)
    dy = np.maximum(np.maximum(box.ymin - pts[:, 1], pts[:, 1] - box.ymax), 0.0)
    return False, float(np.hypot(dx, dy).min())
# pragma: no mutate end
