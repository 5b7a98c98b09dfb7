"""The holonomic-with-obstacles heuristic of Hybrid A* (Dolgov, Thrun, Montemerlo and Diebel,
IJRR 29(5), 2010, sec. 3.1): the shortest 8-connected grid distance from every cell to the
search's target, around the obstacles, for a point whose disc of ``radius_m`` must stay clear.

The grid covers the search area at ``resolution_m``; a cell is blocked where the distance from
its centre to the nearest obstacle cell (``scipy.ndimage.distance_transform_edt``) is under
``radius_m``; the distances come from ``scipy.sparse.csgraph.dijkstra`` over the free cells.
A cell with no way to the target (blocked, or walled off) has no value, and the search uses its
other heuristic there. The car's rear axle is the point; the disc is the car's half-width, the
narrowest it can be across a gap, so the grid never calls a gap the car can drive through
blocked (it may call one open that the car cannot turn in: the search finds that out).

Written here rather than taken from a library: the two scipy calls are the algorithm; what is
left is the rasterisation (shapely) and the lookup.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from parksuite.models.deferred import Deferred
from parksuite.models.scene import shapely

# imported by a search's heuristic, not at every command's start
ndimage = Deferred("scipy.ndimage")
sparse = Deferred("scipy.sparse")
csgraph = Deferred("scipy.sparse.csgraph")


class GridHeuristic:
    """Cost-to-go (m) from a point to ``target`` (x, y) around ``obstacles`` (with
    ``pieces``), on a grid over ``bounds`` = (x_lo, x_hi, y_lo, y_hi), m."""

    def __init__(self, obstacles: Sequence, bounds: tuple[float, float, float, float],
                 target: tuple[float, float], radius_m: float, resolution_m: float) -> None:
        x_lo, x_hi, y_lo, y_hi = bounds
        self.res, self.x0, self.y0 = resolution_m, x_lo, y_lo
        nx = max(2, int(math.ceil((x_hi - x_lo) / resolution_m)))
        ny = max(2, int(math.ceil((y_hi - y_lo) / resolution_m)))
        xs = x_lo + (np.arange(nx) + 0.5) * resolution_m
        ys = y_lo + (np.arange(ny) + 0.5) * resolution_m
        occupied = np.zeros((nx, ny), dtype=bool)
        for o in obstacles:
            for piece in o.pieces:
                # the cells about the piece's box (a cell more each way) hold every centre in it
                (px0, py0), (px1, py1) = np.min(piece, axis=0), np.max(piece, axis=0)
                i0, i1 = max(0, int((px0 - x_lo) // resolution_m) - 1), min(
                    nx, int((px1 - x_lo) // resolution_m) + 2)
                j0, j1 = max(0, int((py0 - y_lo) // resolution_m) - 1), min(
                    ny, int((py1 - y_lo) // resolution_m) + 2)
                if i0 < i1 and j0 < j1:
                    gx, gy = np.meshgrid(xs[i0:i1], ys[j0:j1], indexing="ij")
                    occupied[i0:i1, j0:j1] |= shapely.contains_xy(shapely.Polygon(piece), gx, gy)
        clear = ndimage.distance_transform_edt(~occupied) * resolution_m
        free = clear >= radius_m
        self.cost = np.full((nx, ny), np.inf)
        ti, tj = self._cell(*target)
        if not (0 <= ti < nx and 0 <= tj < ny) or not free[ti, tj]:
            return  # the target is blocked on the grid: no values, the other heuristic rules
        idx = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, w = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each edge once (undirected)
            src = (slice(max(0, -di), nx - max(0, di)), slice(max(0, -dj), ny - max(0, dj)))
            dst = (slice(max(0, di), nx - max(0, -di)), slice(max(0, dj), ny - max(0, -dj)))
            ok = free[src] & free[dst]
            rows.append(idx[src][ok])
            cols.append(idx[dst][ok])
            w.append(np.full(int(ok.sum()), math.hypot(di, dj) * resolution_m))
        graph = sparse.coo_matrix((np.concatenate(w), (np.concatenate(rows),
                                                        np.concatenate(cols))),
                                  shape=(nx * ny, nx * ny)).tocsr()
        dist = csgraph.dijkstra(graph, directed=False, indices=int(idx[ti, tj]))
        self.cost = dist.reshape(nx, ny)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        return int((x - self.x0) // self.res), int((y - self.y0) // self.res)

    def __call__(self, x: float, y: float) -> float:
        """The grid distance from (x, y) to the target, m (inf where there is none)."""
        i, j = self._cell(x, y)
        if 0 <= i < self.cost.shape[0] and 0 <= j < self.cost.shape[1]:
            return float(self.cost[i, j])
        return math.inf
