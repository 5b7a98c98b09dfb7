"""The reversed-trials construction (Vorobieva et al., IEEE T-ITS 2015) on hand-computed cases:
a slot long enough for one move, one too short for the car to rotate at all, a count that never
grows with the slot, and a way in whose every pose keeps the margin (checked with the
independent clearance routine, not the overlap test the construction uses)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.planner.arcs import chain_end, sample_arcs
from parksuite.planner.geometry.footprint import clearance
from parksuite.planner.search.reversed_trials import reversed_trials

MARGIN_M = 0.05


def _slot(name: str, d: float):
    base = get_scenario(name)
    slot = dataclasses.replace(base.slot, length=base.vehicle.length + d)
    return dataclasses.replace(base, slot=slot, start_xy=None, goal_xy=None)


@pytest.mark.parametrize("name", ["paper", "apollo-kit"])
def test_a_long_slot_takes_one_move(name):
    # the paper's own slot is L + 2.7 m: one reverse move parks (the paper's manoeuvre)
    t = reversed_trials(_slot(name, 2.7), MARGIN_M)
    assert t.found and t.gear_changes == 1


def test_a_slot_the_car_cannot_rotate_in():
    # L + 0.15 m with a 0.05 m margin at both ends leaves 0.05 m of travel: a full-lock move
    # of 0.05 m turns the paper car by at most 0.05 tan(0.5546) / 2.6 = 0.012 rad, and each
    # next one is shorter (its corner meets the neighbour sooner), until a pair gains
    # nothing
    t = reversed_trials(_slot("paper", 0.15), MARGIN_M)
    assert not t.found and t.gear_changes is None
    assert "cannot rotate" in t.reason


def test_the_count_never_grows_with_the_slot():
    counts = [reversed_trials(_slot("paper", d), MARGIN_M).gear_changes
              for d in (0.6, 0.7, 0.8, 1.075, 1.5, 2.7)]
    assert None not in counts
    assert all(a >= b for a, b in zip(counts, counts[1:], strict=False)), counts


def test_the_way_in_keeps_the_margin_and_ends_at_the_goal():
    sc = _slot("paper", 0.8)
    t = reversed_trials(sc, MARGIN_M)
    arcs = t.parking_arcs()
    start = chain_end((*sc.goal, 0.0), t.moves)  # where the way out ends
    end = chain_end(start, arcs)
    assert np.allclose(end, (*sc.goal, 0.0), atol=1e-9)
    path = sample_arcs(start, arcs, ds=0.01)
    clr = clearance(sc.vehicle, sc.obstacles(), path.x, path.y, path.yaw)
    assert clr.min_clearance_m >= MARGIN_M - 1e-6
    assert end[1] - start[1] < 0  # it comes in from the lane side
