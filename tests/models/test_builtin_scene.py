"""The built-in scenarios under the scene model: the slot builder's obstacles as before (one
test over every built-in), and the nominal results unchanged by the 2.5-D kerb rule wherever
the kerb does not bound them (the rule changes only what the kerb touches)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from parksuite.models import ObstacleKind, builtin_names, get_scenario
from parksuite.planner import plan
from parksuite.sim import track
from parksuite.sim.request import TrackRequest


@pytest.mark.parametrize("name", builtin_names())
def test_the_slot_builder_gives_the_same_boxes(name):
    sc = get_scenario(name)
    s, m = sc.slot, sc.mirror
    want = {"car_behind": (-s.neighbour_length, 0.0, s.depth - s.neighbour_width, s.depth),
            "car_ahead": (s.length, s.length + s.neighbour_length,
                          s.depth - s.neighbour_width, s.depth)}
    if s.kerb:
        reach = s.neighbour_length + 1.0
        want["kerb"] = (-reach, s.length + reach, -s.kerb_depth, 0.0)
    got = {b.name: b for b in sc.obstacles()}
    assert set(got) == set(want)
    for k, (x0, x1, y0, y1) in want.items():
        y0, y1 = (y0, y1) if m > 0 else (-y1, -y0)
        assert (got[k].xmin, got[k].xmax, got[k].ymin, got[k].ymax) == (x0, x1, y0, y1)
    if s.kerb:
        assert got["kerb"].kind is ObstacleKind.KERB and got["kerb"].height_m == s.kerb_height
    assert got["car_ahead"].kind is ObstacleKind.CAR
    assert got["car_ahead"].height_m >= max(sc.vehicle.front_overhang_clearance_m,
                                            sc.vehicle.rear_overhang_clearance_m)


@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
def test_where_the_kerb_does_not_bind_the_kerb_rule_changes_nothing(name):
    sc = get_scenario(name)
    wall = dataclasses.replace(sc, slot=dataclasses.replace(sc.slot, kerb_is_wall=True))
    assert math.isinf({b.name: b for b in wall.obstacles()}["kerb"].height_m)
    new, old = plan(sc), plan(wall)
    assert new.clearance.nearest_obstacle != "kerb"
    assert new.w1 == old.w1 and new.clearance.min_clearance_m == old.clearance.min_clearance_m
    # the kerb's own clearance can only grow when less of the car can touch it
    assert (new.clearance.per_obstacle_m["kerb"]
            >= old.clearance.per_obstacle_m["kerb"] - 1e-12)
    a, b = track(TrackRequest(sc, "mpc", plan_result=new)), track(TrackRequest(wall, "mpc",
                                                                               plan_result=old))
    for k in ("max_lateral_error_m", "final_position_error_m", "gear_changes"):
        assert a.metrics[k] == b.metrics[k], k
    assert a.verdict.label == b.verdict.label
