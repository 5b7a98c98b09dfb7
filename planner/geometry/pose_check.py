"""The clearance of one rear-axle pose to the obstacles, in scalar arithmetic: the closed loops
ask at every control instant, and the kinematic plant at every 5 ms substep near the
obstacles, where numpy's per-call cost would dominate. The same values as the vectorised
:func:`parksuite.planner.geometry.footprint.clearance` (tested against it and against the brute
force).

:class:`PoseCheck` prepares a car and its obstacles once: each car part an obstacle can touch
(the whole outline, or under the 2.5-D rule of :mod:`parksuite.planner.geometry.car_parts` the
sections and tyres its height reaches) with its centre and bounding radius, each obstacle's box. A
call bounds every (obstacle, part) pair from below by the gap between the part's bounding circle
and the obstacle's box, and computes exact clearances in the order of those bounds until the
next bound exceeds the best found: the same minimum as checking every pair, and on a tie the
first obstacle in the given order, as a check in that order names it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

from parksuite.models import Box, Vehicle
from parksuite.planner.geometry.car_parts import Rect, outline, parts_touching
from parksuite.planner.geometry.convex import signed_clearance_one
from parksuite.planner.geometry.overlap import is_whole_box


class PoseCheck:
    """``check(x, y, yaw)`` -> (clearance m, nearest obstacle's name) for ``vehicle`` among
    ``obstacles`` (boxes and polygons); (inf, "") without obstacles."""

    def __init__(self, vehicle: Vehicle, obstacles: Sequence) -> None:
        self._parts: list[tuple] = []
        for k, ob in enumerate(obstacles):
            rects = (outline(vehicle),) if is_whole_box(vehicle, ob) else parts_touching(
                vehicle, ob.height_m)
            bounds = (ob.xmin, ob.xmax, ob.ymin, ob.ymax) if isinstance(ob, Box) else ob.bounds
            shape = _box_data(ob) if isinstance(ob, Box) else ob.pieces
            for rect in rects:
                lon0, lon1, lat0, lat1 = rect
                self._parts.append((k, ob.name, bounds, 0.5 * (lon0 + lon1),
                                    0.5 * (lat0 + lat1),
                                    0.5 * math.hypot(lon1 - lon0, lat1 - lat0), rect,
                                    isinstance(ob, Box), shape))

    def __call__(self, x: float, y: float, yaw: float) -> tuple[float, str]:
        c, s = math.cos(yaw), math.sin(yaw)
        bounds = []
        for i, (_, _, (bx0, bx1, by0, by1), lc, tc, radius, *_) in enumerate(self._parts):
            px, py = x + lc * c - tc * s, y + lc * s + tc * c  # the part's centre
            gap = math.hypot(max(bx0 - px, px - bx1, 0.0), max(by0 - py, py - by1, 0.0))
            bounds.append((gap - radius, i))
        bounds.sort()
        best, best_key, name = math.inf, (math.inf, 0), ""
        for lower, i in bounds:
            if lower > max(best, 0.0):
                break  # clear by more than the best: a penetration is never skipped
            k, ob_name, _, _, _, _, rect, is_box, shape = self._parts[i]
            if is_box:
                value = _rect_box_clearance(rect, x, y, c, s, shape)
            else:
                value = min(signed_clearance_one(rect, x, y, yaw, piece) for piece in shape)
            if (value, k) < best_key:
                best, best_key, name = value, (value, k), ob_name
        return best, name


def pose_clearance(vehicle: Vehicle, obstacles: Sequence, x: float, y: float,
                   yaw: float) -> tuple[float, str]:
    """:func:`parksuite.planner.geometry.footprint.clearance` of one rear-axle pose: (clearance m,
    nearest obstacle's name), through a :class:`PoseCheck` kept per (vehicle, obstacles)."""
    return _check(vehicle, tuple(obstacles))(x, y, yaw)


@functools.lru_cache(maxsize=64)
def _check(vehicle: Vehicle, obstacles: tuple) -> PoseCheck:
    return PoseCheck(vehicle, obstacles)


def _box_data(box: Box) -> tuple[float, ...]:
    """A box's centre, half-sizes and bounds: (bx, by, hx, hy, xmin, xmax, ymin, ymax), m."""
    return (0.5 * (box.xmin + box.xmax), 0.5 * (box.ymin + box.ymax),
            0.5 * (box.xmax - box.xmin), 0.5 * (box.ymax - box.ymin),
            box.xmin, box.xmax, box.ymin, box.ymax)


def _rect_box_clearance(rect: Rect, x: float, y: float, c: float, s: float,
                        box: tuple[float, ...]) -> float:
    """Signed clearance of the car-frame rectangle ``rect`` at the rear-axle pose (x, y) with
    heading cosine ``c`` and sine ``s`` to an axis-aligned box (:func:`_box_data`), m: the
    smallest distance from a vertex of one to the other (each a point-to-box distance, the
    car's in the car frame); on overlap minus the smallest separating-axis overlap over the
    axes x, y and the car's two axes, as :func:`parksuite.planner.geometry.footprint.clearance`
    gives it."""
    bx, by, hx, hy, xmin, xmax, ymin, ymax = box
    lon0, lon1, lat0, lat1 = rect
    centre_lon, half_lon = 0.5 * (lon0 + lon1), 0.5 * (lon1 - lon0)
    centre_lat, half = 0.5 * (lat0 + lat1), 0.5 * (lat1 - lat0)
    cx = x + centre_lon * c - centre_lat * s  # the rectangle's centre
    cy = y + centre_lon * s + centre_lat * c
    ac, as_ = abs(c), abs(s)
    ex, ey = ac * half_lon + as_ * half, as_ * half_lon + ac * half  # half-extents on x, y
    dx, dy = bx - cx, by - cy
    # Separating-axis overlaps on x, y and the car's longitudinal and lateral axes: the
    # length of the intersection of the projections [-r_car, r_car] and [d - r_box, d + r_box],
    # d the projected centre offset.
    overlap = math.inf
    for r_car, r_box, d in ((ex, hx, dx), (ey, hy, dy),
                            (half_lon, ac * hx + as_ * hy, dx * c + dy * s),
                            (half, as_ * hx + ac * hy, -dx * s + dy * c)):
        overlap = min(overlap, min(r_car, d + r_box) - max(-r_car, d - r_box))
    if overlap > 0.0:
        return -overlap
    value = math.inf
    for lon, lat in ((lon1, lat1), (lon0, lat1), (lon0, lat0), (lon1, lat0)):
        px, py = x + lon * c - lat * s, y + lon * s + lat * c  # rectangle vertices to the box
        value = min(value, math.hypot(max(xmin - px, px - xmax, 0.0),
                                      max(ymin - py, py - ymax, 0.0)))
    for qx in (xmin, xmax):  # box vertices to the rectangle, in its frame
        for qy in (ymin, ymax):
            rx, ry = qx - cx, qy - cy
            value = min(value, math.hypot(max(abs(rx * c + ry * s) - half_lon, 0.0),
                                          max(abs(-rx * s + ry * c) - half, 0.0)))
    return value
