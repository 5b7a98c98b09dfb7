"""Actuation errors drawn per seed (``per_seed``): each seed's car within the profile's ranges,
the same car for the same seed, different cars for different seeds, and the values as given
when the flag is off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.sim import track
from parksuite.sim.errors.actuators import draw_per_seed
from parksuite.sim.errors.profiles import Actuation, ErrorProfile, load_profile
from parksuite.sim.request import TrackRequest

RANGES = Actuation(steer_offset_rad=0.01, steer_deadband_rad=0.002, steer_backlash_rad=0.004,
                   drive_gain_error=-0.05, brake_gain_error=0.05, per_seed=True)


def test_each_draw_lies_in_its_range_and_covers_it():
    draws = [draw_per_seed(RANGES, np.random.default_rng(k)) for k in range(400)]
    off = np.array([d.steer_offset_rad for d in draws])
    dead = np.array([d.steer_deadband_rad for d in draws])
    gain = np.array([d.drive_gain_error for d in draws])
    assert np.all(np.abs(off) <= 0.01) and off.min() < -0.008 and off.max() > 0.008
    assert np.all((dead >= 0) & (dead <= 0.002)) and dead.max() > 0.0018
    assert np.all(np.abs(gain) <= 0.05) and (gain < 0).any() and (gain > 0).any()
    assert all(not d.per_seed and d.latency_s == RANGES.latency_s for d in draws)


def _actuation(profile: ErrorProfile, seed: int) -> dict | None:
    sc = get_scenario("apollo-kit")
    return track(TrackRequest(sc, "pp", errors=profile, seed=seed)).info["actuation"]


@pytest.mark.slow
def test_the_kits_profile_draws_a_car_per_seed():
    prof = load_profile("apollo-kit-real")
    assert prof.actuation.per_seed
    a, b, a2 = _actuation(prof, 1), _actuation(prof, 2), _actuation(prof, 1)
    assert a == a2 and a != b
    assert abs(a["steer_offset_rad"]) <= prof.actuation.steer_offset_rad


def test_without_the_flag_the_values_are_used_as_given():
    prof = ErrorProfile(actuation=dataclasses.replace(RANGES, per_seed=False))
    assert _actuation(prof, 1) is None  # nothing drawn: the record says so
    assert "actuation.per_seed" not in prof.magnitudes()  # a flag, not a magnitude
