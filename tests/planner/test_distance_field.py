"""The distance field and the car's disc cover that clear poses before the polygon test: the
field is a lower bound on the true distance (shapely's, computed apart), the discs cover the car
grown by its margin, and the overlap test gives the same answers with the field as without."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from parksuite.models import Obstacle, ObstacleKind, get_scenario
from parksuite.models.scene import check_polygon
from parksuite.planner.geometry.distance_field import CarCover, DistanceField
from parksuite.planner.geometry.overlap import overlaps, prepare

CAR = get_scenario("paper").vehicle
BOUNDS = (-6.0, 6.0, -5.0, 5.0)  # m


def _obstacles(rng: np.random.Generator) -> list[Obstacle]:
    """Random convex and concave polygons (a V), one of them a low kerb, inside BOUNDS."""
    out = []
    for i in range(5):
        cx, cy = rng.uniform(-4.5, 4.5), rng.uniform(-3.5, 3.5)
        r = rng.uniform(0.3, 1.2)
        ang = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(3, 7))))
        pts = [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in ang]
        out.append(Obstacle(f"o{i}", check_polygon(pts), 1.0))
    out.append(Obstacle("v", check_polygon([(-5, -4), (-3, -4), (-3, -2), (-4, -3), (-5, -2)]),
                        1.0))
    out.append(Obstacle("kerb", check_polygon([(1, -4.8), (5, -4.8), (5, -4.5), (1, -4.5)]),
                        0.15, ObstacleKind.KERB))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_field_never_exceeds_the_true_distance_and_stays_close_to_it(seed):
    rng = np.random.default_rng(seed)
    obs = _obstacles(rng)
    res = 0.1
    field = DistanceField(obs, BOUNDS, res)
    union = shapely.union_all([shapely.Polygon(o.polygon) for o in obs])
    x, y = rng.uniform(-6.5, 6.5, 3000), rng.uniform(-5.5, 5.5, 3000)  # some outside the grid
    true = shapely.distance(union, shapely.points(x, y))
    got = field(x, y)
    assert (got <= true + 1e-12).all()  # a lower bound, inside and outside the grid
    # close to it away from the grid's edge: within two cell diagonals (the bound's slack)
    edge = np.minimum.reduce([x - BOUNDS[0], BOUNDS[1] - x, y - BOUNDS[2], BOUNDS[3] - y])
    inner = edge > true + 2 * res
    assert inner.sum() > 1000
    assert (got[inner] >= true[inner] - 2 * math.sqrt(2) * res - 1e-9).all()


def test_the_discs_cover_the_car_grown_by_its_margin():
    rng = np.random.default_rng(3)
    margin = 0.05  # m
    cover = CarCover(CAR, margin)
    lon0, lon1 = -CAR.rear_overhang - margin, CAR.wheelbase + CAR.front_overhang + margin
    half = CAR.width / 2 + margin
    # points of the grown outline, corners included, in the car frame (rear axle at 0)
    px = np.concatenate([rng.uniform(lon0, lon1, 5000), [lon0, lon0, lon1, lon1]])
    py = np.concatenate([rng.uniform(-half, half, 5000), [-half, half, -half, half]])
    d = np.hypot(px[:, None] - cover.lon[None, :], py[:, None])
    assert (d.min(axis=1) <= cover.radius_m + 1e-12).all()
    assert cover.radius_m < 1.2 * half  # tight enough to be of use


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_overlaps_with_the_field_agree_with_the_polygon_test(seed):
    rng = np.random.default_rng(seed)
    obs = _obstacles(rng)
    margin = 0.03  # m
    plain = prepare(CAR, obs)
    fast = prepare(CAR, obs, (BOUNDS, 0.07, margin))
    n = 4000
    x, y = rng.uniform(-7.0, 7.0, n), rng.uniform(-6.0, 6.0, n)  # beyond the grid too
    yaw = rng.uniform(-math.pi, math.pi, n)
    want = overlaps(CAR, plain, x, y, yaw, margin)
    assert 0.2 < want.mean() < 0.8  # both answers are tested
    np.testing.assert_array_equal(overlaps(CAR, fast, x, y, yaw, margin), want)
    # a smaller margin than the cover's is still exact (the cover is conservative for it)
    np.testing.assert_array_equal(overlaps(CAR, fast, x, y, yaw, 0.0),
                                  overlaps(CAR, plain, x, y, yaw, 0.0))
    # and the field does clear poses: every one whose discs are clear of everything by the
    # bound's slack (two cell diagonals), inside the grid (shapely's distances, computed apart)
    cleared = fast.cover.clear(fast.field, x, y, yaw)
    cover, res = fast.cover, 0.07
    cx = x[:, None] + cover.lon[None, :] * np.cos(yaw)[:, None]
    cy = y[:, None] + cover.lon[None, :] * np.sin(yaw)[:, None]
    union = shapely.union_all([shapely.Polygon(o.polygon) for o in obs])
    true = shapely.distance(union, shapely.points(cx, cy))
    edge = np.minimum.reduce([cx - BOUNDS[0], BOUNDS[1] - cx, cy - BOUNDS[2], BOUNDS[3] - cy])
    slack = cover.radius_m + 2 * math.sqrt(2) * res + 1e-9
    must = ((true > slack) & (edge > slack)).all(axis=1)
    assert must.sum() > 20
    assert cleared[must].all() and not (cleared & want).any()
