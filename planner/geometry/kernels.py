"""The collision geometry's inner loops compiled by numba: the (car part, convex piece) overlap
test and the disc cover's lookup of :func:`parksuite.planner.geometry.overlap.overlaps`, and the
distance from the turned tyres (:mod:`parksuite.planner.geometry.steer_sweep`) to the obstacles.

Why kernels: a search over a TPCAP scene asks for a few hundred (pose, pair) tests at a time,
thousands of times a plan; through numpy each batch costs ~0.6 ms, most of it call overhead on
small arrays (about forty array operations per batch), and no numpy or scipy routine fuses the
separating-axis test. A plan's tyre check measures thousands of octagons against the
obstacles, about 30 us each through shapely (GEOS). The overlap loops do the arithmetic of
:func:`parksuite.planner.geometry.convex.rect_overlap` and
:meth:`parksuite.planner.geometry.distance_field.CarCover.clear` in the same order on the same
inputs (the cosines and sines come from numpy), so their answers are the numpy passes' to the bit;
the tyres' distances agree with shapely's to rounding (``tests/planner/test_geometry_kernels.py``).
"""

from __future__ import annotations

import numba
import numpy as np

jit = numba.njit(cache=True, nogil=True)


@jit
def _pair_hit(xi: float, yi: float, ci: float, si: float, margin: float, rects: np.ndarray,
              vertices: np.ndarray, normals: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              box_lo: np.ndarray, box_hi: np.ndarray, reach_m: np.ndarray) -> bool:
    """Whether the car part of some pair, grown by ``margin`` (m), overlaps that pair's piece
    at the rear-axle pose (xi, yi) m, heading cosine ci and sine si."""
    n_pairs, n_vert, n_axes = vertices.shape[0], vertices.shape[1], normals.shape[1]
    ou = xi * ci + yi * si
    on = -xi * si + yi * ci
    for p in range(n_pairs):
        r = reach_m[p] + margin
        if (xi < box_lo[p, 0] - r or xi > box_hi[p, 0] + r or yi < box_lo[p, 1] - r
                or yi > box_hi[p, 1] + r):
            continue
        lon0, lon1, lat0, lat1 = rects[p, 0], rects[p, 1], rects[p, 2], rects[p, 3]
        # the piece's projections on the car's heading u = (c, s) and its left (-s, c)
        u_min, u_max, n_min, n_max = np.inf, -np.inf, np.inf, -np.inf
        for k in range(n_vert):
            vx, vy = vertices[p, k, 0], vertices[p, k, 1]
            pu = vx * ci + vy * si
            pn = -vx * si + vy * ci
            u_min, u_max = min(u_min, pu), max(u_max, pu)
            n_min, n_max = min(n_min, pn), max(n_max, pn)
        if (u_max < ou + lon0 - margin or u_min > ou + lon1 + margin
                or n_max < on + lat0 - margin or n_min > on + lat1 + margin):
            continue
        # the car part's corners (counter-clockwise) on the piece's edge normals
        apart = False
        for k in range(n_axes):
            nx, ny = normals[p, k, 0], normals[p, k, 1]
            c_min, c_max = np.inf, -np.inf
            for q in range(4):
                lon = lon1 + margin if q == 0 or q == 3 else lon0 - margin
                lat = lat1 + margin if q < 2 else lat0 - margin
                pr = (xi + lon * ci - lat * si) * nx + (yi + lon * si + lat * ci) * ny
                c_min, c_max = min(c_min, pr), max(c_max, pr)
            if c_max < lo[p, k] or c_min > hi[p, k]:
                apart = True
                break
        if not apart:
            return True
    return False


@jit
def pairs_hit(x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray, margin: float,
              rects: np.ndarray, vertices: np.ndarray, normals: np.ndarray, lo: np.ndarray,
              hi: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray, reach_m: np.ndarray,
              todo: np.ndarray, hit: np.ndarray) -> None:
    """Set ``hit[i]`` where the car part of some pair, grown by ``margin`` (m), overlaps that
    pair's piece at rear-axle pose i (x, y in m; c, s its heading's cosine and sine); only
    poses with ``todo[i]`` and not ``hit[i]`` are tested. The arrays are
    :class:`~parksuite.planner.geometry.overlap.Pairs`' (rects (p, 4), vertices (p, v, 2),
    normals (p, k, 2), lo and hi (p, k), box_lo and box_hi (p, 2), reach_m (p,))."""
    for i in range(x.shape[0]):
        if todo[i] and not hit[i]:
            hit[i] = _pair_hit(x[i], y[i], c[i], s[i], margin, rects, vertices, normals, lo,
                               hi, box_lo, box_hi, reach_m)


@jit
def _cover_clear(xi: float, yi: float, ci: float, si: float, lon: np.ndarray, radius_m: float,
                 lower: np.ndarray, x0: float, y0: float, res: float) -> bool:
    """Whether every disc of the car's cover is clear on the field at the pose."""
    nx, ny = lower.shape[0], lower.shape[1]
    for k in range(lon.shape[0]):
        gi = int(np.floor((xi + lon[k] * ci - x0) / res))
        gj = int(np.floor((yi + lon[k] * si - y0) / res))
        if gi < 0 or gi >= nx or gj < 0 or gj >= ny or not lower[gi, gj] > radius_m:
            return False
    return True


@jit
def cover_unsure(x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray, lon: np.ndarray,
                 radius_m: float, lower: np.ndarray, x0: float, y0: float, res: float
                 ) -> np.ndarray:
    """Where the car's disc cover is not certainly clear at rear-axle poses (x, y in m; c, s
    the heading's cosine and sine):
    :meth:`parksuite.planner.geometry.distance_field.CarCover.clear` negated, for discs ``lon``
    (m ahead of the rear axle) of ``radius_m`` on the field's bound ``lower`` (cells of ``res``
    m from (x0, y0), m)."""
    out = np.zeros(x.shape[0], dtype=np.bool_)
    for i in range(x.shape[0]):
        out[i] = not _cover_clear(x[i], y[i], c[i], s[i], lon, radius_m, lower, x0, y0, res)
    return out


@jit
def rows_free(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, c: np.ndarray, s: np.ndarray,
              area: np.ndarray, max_yaw: float, margin: float, lon: np.ndarray,
              radius_m: float, lower: np.ndarray, x0: float, y0: float, res: float,
              rects: np.ndarray, vertices: np.ndarray, normals: np.ndarray, lo: np.ndarray,
              hi: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray, reach_m: np.ndarray
              ) -> np.ndarray:
    """Whether every pose of each row (rows, poses: a search node's child's sub-steps) lies
    in ``area`` = (x_lo, x_hi, y_lo, y_hi) m with |yaw| <= ``max_yaw`` rad and clears the
    pieces by ``margin`` (m): the cover's lookup first, the pair test where it is unsure."""
    rows, n = x.shape[0], x.shape[1]
    ok = np.ones(rows, dtype=np.bool_)
    for r in range(rows):
        for k in range(n):
            if (x[r, k] < area[0] or x[r, k] > area[1] or y[r, k] < area[2]
                    or y[r, k] > area[3] or abs(yaw[r, k]) > max_yaw):
                ok[r] = False
                break
        if not ok[r]:
            continue
        for k in range(n):
            if _cover_clear(x[r, k], y[r, k], c[r, k], s[r, k], lon, radius_m, lower, x0, y0,
                            res):
                continue
            if _pair_hit(x[r, k], y[r, k], c[r, k], s[r, k], margin, rects, vertices,
                         normals, lo, hi, box_lo, box_hi, reach_m):
                ok[r] = False
                break
    return ok


@jit
def _segment_gap(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance (m) from point p to the segment a-b."""
    ex, ey = bx - ax, by - ay
    t = ((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-300)
    t = min(max(t, 0.0), 1.0)
    dx, dy = px - (ax + t * ex), py - (ay + t * ey)
    return np.sqrt(dx * dx + dy * dy)


@jit
def _apart(ax: np.ndarray, ay: np.ndarray, na: int, bx: np.ndarray, by: np.ndarray,
           nb: int) -> bool:
    """Whether an edge normal of convex polygon a (its first ``na`` vertices) separates it
    from convex polygon b (its first ``nb``) with a gap."""
    for e in range(na):
        f = (e + 1) % na
        nx, ny = ay[f] - ay[e], ax[e] - ax[f]
        a_lo, a_hi, b_lo, b_hi = np.inf, -np.inf, np.inf, -np.inf
        for k in range(na):
            pr = ax[k] * nx + ay[k] * ny
            a_lo, a_hi = min(a_lo, pr), max(a_hi, pr)
        for k in range(nb):
            pr = bx[k] * nx + by[k] * ny
            b_lo, b_hi = min(b_lo, pr), max(b_hi, pr)
        if a_hi < b_lo or b_hi < a_lo:
            return True
    return False


@jit
def _convex_gap(xa: np.ndarray, ya: np.ndarray, na: int, xb: np.ndarray, yb: np.ndarray,
                nb: int) -> float:
    """Distance (m) between convex polygons a and b (first ``na``, ``nb`` vertices); 0 where
    they touch or overlap: the least vertex-to-edge distance both ways where an edge normal
    of either separates them."""
    if not (_apart(xa, ya, na, xb, yb, nb) or _apart(xb, yb, nb, xa, ya, na)):
        return 0.0
    d = np.inf
    for k in range(na):
        for e in range(nb):
            f = (e + 1) % nb
            d = min(d, _segment_gap(xa[k], ya[k], xb[e], yb[e], xb[f], yb[f]))
    for k in range(nb):
        for e in range(na):
            f = (e + 1) % na
            d = min(d, _segment_gap(xb[k], yb[k], xa[e], ya[e], xa[f], ya[f]))
    return d


@jit
def nearest_piece(ax: np.ndarray, ay: np.ndarray, vertices: np.ndarray, counts: np.ndarray,
                  box_lo: np.ndarray, box_hi: np.ndarray, reach_m: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """For each convex polygon i (vertices ``ax[i], ay[i]``, m), its distance (m; 0 where it
    touches or overlaps) to the nearest convex piece within ``reach_m`` and that piece's
    index; ``reach_m`` and -1 where none is. Pieces: ``vertices`` (p, v, 2), the first
    ``counts[j]`` of row j used, with their bounding boxes ``box_lo``, ``box_hi`` (p, 2): a
    piece whose box is farther from the polygon's box than the reach or the nearest so far
    is not measured."""
    n, na = ax.shape[0], ax.shape[1]
    dist = np.full(n, reach_m)
    which = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        xa, ya = ax[i], ay[i]
        lo_x, hi_x, lo_y, hi_y = xa.min(), xa.max(), ya.min(), ya.max()
        best, arg = np.inf, -1
        for j in range(vertices.shape[0]):
            gx = max(box_lo[j, 0] - hi_x, lo_x - box_hi[j, 0], 0.0)
            gy = max(box_lo[j, 1] - hi_y, lo_y - box_hi[j, 1], 0.0)
            if np.sqrt(gx * gx + gy * gy) > min(best, reach_m):
                continue
            d = _convex_gap(xa, ya, na, vertices[j, :, 0], vertices[j, :, 1], counts[j])
            if d <= reach_m and d < best:
                best, arg = d, j
        if arg >= 0:
            dist[i], which[i] = best, arg
    return dist, which


@jit
def _signed_clearance(cx: np.ndarray, cy: np.ndarray, p: int, px: np.ndarray,
                      py: np.ndarray, ex: np.ndarray, ey: np.ndarray, ee: np.ndarray,
                      nx: np.ndarray, ny: np.ndarray, plo: np.ndarray, phi: np.ndarray,
                      m: int) -> float:
    """:func:`parksuite.planner.geometry.convex.signed_clearance` of one rectangle (corners
    ``cx, cy``, counter-clockwise) to piece ``p`` (its first ``m`` vertices of the
    ``_piece_arrays`` rows), in the same arithmetic."""
    ov = np.inf
    for k in range(2):  # the rectangle's two axes
        ax, ay = cy[k + 1] - cy[k], -(cx[k + 1] - cx[k])
        norm = np.sqrt(ax * ax + ay * ay)
        ax, ay = ax / norm, ay / norm
        c_lo, c_hi, p_lo, p_hi = np.inf, -np.inf, np.inf, -np.inf
        for q in range(4):
            pr = cx[q] * ax + cy[q] * ay
            c_lo, c_hi = min(c_lo, pr), max(c_hi, pr)
        for v in range(m):
            pr = px[p, v] * ax + py[p, v] * ay
            p_lo, p_hi = min(p_lo, pr), max(p_hi, pr)
        ov = min(ov, min(c_hi, p_hi) - max(c_lo, p_lo))
    for e in range(m):  # the piece's axes
        c_lo, c_hi = np.inf, -np.inf
        for q in range(4):
            pr = cx[q] * nx[p, e] + cy[q] * ny[p, e]
            c_lo, c_hi = min(c_lo, pr), max(c_hi, pr)
        ov = min(ov, min(c_hi, phi[p, e]) - max(c_lo, plo[p, e]))
    if ov > 0.0:
        return -ov
    d = np.inf
    for v in range(m):  # the piece's vertices to the rectangle's edges
        for q in range(4):
            r = (q + 1) % 4
            bx, by = cx[r] - cx[q], cy[r] - cy[q]
            t = ((px[p, v] - cx[q]) * bx + (py[p, v] - cy[q]) * by) / max(bx * bx + by * by,
                                                                           1e-300)
            t = min(max(t, 0.0), 1.0)
            dx, dy = px[p, v] - (cx[q] + t * bx), py[p, v] - (cy[q] + t * by)
            d = min(d, dx * dx + dy * dy)
    for q in range(4):  # the rectangle's vertices to the piece's edges
        for e in range(m):
            t = ((cx[q] - px[p, e]) * ex[p, e] + (cy[q] - py[p, e]) * ey[p, e]) / ee[p, e]
            t = min(max(t, 0.0), 1.0)
            dx, dy = cx[q] - (px[p, e] + t * ex[p, e]), cy[q] - (py[p, e] + t * ey[p, e])
            d = min(d, dx * dx + dy * dy)
    return np.sqrt(d)


@jit
def obstacle_minima(x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray,
                    rects: np.ndarray, owner: np.ndarray, counts: np.ndarray, px: np.ndarray,
                    py: np.ndarray, ex: np.ndarray, ey: np.ndarray, ee: np.ndarray,
                    nx: np.ndarray, ny: np.ndarray, plo: np.ndarray, phi: np.ndarray,
                    box_lo: np.ndarray, box_hi: np.ndarray, reach_m: np.ndarray,
                    n_obstacles: int) -> np.ndarray:
    """Each obstacle's least signed clearance (m) over the rear-axle poses (x, y in m; c, s
    the heading's cosine and sine) and over its (car part ``rects[p]``, convex piece p) pairs
    (``owner[p]`` the obstacle), exactly, by branch and bound: a pair is measured at a pose
    unless the rear axle's distance to the piece's box less the part's reach (a lower bound,
    less 1e-9 m for rounding) exceeds the obstacle's least so far, or 0 while that is an
    overlap (a penetration depth has no bound)."""
    best = np.full(n_obstacles, np.inf)
    cx = np.empty(4)
    cy = np.empty(4)
    for i in range(x.shape[0]):
        xi, yi, ci, si = x[i], y[i], c[i], s[i]
        for p in range(rects.shape[0]):
            o = owner[p]
            gx = max(box_lo[p, 0] - xi, xi - box_hi[p, 0], 0.0)
            gy = max(box_lo[p, 1] - yi, yi - box_hi[p, 1], 0.0)
            if np.sqrt(gx * gx + gy * gy) - reach_m[p] - 1e-9 > max(best[o], 0.0):
                continue
            lon0, lon1, lat0, lat1 = rects[p, 0], rects[p, 1], rects[p, 2], rects[p, 3]
            for q in range(4):  # rect_corners' order: (lon1, lat1), (lon0, lat1), ...
                lon = lon1 if q == 0 or q == 3 else lon0
                lat = lat1 if q < 2 else lat0
                cx[q] = xi + lon * ci - lat * si
                cy[q] = yi + lon * si + lat * ci
            best[o] = min(best[o], _signed_clearance(cx, cy, p, px, py, ex, ey, ee, nx, ny,
                                                     plo, phi, counts[p]))
    return best
