"""Scene obstacles: polygons checked with one-line errors, concave ones split into convex pieces
that cover them exactly, and ``[[obstacles]]`` tables in a scenario file."""

from __future__ import annotations

import math

import pytest
import shapely

from parksuite.models import ObstacleKind, ScenarioError, scenario_from_dict
from parksuite.models.scene import Obstacle, check_polygon

CONCAVE = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (2.0, 1.0), (0.0, 3.0)]  # a V, m
L_SHAPE = [(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (1.0, 1.0), (1.0, 2.5), (0.0, 2.5)]


@pytest.mark.parametrize("points", [CONCAVE, L_SHAPE, L_SHAPE[::-1]])
def test_convex_pieces_cover_the_polygon_exactly(points):
    ob = Obstacle("o", check_polygon(points), 1.0)
    union = shapely.union_all([shapely.Polygon(p) for p in ob.pieces])
    assert union.symmetric_difference(shapely.Polygon(points)).area < 1e-9
    assert sum(shapely.Polygon(p).area for p in ob.pieces) == pytest.approx(
        shapely.Polygon(points).area, rel=1e-12)  # no overlaps between pieces
    for p in ob.pieces:  # each convex and counter-clockwise
        poly = shapely.Polygon(p)
        assert poly.convex_hull.area == pytest.approx(poly.area, rel=1e-12)
        assert shapely.is_ccw(poly.exterior)
    assert 1 < len(ob.pieces) <= 3


def test_a_convex_polygon_is_one_piece_and_stored_counter_clockwise():
    ob = Obstacle("o", check_polygon([(0, 0), (0, 1), (2, 1), (2, 0)]), 1.0)
    assert len(ob.pieces) == 1 and shapely.is_ccw(shapely.Polygon(ob.polygon).exterior)


@pytest.mark.parametrize("polygon, says", [
    ([[0, 0], [1, 0]], "3 to"),
    ([[0, 0], [2, 2], [2, 0], [0, 2]], "simple"),
    ([[0, 0], [1, 0], [math.inf, 1]], "finite"),
    ([[0, 0], [1, 1], [2, 2]], "simple"),  # collinear: degenerate
    ("square", "vertices"),
])
def test_a_bad_polygon_is_one_line_naming_the_field(polygon, says):
    with pytest.raises(ScenarioError, match=rf"obstacles\[0\]\.polygon: .*{says}") as exc:
        scenario_from_dict({"base": "paper", "obstacles": [{"polygon": polygon}]})
    assert "\n" not in str(exc.value)


def test_obstacles_in_a_scenario_file():
    sc = scenario_from_dict({"base": "paper", "obstacles": [
        {"name": "bin", "kind": "obstacle", "height_m": 1.1, "polygon": CONCAVE},
        {"name": "low", "kind": "kerb", "polygon": [[9, 5], [10, 5], [10, 6]]}]})
    obs = {o.name: o for o in sc.obstacles()}
    assert {"kerb", "car_behind", "car_ahead", "bin", "low"} == set(obs)
    assert obs["bin"].height_m == 1.1 and obs["low"].kind is ObstacleKind.KERB
    assert obs["low"].height_m == 0.15  # the kind's default


@pytest.mark.parametrize("item, field", [
    ({"polygon": CONCAVE, "colour": "red"}, "obstacles[0].colour"),
    ({"polygon": CONCAVE, "kind": "tree"}, "obstacles[0].kind"),
    ({"polygon": CONCAVE, "height_m": 0}, "obstacles[0].height_m"),
    ({"kind": "wall"}, "obstacles[0].polygon"),
])
def test_bad_obstacle_keys_name_the_field(item, field):
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"base": "paper", "obstacles": [item]})
    assert str(exc.value).startswith(field + ":")
