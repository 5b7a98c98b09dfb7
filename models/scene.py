"""Obstacles of any parking scene: a polygon in the ground plane (convex or not), a height and
a kind.

A polygon is checked with shapely (at least three vertices, finite, simple, of positive area)
and stored counter-clockwise. Collision checks and the MJCF scene use its convex pieces
(:meth:`Obstacle.pieces`): the polygon itself where it is convex, else shapely's constrained
Delaunay triangles merged greedily while each union stays convex (Hertel and Mehlhorn, 1983:
at most four times the minimum number of pieces), so that each piece is one separating-axis
test and one MuJoCo collision geom.

The height decides which parts of a car it can touch (the 2.5-D rule of
:mod:`parksuite.planner.geometry.footprint`): an obstacle collides with a part of the car whose
ground clearance is at or below the obstacle's height; a kerb lower than a bumper's clearance lets
the bumper pass over it, never a tyre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property

from parksuite.models.deferred import Deferred

shapely = Deferred("shapely")  # 0.1 s; only a scene with polygons needs it


class ObstacleKind(StrEnum):
    """What an obstacle is: it sets its colour and, for ``kerb``, the verdict's kerb gap."""

    CAR = "car"
    WALL = "wall"
    KERB = "kerb"
    OBSTACLE = "obstacle"  # anything else (a pillar, a bin, a TPCAP polygon)


DEFAULT_HEIGHT_M = {ObstacleKind.CAR: 1.5, ObstacleKind.WALL: 2.0, ObstacleKind.KERB: 0.15,
                    ObstacleKind.OBSTACLE: 1.0}  # m, where a scene gives none
MAX_VERTICES = 1000  # per polygon


class PolygonError(ValueError):
    """A polygon that cannot be an obstacle; the message says why and how to fix it."""


def _ccw(points: list[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    area2 = sum(p[0] * q[1] - q[0] * p[1] for p, q in zip(points, points[1:] + points[:1],
                                                           strict=True))
    return tuple(points if area2 > 0 else points[::-1])


def _distinct(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    """``points`` without a vertex equal to the one before it (around the ring): TPCAP's
    files list each vertex three times, and a zero-length edge has no normal."""
    return tuple(p for i, p in enumerate(points) if p != points[i - 1])


def _convex(points: tuple[tuple[float, float], ...]) -> bool:
    n = len(points)
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = points[i], points[(i + 1) % n], points[(i + 2) % n]
        if (bx - ax) * (cy - by) - (by - ay) * (cx - bx) < -1e-12:
            return False
    return True


def check_polygon(points) -> tuple[tuple[float, float], ...]:
    """``points`` as a counter-clockwise polygon without a repeated closing vertex, or
    :class:`PolygonError`."""
    if isinstance(points, str | bytes | dict) or not hasattr(points, "__len__"):
        raise PolygonError("give the vertices as [[x, y], ...] in m")
    for k, p in enumerate(points):
        # exactly two numbers: a third value or a true/false is a mistake, not a coordinate
        if isinstance(p, str | bytes) or not hasattr(p, "__len__") or len(p) != 2 or any(
                isinstance(c, bool) or not isinstance(c, int | float) for c in p):
            raise PolygonError(f"vertex {k} is {str(p)[:40]}: give each vertex as [x, y], two "
                               "numbers in m")
    pts = [(float(p[0]), float(p[1])) for p in points]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    if not 3 <= len(pts) <= MAX_VERTICES:
        raise PolygonError(f"needs 3 to {MAX_VERTICES} vertices, got {len(pts)}")
    if not all(math.isfinite(c) for p in pts for c in p):
        raise PolygonError("every coordinate must be a finite number")
    poly = shapely.Polygon(pts)
    if not poly.is_valid:
        raise PolygonError(f"is not a simple polygon ({shapely.is_valid_reason(poly)}); "
                           "give its vertices in order around it, without crossings")
    if poly.area <= 1e-12:
        raise PolygonError("has no area")
    return _ccw(pts)


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: ``polygon`` (m, counter-clockwise) of height ``height_m`` (m)."""

    name: str
    polygon: tuple[tuple[float, float], ...]
    height_m: float
    kind: ObstacleKind = ObstacleKind.OBSTACLE

    @cached_property
    def pieces(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """Convex pieces covering the polygon, each counter-clockwise, no vertex repeated."""
        if _convex(self.polygon):
            return (_distinct(self.polygon),)
        tris = shapely.constrained_delaunay_triangles(shapely.Polygon(self.polygon)).geoms
        pieces = [shapely.Polygon(t.exterior.coords) for t in tris]
        merged = True
        while merged:  # merge two pieces sharing an edge while their union stays convex
            merged = False
            for i in range(len(pieces)):
                for j in range(i + 1, len(pieces)):
                    shared = pieces[i].boundary.intersection(pieces[j].boundary).length
                    if shared <= 1e-9:
                        continue
                    union = shapely.union(pieces[i], pieces[j])
                    if union.geom_type == "Polygon" and \
                            abs(union.convex_hull.area - union.area) <= 1e-9 * union.area:
                        pieces[i] = union.convex_hull
                        del pieces[j]
                        merged = True
                        break
                if merged:
                    break
        return tuple(_distinct(_ccw([tuple(c) for c in list(p.exterior.coords)[:-1]]))
                     for p in pieces)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax), m."""
        xs, ys = [p[0] for p in self.polygon], [p[1] for p in self.polygon]
        return min(xs), max(xs), min(ys), max(ys)

    def mapped(self, f) -> Obstacle:
        """The same obstacle with every vertex through ``f`` (a rigid motion, m)."""
        return Obstacle(self.name, _ccw([f(p) for p in self.polygon]), self.height_m, self.kind)

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind.value, "height_m": self.height_m,
                "polygon": [list(p) for p in self.polygon]}
