"""A distance field of the obstacles and a disc cover of the car: poses that are certainly free,
found without a polygon test.

The search planner tests thousands of poses per second against every obstacle near them; in a
scene of tens of polygons (TPCAP's cases) the separating-axis tests are most of its time, though
most poses are far from everything. This module answers "is the car certainly clear here?"
from a lookup: the obstacles are rasterised once per search (a cell is occupied where its
centre lies within half a cell diagonal of an obstacle), ``scipy.ndimage.distance_transform_edt``
gives each cell's distance to the nearest occupied one, and the car grown by the margin is
covered by discs on its centre line. A pose whose every disc centre is farther from the
obstacles than the disc's radius is free; any other pose goes to the exact test
(:func:`parksuite.planner.geometry.overlap.overlaps`), so the answer is the exact test's, only
sooner.

Why the bound holds. For a point q in the cell of centre c (|q - c| <= r_c, half the cell's
diagonal) and its nearest obstacle point o (in a cell of centre c', which is occupied since
|o - c'| <= r_c): EDT(c) <= |c - c'| <= d(q) + 2 r_c, so d(q) >= EDT(c) - 2 r_c. Obstacles
outside the grid are at least q's distance to the grid's edge away, at least c's less r_c.
The field keeps the smaller of the two bounds per cell. Every obstacle counts, of any height:
a pose clear of all of them is clear under the 2.5-D rule too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from parksuite.models import Vehicle
from parksuite.models.deferred import Deferred
from parksuite.models.scene import shapely
from parksuite.planner.geometry.car_parts import outline, tyres

ndimage = Deferred("scipy.ndimage")  # only a distance field needs it


class DistanceField:
    """A lower bound on the distance (m) from a point to the nearest of ``obstacles`` (each
    with ``pieces``), on a grid of ``resolution_m`` over ``bounds`` = (x_lo, x_hi, y_lo, y_hi),
    m; minus infinity outside the grid."""

    def __init__(self, obstacles: Sequence, bounds: tuple[float, float, float, float],
                 resolution_m: float) -> None:
        x_lo, x_hi, y_lo, y_hi = bounds
        res = resolution_m
        self.res, self.x0, self.y0 = res, x_lo, y_lo
        nx = max(2, int(math.ceil((x_hi - x_lo) / res)))
        ny = max(2, int(math.ceil((y_hi - y_lo) / res)))
        half_diag = 0.5 * math.sqrt(2.0) * res  # m
        occupied = np.zeros((nx, ny), dtype=bool)
        for o in obstacles:
            for piece in o.pieces:
                self._mark(occupied, shapely.Polygon(piece).buffer(half_diag))
        if occupied.any():
            near = ndimage.distance_transform_edt(~occupied) * res - 2.0 * half_diag
        else:
            near = np.full((nx, ny), np.inf)
        ci, cj = (np.arange(nx) + 0.5) * res, (np.arange(ny) + 0.5) * res
        to_edge = np.minimum.outer(np.minimum(ci, nx * res - ci), np.minimum(cj, ny * res - cj))
        self.lower = np.minimum(near, to_edge - half_diag)

    def _mark(self, grid: np.ndarray, poly) -> None:
        """Set the cells of ``grid`` whose centres lie in ``poly``, within its box only."""
        if poly.is_empty:
            return
        nx, ny = grid.shape
        (px0, py0, px1, py1), res = poly.bounds, self.res
        i0, i1 = max(0, int((px0 - self.x0) / res)), min(nx, int((px1 - self.x0) / res) + 1)
        j0, j1 = max(0, int((py0 - self.y0) / res)), min(ny, int((py1 - self.y0) / res) + 1)
        if i0 < i1 and j0 < j1:
            gx, gy = np.meshgrid(self.x0 + (np.arange(i0, i1) + 0.5) * self.res,
                                 self.y0 + (np.arange(j0, j1) + 0.5) * self.res, indexing="ij")
            grid[i0:i1, j0:j1] |= shapely.contains_xy(poly, gx, gy)

    def _cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.floor((np.asarray(x) - self.x0) / self.res).astype(np.int64)
        j = np.floor((np.asarray(y) - self.y0) / self.res).astype(np.int64)
        nx, ny = self.lower.shape
        return i, j, (i >= 0) & (i < nx) & (j >= 0) & (j < ny)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The bound at points (x, y), m (minus infinity outside the grid)."""
        i, j, on = self._cells(x, y)
        out = np.full(i.shape, -np.inf)
        out[on] = self.lower[i[on], j[on]]
        return out


class CarCover:
    """Discs on the car's centre line that cover its outline and tyres grown by ``margin_m``
    (m): ``count`` discs of one radius, so the car is clear where every disc is."""

    def __init__(self, vehicle: Vehicle, margin_m: float) -> None:
        rects = (outline(vehicle), *tyres(vehicle))
        lon0 = min(r[0] for r in rects) - margin_m
        lon1 = max(r[1] for r in rects) + margin_m
        half = max(max(abs(r[2]), abs(r[3])) for r in rects) + margin_m
        length = lon1 - lon0
        self.count = max(2, int(math.ceil(3.0 * length / (2.0 * half))))
        piece = length / self.count  # each disc covers a piece this long, full width
        self.lon = lon0 + (np.arange(self.count) + 0.5) * piece  # m, from the rear axle
        self.radius_m = math.hypot(0.5 * piece, half)
        self.margin_m = margin_m

    def clear(self, field: DistanceField, x: np.ndarray, y: np.ndarray,
              yaw: np.ndarray) -> np.ndarray:
        """Whether the car is certainly clear at each rear-axle pose (False: not known)."""
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        px = x[:, None] + self.lon[None, :] * c
        py = y[:, None] + self.lon[None, :] * s
        return (field(px, py) > self.radius_m).all(axis=1)


__all__ = ["CarCover", "DistanceField"]
