"""Whether the car overlaps any obstacle at many poses: the planners' collision test.

The exact test is the separating-axis test of each car part (the whole outline, or the parts
an obstacle's height reaches under the 2.5-D rule of :mod:`parksuite.planner.geometry.car_parts`)
against each convex piece of each obstacle, vectorised over poses: axis-aligned boxes that touch the
whole outline in one pass (:func:`_overlaps_boxes`), every other (part, piece) pair within the
part's reach of the poses stacked into one pass
(:func:`parksuite.planner.geometry.convex.rect_overlap`). A prepared set of obstacles
(:func:`prepare`) may carry a distance field and the car's disc cover
(:mod:`parksuite.planner.geometry.distance_field`), which clear most poses of a large scene before
any polygon test; the answers are the exact test's either way.
:func:`parksuite.planner.geometry.footprint.clearance`'s sign agrees with it (``min_clearance_m <
margin`` where the car grown by ``margin`` overlaps).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parksuite.models import Box, Vehicle
from parksuite.models.deferred import Deferred
from parksuite.planner.geometry.car_parts import outline, parts_touching
from parksuite.planner.geometry.convex import Pieces, rect_overlap
from parksuite.planner.geometry.distance_field import CarCover, DistanceField

# numba: 0.2-0.4 s to import; only a search over polygons does enough pair tests to repay it
kernels = Deferred("parksuite.planner.geometry.kernels")


def is_whole_box(vehicle: Vehicle, obstacle) -> bool:
    """A box that every part of the car touches: the original rectangle-to-box check."""
    return isinstance(obstacle, Box) and parts_touching(vehicle, obstacle.height_m) == (
        outline(vehicle),)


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
    polygon test (:mod:`parksuite.planner.geometry.distance_field`; used where its margin is at
    least the test's)."""

    boxes: np.ndarray
    pairs: Pairs
    field: DistanceField | None = None
    cover: CarCover | None = None


def prepare(vehicle: Vehicle, obstacles: Sequence,
            field: tuple[tuple[float, float, float, float], float, float] | None = None
            ) -> Prepared:
    """``obstacles`` ready for :func:`overlaps`; with ``field`` = (bounds, resolution_m,
    margin_m), a :class:`~parksuite.planner.geometry.distance_field.DistanceField` over those bounds
    (m) and the car's cover for that margin."""
    whole = [o for o in obstacles if is_whole_box(vehicle, o)]
    pairs = Pairs.of([(rect, piece) for o in obstacles if not is_whole_box(vehicle, o)
                      for rect in parts_touching(vehicle, o.height_m) for piece in o.pieces])
    boxes = box_array(whole) if whole else np.zeros((0, 4))
    if field is None:
        return Prepared(boxes, pairs)
    bounds, resolution_m, margin_m = field
    return Prepared(boxes, pairs, DistanceField(obstacles, bounds, resolution_m),
                    CarCover(vehicle, margin_m))


@functools.lru_cache(maxsize=64)
def _prepared(vehicle: Vehicle, obstacles: tuple) -> Prepared:
    """:func:`prepare` of a scenario's obstacles, once per process: the smoother and the
    plan checks ask with the same ones many times (the key is every obstacle and the car)."""
    return prepare(vehicle, obstacles)


class KernelSwitch:
    """Which pass answers :func:`overlaps` (and the search's children,
    :meth:`parksuite.planner.search.space.SearchSpace.free_children`): numpy's until this
    process has tested ``numpy_pairs`` (pose, pair) candidates, then the compiled kernels
    (:mod:`parksuite.planner.geometry.kernels`); at once where numba is loaded already (a
    plan's tyre check, a filter or the annealing loaded it). The switch is a ski rental:
    numpy's ~1.5-2.5 us a pair over 100,000 pairs costs about what importing numba and loading
    the kernels does, so a process that never needs them pays nothing for them and one that
    does pays at most twice the least. Both give the same answers to the bit
    (``tests/planner/test_geometry_kernels.py``), so the choice is speed alone."""

    def __init__(self, numpy_pairs: int = 100_000) -> None:
        self.numpy_pairs, self.tested = numpy_pairs, 0

    def compiled(self) -> bool:
        """Whether the next candidates go to the kernel (numpy's pass adds its count to
        ``tested``)."""
        return self.tested >= self.numpy_pairs or "numba" in sys.modules


KERNEL_SWITCH = KernelSwitch()


def overlaps(vehicle: Vehicle, obstacles, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
             margin: float = 0.0) -> np.ndarray:
    """Whether the car grown by ``margin`` (m, on every side) overlaps any obstacle at each
    rear-axle pose, under the 2.5-D rule: ``obstacles`` a sequence, :func:`prepare`'s
    :class:`Prepared` (the search planner prepares once) or :func:`box_array`'s rows (boxes
    the whole outline touches)."""
    if isinstance(obstacles, np.ndarray):
        return _overlaps_boxes(vehicle, obstacles, x, y, yaw, margin)
    prep = obstacles if isinstance(obstacles, Prepared) else _prepared(vehicle,
                                                                      tuple(obstacles))
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    if KERNEL_SWITCH.compiled():
        return _overlaps_compiled(vehicle, prep, x, y, yaw, margin)
    return _overlaps_numpy(vehicle, prep, x, y, yaw, margin)


def _overlaps_numpy(vehicle: Vehicle, prep: Prepared, x: np.ndarray, y: np.ndarray,
                    yaw: np.ndarray, margin: float) -> np.ndarray:
    """:func:`overlaps`' answer through numpy: the cover's lookup, then the boxes' pass and
    every (pose, pair) within reach in one separating-axis pass."""
    if prep.field is not None and prep.cover.margin_m >= margin:  # type: ignore[union-attr]
        unsure = np.flatnonzero(~prep.cover.clear(prep.field, x, y, yaw))  # type: ignore
        hit = np.zeros(x.shape, dtype=bool)
        if unsure.size:
            hit[unsure] = _overlaps_numpy(vehicle, dataclasses.replace(prep, field=None),
                                          x[unsure], y[unsure], yaw[unsure], margin)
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
    KERNEL_SWITCH.tested += int(near.sum())
    pose, pair = np.nonzero(near)  # every (pose, pair) within reach, tested in one pass
    if pose.size:
        ov = rect_overlap(pairs.rects[pair], x[pose], y[pose], yaw[pose], margin,
                          pairs.pieces.take(pair))
        hit[pose[ov]] = True
    return hit


def _overlaps_compiled(vehicle: Vehicle, prep: Prepared, x: np.ndarray, y: np.ndarray,
                       yaw: np.ndarray, margin: float) -> np.ndarray:
    """:func:`overlaps`' answer through the kernels of
    :mod:`parksuite.planner.geometry.kernels` (the cover's lookup and the pair tests),
    the boxes through numpy's pass."""
    x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)
    c, s = np.cos(yaw), np.sin(yaw)
    field, cover = prep.field, prep.cover
    if field is not None and cover.margin_m >= margin:  # type: ignore[union-attr]
        todo = kernels.cover_unsure(x, y, c, s, cover.lon, cover.radius_m,  # type: ignore
                                            field.lower, field.x0, field.y0, field.res)
    else:
        todo = np.ones(x.shape, dtype=bool)
    hit = np.zeros(x.shape, dtype=bool)
    if len(prep.boxes) and todo.any():
        hit[todo] = _overlaps_boxes(vehicle, prep.boxes, x[todo], y[todo], yaw[todo], margin)
    pairs = prep.pairs
    if len(pairs):
        kernels.pairs_hit(x, y, c, s, float(margin), pairs.rects, pairs.pieces.vertices,
                                  pairs.pieces.normals, pairs.pieces.lo, pairs.pieces.hi,
                                  pairs.lo, pairs.hi, pairs.reach_m, todo, hit)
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
