"""Rectangles of the car against convex polygons: separating-axis overlap and exact distance,
vectorised over poses (:func:`signed_clearance`, :func:`overlap`) and for one pose in scalar
arithmetic (:func:`signed_clearance_one`).

For disjoint convex polygons the distance is the minimum over vertex-edge pairs both ways; on
overlap the signed clearance is minus the smallest overlap of the projections over the axes of
both polygons' edge normals (a penetration depth), as :mod:`parksuite.planner.geometry.footprint`
reports it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from parksuite.planner.geometry.car_parts import Rect


def rect_corners(rect: Rect, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
                 margin: float = 0.0) -> np.ndarray:
    """Corners of ``rect`` (car frame) grown by ``margin`` at rear-axle poses, (n, 4, 2),
    counter-clockwise."""
    lon0, lon1, lat0, lat1 = rect
    lon = np.array([lon1 + margin, lon0 - margin, lon0 - margin, lon1 + margin])
    lat = np.array([lat1 + margin, lat1 + margin, lat0 - margin, lat0 - margin])
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px = x[:, None] + lon[None, :] * c - lat[None, :] * s
    py = y[:, None] + lon[None, :] * s + lat[None, :] * c
    return np.stack([px, py], axis=-1)


def _normals(poly: np.ndarray) -> np.ndarray:
    e = np.roll(poly, -1, axis=-2) - poly
    n = np.stack([e[..., 1], -e[..., 0]], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _min_overlap(corners: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Smallest projection overlap over both shapes' edge normals, (n,); > 0 where the
    interiors intersect."""
    n = corners.shape[0]
    axes = np.concatenate([_normals(corners)[:, :2],
                           np.broadcast_to(_normals(poly), (n, *poly.shape))], axis=1)
    pc = np.einsum("nkd,nvd->nkv", axes, corners)
    pp = np.einsum("nkd,vd->nkv", axes, poly)
    return (np.minimum(pc.max(-1), pp.max(-1)) - np.maximum(pc.min(-1), pp.min(-1))).min(1)


def piece_axes(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A convex piece's edge normals (k, 2) and its projections' (min, max) on them, for
    :func:`rect_overlap` (computed once per piece)."""
    nrm = _normals(poly)
    proj = poly @ nrm.T  # (vertices, k)
    return nrm, proj.min(axis=0), proj.max(axis=0)


@dataclass(frozen=True)
class Pieces:
    """Convex pieces stacked for :func:`rect_overlap`, padded to one vertex count (the last
    vertex repeated: the projections are the same) and one axis count (the first normal
    repeated: the same test again)."""

    vertices: np.ndarray  # (p, v, 2), m
    normals: np.ndarray  # (p, k, 2)
    lo: np.ndarray  # (p, k): each piece's projections' minimum on its normals, m
    hi: np.ndarray  # (p, k): and maximum, m

    @classmethod
    def stack(cls, pieces: Sequence[np.ndarray]) -> Pieces:
        n = max(len(p) for p in pieces)
        verts = np.stack([np.concatenate([p, np.repeat(p[-1:], n - len(p), axis=0)])
                          for p in pieces])
        axes = [piece_axes(p) for p in pieces]

        def pad(a: np.ndarray) -> np.ndarray:
            return np.concatenate([a, np.repeat(a[:1], n - len(a), axis=0)])

        return cls(verts, np.stack([pad(a[0]) for a in axes]),
                   np.stack([pad(a[1]) for a in axes]), np.stack([pad(a[2]) for a in axes]))

    def take(self, idx: np.ndarray) -> Pieces:
        return Pieces(self.vertices[idx], self.normals[idx], self.lo[idx], self.hi[idx])


def rect_overlap(rect: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
                 margin: float, pieces: Pieces) -> np.ndarray:
    """:func:`overlap` of car rectangles ``rect`` (n, 4) grown by ``margin`` at rear-axle
    poses (n,) against convex ``pieces`` (n of them), pair by pair: the separating-axis test
    on the car's two axes (its projections are intervals about the pose) and the pieces' edge
    normals, in one vectorised pass over all the pairs."""
    lon0, lon1, lat0, lat1 = (rect[:, i] for i in range(4))
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    vx, vy = pieces.vertices[..., 0], pieces.vertices[..., 1]  # (n, v)
    # the car's own axes: heading u = (c, s) and its left n = (-s, c)
    pu, pn = vx * c + vy * s, -vx * s + vy * c
    ou, on = x * c[:, 0] + y * s[:, 0], -x * s[:, 0] + y * c[:, 0]
    sep = ((pu.max(1) < ou + lon0 - margin) | (pu.min(1) > ou + lon1 + margin)
           | (pn.max(1) < on + lat0 - margin) | (pn.min(1) > on + lat1 + margin))
    lon = np.stack([lon1 + margin, lon0 - margin, lon0 - margin, lon1 + margin], axis=1)
    lat = np.stack([lat1 + margin, lat1 + margin, lat0 - margin, lat0 - margin], axis=1)
    cx = x[:, None] + lon * c - lat * s  # (n, 4)
    cy = y[:, None] + lon * s + lat * c
    nrm = pieces.normals
    proj = cx[:, :, None] * nrm[:, None, :, 0] + cy[:, :, None] * nrm[:, None, :, 1]
    sep |= ((proj.max(1) < pieces.lo) | (proj.min(1) > pieces.hi)).any(axis=1)
    return ~sep


_NEXT = np.array([1, 2, 3, 0])  # each rectangle corner's successor (counter-clockwise)


@functools.lru_cache(maxsize=1024)
def piece_data(poly: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, ...]:
    """:func:`_piece_arrays` of an obstacle's piece, once per piece (pieces are constant)."""
    return _piece_arrays(np.array(poly, dtype=float))


def _piece_arrays(poly: np.ndarray) -> tuple[np.ndarray, ...]:
    """A convex polygon's vertices (x, y), edges (x, y), squared edge lengths, unit edge
    normals (x, y) and its projections' (min, max) on them: what :func:`signed_clearance`
    needs of it."""
    px, py = poly[:, 0], poly[:, 1]
    ex, ey = np.roll(px, -1) - px, np.roll(py, -1) - py
    norm = np.sqrt(ey * ey + ex * ex)
    nx, ny = ey / norm, -ex / norm
    proj = px[:, None] * nx[None, :] + py[:, None] * ny[None, :]  # (vertices, normals)
    return (px, py, ex, ey, np.maximum(ex * ex + ey * ey, 1e-300), nx, ny, proj.min(0),
            proj.max(0))


def signed_clearance(corners: np.ndarray,
                     poly: np.ndarray | tuple[tuple[float, float], ...]) -> np.ndarray:
    """Signed clearance (m) of each rectangle (n, 4, 2) to the convex polygon (m, 2): an
    obstacle's piece as its tuple of vertices (its data computed once) or an array.

    Overlap: the separating-axis test on the rectangle's two edge normals and the polygon's;
    distance: the smallest vertex-to-edge distance both ways (each vertex against each edge,
    the projection clamped to the segment). In plain broadcast arithmetic over (pose, vertex,
    edge): at a few poses a call costs its numpy operations, so there are few.
    """
    px, py, ex, ey, ee, nx, ny, plo, phi = (piece_data(poly) if isinstance(poly, tuple)
                                            else _piece_arrays(np.asarray(poly, dtype=float)))
    n = corners.shape[0]
    cx, cy = corners[..., 0], corners[..., 1]  # (n, 4)
    fx, fy = cx[:, _NEXT] - cx, cy[:, _NEXT] - cy  # the rectangle's edges
    ov = np.full(n, np.inf)
    for k in (0, 1):  # the rectangle's two axes
        ax, ay = fy[:, k:k + 1], -fx[:, k:k + 1]
        norm = np.sqrt(ax * ax + ay * ay)
        ax, ay = ax / norm, ay / norm
        pc, pp = cx * ax + cy * ay, px * ax + py * ay  # (n, 4), (n, m)
        ov = np.minimum(ov, np.minimum(pc.max(1), pp.max(1)) - np.maximum(pc.min(1), pp.min(1)))
    pc = cx[:, :, None] * nx + cy[:, :, None] * ny  # (n, 4, m): on the polygon's axes
    ov = np.minimum(ov, (np.minimum(pc.max(1), phi) - np.maximum(pc.min(1), plo)).min(1))
    # the polygon's vertices to the rectangle's edges, (n, m, 4)
    ax, ay, bx, by = cx[:, None, :], cy[:, None, :], fx[:, None, :], fy[:, None, :]
    qx, qy = px[None, :, None], py[None, :, None]
    t = np.clip(((qx - ax) * bx + (qy - ay) * by) / np.maximum(bx * bx + by * by, 1e-300),
                0.0, 1.0)
    dx, dy = qx - (ax + t * bx), qy - (ay + t * by)
    d1 = (dx * dx + dy * dy).reshape(n, -1).min(1)
    # the rectangle's vertices to the polygon's edges, (n, 4, m)
    qx, qy = cx[:, :, None], cy[:, :, None]
    t = np.clip(((qx - px) * ex + (qy - py) * ey) / ee, 0.0, 1.0)
    dx, dy = qx - (px + t * ex), qy - (py + t * ey)
    d2 = (dx * dx + dy * dy).reshape(n, -1).min(1)
    return np.where(ov > 0.0, -ov, np.sqrt(np.minimum(d1, d2)))


def overlap(corners: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Whether each rectangle (n, 4, 2) overlaps the convex polygon (m, 2), (n,) bool."""
    return _min_overlap(corners, poly) > 0.0


def signed_clearance_one(rect: Rect, x: float, y: float, yaw: float,
                         poly: tuple[tuple[float, float], ...]) -> float:
    """:func:`signed_clearance` for one pose, in scalar arithmetic."""
    c, s = math.cos(yaw), math.sin(yaw)
    lon0, lon1, lat0, lat1 = rect
    car = [(x + lo * c - la * s, y + lo * s + la * c)
           for lo, la in ((lon1, lat1), (lon0, lat1), (lon0, lat0), (lon1, lat0))]
    overlap_min = math.inf
    for shape in (car, poly):
        for i in range(len(shape)):
            (ax, ay), (bx, by) = shape[i], shape[(i + 1) % len(shape)]
            nx, ny = by - ay, ax - bx
            norm = math.hypot(nx, ny)
            nx, ny = nx / norm, ny / norm
            p1 = [px * nx + py * ny for px, py in car]
            p2 = [px * nx + py * ny for px, py in poly]
            overlap_min = min(overlap_min, min(max(p1), max(p2)) - max(min(p1), min(p2)))
    if overlap_min > 0.0:
        return -overlap_min
    best = math.inf
    for pts, shape in ((car, poly), (poly, car)):
        for px, py in pts:
            for i in range(len(shape)):
                (ax, ay), (bx, by) = shape[i], shape[(i + 1) % len(shape)]
                ex, ey = bx - ax, by - ay
                t = min(max(((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-300),
                            0.0), 1.0)
                best = min(best, math.hypot(px - ax - t * ex, py - ay - t * ey))
    return best
