"""Car outline along a path (paper Eq. 2) and its clearance to obstacles: boxes and convex
pieces of polygons, under the 2.5-D rule of :mod:`planner.car_parts` (an obstacle lower than a
part's ground clearance does not touch that part).

:func:`clearance` is the fast, vectorised check used by the planner: separating-axis test for
overlap, and the exact convex-polygon distance (minimum over vertex-edge pairs) otherwise.
:func:`pose_clearance` is the same check for one pose in scalar arithmetic, for closed loops
that ask once per step (numpy's per-call cost dominates at one pose).
:func:`clearance_bruteforce` is an independent slow reference (polygon clipping for overlap and
dense boundary sampling for distance), used to test the fast ones.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from models import Box, Vehicle
from planner.car_parts import outline, parts_touching
from planner.convex import (
    Pieces,
    rect_corners,
    rect_overlap,
    segment_distance,
    signed_clearance,
    signed_clearance_one,
)
from planner.distance_field import CarCover, DistanceField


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


def _box_corners(box: Box) -> np.ndarray:
    return np.array([[box.xmin, box.ymin], [box.xmax, box.ymin],
                     [box.xmax, box.ymax], [box.xmin, box.ymax]])


def _clearance_one_box(corners: np.ndarray, box: Box) -> np.ndarray:
    """Signed clearance of each car outline (n, 4, 2) to one box."""
    bc = _box_corners(box)
    # Separating-axis overlap: axes x, y and the car's two edge normals.
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 1]
    n = corners.shape[0]
    axes = np.stack([np.broadcast_to([1.0, 0.0], (n, 2)), np.broadcast_to([0.0, 1.0], (n, 2)),
                     e1 / np.linalg.norm(e1, axis=1, keepdims=True),
                     e2 / np.linalg.norm(e2, axis=1, keepdims=True)], axis=1)  # (n, 4, 2)
    pc = np.einsum("nkd,nvd->nkv", axes, corners)  # (n, axes, verts)
    pb = np.einsum("nkd,vd->nkv", axes, bc)
    overlap = (np.minimum(pc.max(-1), pb.max(-1)) - np.maximum(pc.min(-1), pb.min(-1)))
    min_overlap = overlap.min(axis=1)  # > 0 on every axis <=> interiors intersect
    # Exact distance for disjoint convex polygons: min over vertex-edge pairs both ways.
    car_a, car_b = corners, np.roll(corners, -1, axis=1)
    box_a, box_b = bc, np.roll(bc, -1, axis=0)
    d1 = segment_distance(bc[None, :, None, :], car_a[:, None, :, :], car_b[:, None, :, :])
    d2 = segment_distance(corners[:, :, None, :], box_a[None, None], box_b[None, None])
    dist = np.minimum(d1.reshape(n, -1).min(axis=1), d2.reshape(n, -1).min(axis=1))
    return np.where(min_overlap > 0.0, -min_overlap, dist)


def _is_whole_box(vehicle: Vehicle, obstacle) -> bool:
    """A box that every part of the car touches: the original rectangle-to-box check."""
    return isinstance(obstacle, Box) and parts_touching(vehicle, obstacle.height_m) == (
        outline(vehicle),)


def obstacle_clearance(vehicle: Vehicle, obstacle, x: np.ndarray, y: np.ndarray,
                       yaw: np.ndarray, corners: np.ndarray | None = None) -> np.ndarray:
    """Signed clearance (m) of each rear-axle pose to one obstacle, over the parts it can
    touch and each of its convex pieces."""
    if _is_whole_box(vehicle, obstacle):
        return _clearance_one_box(car_corners(vehicle, x, y, yaw) if corners is None
                                  else corners, obstacle)
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    out = np.full(x.shape, np.inf)
    for rect in parts_touching(vehicle, obstacle.height_m):
        rc = rect_corners(rect, x, y, yaw)
        for piece in obstacle.pieces:
            out = np.minimum(out, signed_clearance(rc, np.asarray(piece, dtype=float)))
    return out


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


def pose_clearance(vehicle: Vehicle, obstacles: Sequence[Box], x: float, y: float,
                   yaw: float) -> tuple[float, str]:
    """:func:`clearance` of one rear-axle pose: (clearance m, nearest obstacle's name).

    Both shapes are rectangles, so each is an axis-aligned box in its own frame: the distance
    between the disjoint outlines is the smallest distance from a vertex of one to the other,
    each a point-to-box distance (the car's in the car frame). On overlap the clearance is
    minus the smallest separating-axis overlap over the axes x, y and the car's two axes, as
    in :func:`clearance`.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    front = vehicle.wheelbase + vehicle.front_overhang
    rear, half = vehicle.rear_overhang, vehicle.width / 2.0
    centre_lon, half_lon = 0.5 * (front - rear), 0.5 * (front + rear)
    cx, cy = x + centre_lon * c, y + centre_lon * s  # the outline's centre
    corners = [(x + lon * c - lat * s, y + lon * s + lat * c)
               for lon, lat in ((front, half), (-rear, half), (-rear, -half), (front, -half))]
    ex = abs(c) * half_lon + abs(s) * half  # the outline's half-extents along x and y
    ey = abs(s) * half_lon + abs(c) * half
    best, name = math.inf, ""
    for box in obstacles:
        if not _is_whole_box(vehicle, box):  # parts or polygon pieces: the general check
            value = min(signed_clearance_one(rect, x, y, yaw, piece)
                        for rect in parts_touching(vehicle, box.height_m)
                        for piece in box.pieces)
            if value < best:
                best, name = value, box.name
            continue
        bx, by = 0.5 * (box.xmin + box.xmax), 0.5 * (box.ymin + box.ymax)
        hx, hy = 0.5 * (box.xmax - box.xmin), 0.5 * (box.ymax - box.ymin)
        dx, dy = bx - cx, by - cy
        # Separating-axis overlaps on x, y and the car's longitudinal and lateral axes: the
        # length of the intersection of the projections [-r_car, r_car] and
        # [d - r_box, d + r_box], d the projected centre offset.
        overlap = math.inf
        for r_car, r_box, d in ((ex, hx, dx), (ey, hy, dy),
                                (half_lon, abs(c) * hx + abs(s) * hy, dx * c + dy * s),
                                (half, abs(s) * hx + abs(c) * hy, -dx * s + dy * c)):
            overlap = min(overlap, min(r_car, d + r_box) - max(-r_car, d - r_box))
        if overlap > 0.0:
            value = -overlap
        else:
            value = math.inf
            for px, py in corners:  # car vertices to the box
                gx = max(box.xmin - px, px - box.xmax, 0.0)
                gy = max(box.ymin - py, py - box.ymax, 0.0)
                value = min(value, math.hypot(gx, gy))
            for qx in (box.xmin, box.xmax):  # box vertices to the car, in the car frame
                for qy in (box.ymin, box.ymax):
                    rx, ry = qx - cx, qy - cy
                    gx = max(abs(rx * c + ry * s) - half_lon, 0.0)
                    gy = max(abs(-rx * s + ry * c) - half, 0.0)
                    value = min(value, math.hypot(gx, gy))
        if value < best:
            best, name = value, box.name
    return best, name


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


def _clearance_minima(vehicle: Vehicle, obstacles: Sequence, x: np.ndarray, y: np.ndarray,
                      yaw: np.ndarray) -> Clearance:
    """:func:`clearance` without ``per_pose_m``: each obstacle's minimum by
    :func:`_least_clearance`, its bound the distance from the nearest disc of the car's cover
    (:class:`~planner.distance_field.CarCover`, outline and tyres) to the obstacle's bounding
    box, less the disc's radius; the first collision from the overlap test, confirmed by the
    clearance's sign."""
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    cover = CarCover(vehicle, 0.0)
    cx = x[:, None] + cover.lon[None, :] * np.cos(yaw)[:, None]
    cy = y[:, None] + cover.lon[None, :] * np.sin(yaw)[:, None]
    per_obstacle: dict[str, float] = {}
    for o in obstacles:
        x0, x1, y0, y1 = (o.xmin, o.xmax, o.ymin, o.ymax) if isinstance(o, Box) else o.bounds
        gap = np.hypot(np.maximum(np.maximum(x0 - cx, cx - x1), 0.0),
                       np.maximum(np.maximum(y0 - cy, cy - y1), 0.0))
        per_obstacle[o.name] = _least_clearance(vehicle, o, x, y, yaw,
                                                gap.min(axis=1) - cover.radius_m)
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


def box_array(obstacles: Sequence[Box]) -> np.ndarray:
    """Obstacles as rows (centre x, centre y, half width, half height), m, for :func:`overlaps`."""
    return np.array([[(o.xmin + o.xmax) / 2, (o.ymin + o.ymax) / 2, (o.xmax - o.xmin) / 2,
                      (o.ymax - o.ymin) / 2] for o in obstacles])


@dataclass(frozen=True)
class Pairs:
    """Every (car part, convex piece of an obstacle) pair, stacked, with what rules a pair out
    cheaply: the piece's bounding box and the part's reach (the farthest of its corners from
    the rear axle, m): a pose whose rear axle is farther than that from the box cannot
    overlap."""

    rects: np.ndarray  # (p, 4): each part as (lon0, lon1, lat0, lat1) in the car frame, m
    pieces: Pieces
    lo: np.ndarray  # (p, 2): the piece's bounding box, lower corner, m
    hi: np.ndarray  # (p, 2): upper corner, m
    reach_m: np.ndarray  # (p,)

    def __len__(self) -> int:
        return len(self.reach_m)

    @classmethod
    def of(cls, pairs: Sequence[tuple[tuple[float, float, float, float], np.ndarray]]
           ) -> Pairs:
        rects = np.array([r for r, _ in pairs], dtype=float).reshape(-1, 4)
        polys = [np.asarray(p, dtype=float) for _, p in pairs]
        if not polys:
            empty = np.zeros((0, 2))
            return cls(rects, Pieces(np.zeros((0, 3, 2)), np.zeros((0, 3, 2)),
                                     np.zeros((0, 3)), np.zeros((0, 3))), empty, empty,
                       np.zeros(0))
        reach = np.array([max(math.hypot(a, b) for a in r[:2] for b in r[2:])
                          for r, _ in pairs])
        return cls(rects, Pieces.stack(polys), np.array([p.min(axis=0) for p in polys]),
                   np.array([p.max(axis=0) for p in polys]), reach)


@dataclass(frozen=True)
class Prepared:
    """Obstacles ready for :func:`overlaps`: the boxes the whole outline can touch as
    :func:`box_array` rows, every other (car part, convex piece) pair (:class:`Pairs`), and
    optionally a distance field with the car's disc cover that clears most poses without a
    polygon test (:mod:`planner.distance_field`; used where its margin is at least the
    test's)."""

    boxes: np.ndarray
    pairs: Pairs
    field: DistanceField | None = None
    cover: CarCover | None = None


def prepare(vehicle: Vehicle, obstacles: Sequence,
            field: tuple[tuple[float, float, float, float], float, float] | None = None
            ) -> Prepared:
    """``obstacles`` ready for :func:`overlaps`; with ``field`` = (bounds, resolution_m,
    margin_m), a :class:`~planner.distance_field.DistanceField` over those bounds (m) and
    the car's cover for that margin."""
    whole = [o for o in obstacles if _is_whole_box(vehicle, o)]
    pairs = Pairs.of([(rect, piece) for o in obstacles if not _is_whole_box(vehicle, o)
                      for rect in parts_touching(vehicle, o.height_m) for piece in o.pieces])
    boxes = box_array(whole) if whole else np.zeros((0, 4))
    if field is None:
        return Prepared(boxes, pairs)
    bounds, resolution_m, margin_m = field
    return Prepared(boxes, pairs, DistanceField(obstacles, bounds, resolution_m),
                    CarCover(vehicle, margin_m))


def overlaps(vehicle: Vehicle, obstacles, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
             margin: float = 0.0) -> np.ndarray:
    """Whether the car grown by ``margin`` (m, on every side) overlaps any obstacle at each
    rear-axle pose, under the 2.5-D rule: ``obstacles`` a sequence, :func:`prepare`'s
    :class:`Prepared` (the search planner prepares once) or :func:`box_array`'s rows (boxes
    the whole outline touches)."""
    if isinstance(obstacles, np.ndarray):
        return _overlaps_boxes(vehicle, obstacles, x, y, yaw, margin)
    prep = obstacles if isinstance(obstacles, Prepared) else prepare(vehicle, obstacles)
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    if prep.field is not None and prep.cover.margin_m >= margin:  # type: ignore[union-attr]
        unsure = np.flatnonzero(~prep.cover.clear(prep.field, x, y, yaw))  # type: ignore
        hit = np.zeros(x.shape, dtype=bool)
        if unsure.size:
            hit[unsure] = overlaps(vehicle, dataclasses.replace(prep, field=None), x[unsure],
                                   y[unsure], yaw[unsure], margin)
        return hit
    hit = (_overlaps_boxes(vehicle, prep.boxes, x, y, yaw, margin) if len(prep.boxes)
           else np.zeros(x.shape, dtype=bool))
    pairs = prep.pairs
    if not len(pairs):
        return hit
    r = pairs.reach_m[None, :] + margin
    near = ((x[:, None] >= pairs.lo[None, :, 0] - r) & (x[:, None] <= pairs.hi[None, :, 0] + r)
            & (y[:, None] >= pairs.lo[None, :, 1] - r) & (y[:, None] <= pairs.hi[None, :, 1] + r)
            & ~hit[:, None])
    pose, pair = np.nonzero(near)  # every (pose, pair) within reach, tested in one pass
    if pose.size:
        ov = rect_overlap(pairs.rects[pair], x[pose], y[pose], yaw[pose], margin,
                          pairs.pieces.take(pair))
        hit[pose[ov]] = True
    return hit


def _overlaps_boxes(vehicle: Vehicle, obstacles: np.ndarray, x: np.ndarray,
                    y: np.ndarray, yaw: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Whether the car outline grown by ``margin`` (m, on every side) overlaps any obstacle at
    each rear-axle pose: the separating-axis test of a rectangle against axis-aligned boxes
    (four axes each), vectorised over poses and boxes. The search planner's collision check;
    exact for rectangles, so it agrees with :func:`clearance` (``min_clearance_m < margin``
    where they do not overlap). ``obstacles`` may be :func:`box_array`'s rows."""
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    front, rear = vehicle.wheelbase + vehicle.front_overhang, vehicle.rear_overhang
    a = 0.5 * (front + rear) + margin  # half length, m
    b = 0.5 * vehicle.width + margin  # half width, m
    off = 0.5 * (front - rear)  # body centre ahead of the rear axle, m
    cx, cy = x[:, None] + off * c, y[:, None] + off * s
    boxes = obstacles
    qx, qy, hx, hy = (boxes[None, :, i] for i in range(4))
    dx, dy = cx - qx, cy - qy
    ac, as_ = np.abs(c), np.abs(s)
    sep = ((np.abs(dx) > hx + a * ac + b * as_) | (np.abs(dy) > hy + a * as_ + b * ac)
           | (np.abs(dx * c + dy * s) > a + hx * ac + hy * as_)
           | (np.abs(-dx * s + dy * c) > b + hx * as_ + hy * ac))
    return ~sep.all(axis=1)
