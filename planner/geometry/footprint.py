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
from parksuite.planner.geometry.car_parts import outline, parts_touching
from parksuite.planner.geometry.convex import piece_data, rect_corners, signed_clearance
from parksuite.planner.geometry.overlap import KERNEL_SWITCH, is_whole_box, kernels, overlaps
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
    collision, computed exactly but only where they can be (:func:`_clearance_minima`): a
    plan or a run asks for these alone, over thousands of poses."""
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


@functools.lru_cache(maxsize=64)
def _pair_table(vehicle: Vehicle, obstacles: tuple) -> tuple:
    """Every (car part, convex piece) pair of ``obstacles`` for
    :func:`parksuite.planner.geometry.kernels.obstacle_minima`: the parts (p, 4), each pair's
    obstacle, the pieces' vertex counts and :func:`~parksuite.planner.geometry.convex.piece_data`
    rows (padded to one width), their bounding boxes' corners (p, 2, m) and the parts' reach
    from the rear axle, m."""
    pairs = []
    for k, o in enumerate(obstacles):
        if is_whole_box(vehicle, o):
            pairs.append((outline(vehicle), o.polygon, k))
        else:
            pairs += [(r, piece, k) for r in parts_touching(vehicle, o.height_m)
                      for piece in o.pieces]
    data = [piece_data(tuple(map(tuple, piece))) for _, piece, _ in pairs]
    width = max(len(d[0]) for d in data)
    rows = [np.zeros((len(pairs), width)) for _ in range(9)]
    for j, d in enumerate(data):
        for row, a in zip(rows, d, strict=True):
            row[j, :len(a)] = a
    verts = [np.asarray(piece, dtype=float) for _, piece, _ in pairs]
    return (np.array([r for r, _, _ in pairs], dtype=float),
            np.array([k for _, _, k in pairs], dtype=np.int64),
            np.array([len(d[0]) for d in data], dtype=np.int64), *rows,
            np.array([v.min(axis=0) for v in verts]), np.array([v.max(axis=0) for v in verts]),
            np.array([max(math.hypot(a, b) for a in r[:2] for b in r[2:]) for r, _, _ in pairs]))


def _clearance_minima(vehicle: Vehicle, obstacles: Sequence, x: np.ndarray, y: np.ndarray,
                      yaw: np.ndarray) -> Clearance:
    """:func:`clearance` without ``per_pose_m``: each obstacle's minimum by the compiled
    branch and bound (:func:`parksuite.planner.geometry.kernels.obstacle_minima`, the same
    arithmetic as :func:`~parksuite.planner.geometry.convex.signed_clearance`), or where the
    kernels are not in use yet (:class:`~parksuite.planner.geometry.overlap.KernelSwitch`: a
    paper plan need not import numba) every pose's :func:`obstacle_clearance`: the same minima
    to the bit either way. The first collision from the overlap test, confirmed by the
    clearance's sign."""
    x, y, yaw = (np.ascontiguousarray(np.atleast_1d(np.asarray(v, dtype=float)))
                 for v in (x, y, yaw))
    table = _pair_table(vehicle, tuple(obstacles))
    if KERNEL_SWITCH.compiled():
        minima = kernels.obstacle_minima(x, y, np.cos(yaw), np.sin(yaw), *table,
                                         len(obstacles))
    else:
        KERNEL_SWITCH.tested += x.size * len(table[0])
        minima = [float(obstacle_clearance(vehicle, o, x, y, yaw).min()) for o in obstacles]
    per_obstacle = {o.name: float(minima[k]) for k, o in enumerate(obstacles)}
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
