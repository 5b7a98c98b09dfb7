"""The estimator is consistent under the kit's sourced profile, with and without the actuation
errors: over 30 runs the mean NEES of (x, y, yaw) lies in the chi-square 95 % band for 3
degrees of freedom (Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking
and Navigation*, 2001, sec. 5.4.2): N times the mean over N runs is chi-square with 3N degrees
of freedom for a consistent filter."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from scipy import stats

from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import track
from parksuite.sim.errors import sensors
from parksuite.sim.errors.profiles import Actuation, load_profile
from parksuite.sim.request import TrackRequest

RUNS = 30


@functools.lru_cache(maxsize=1)
def _plan():
    return plan(get_scenario("apollo-kit"), seed=0)


def _mean_nees(profile, controller: str = "mpc") -> float:
    sc = get_scenario("apollo-kit")
    per_run = [track(TrackRequest(sc, controller, plan_result=_plan(), errors=profile, seed=s))
               .metrics["mean_nees"] for s in range(RUNS)]
    return float(np.mean(per_run))


def _band() -> tuple[float, float]:
    lo, hi = stats.chi2.ppf([0.025, 0.975], 3 * RUNS) / RUNS
    return float(lo), float(hi)


@pytest.mark.slow
@pytest.mark.parametrize("actuation", [True, False], ids=["actuation on", "actuation off"])
def test_mean_nees_lies_in_the_chi_square_band(actuation):
    prof = load_profile("apollo-kit-real")
    if not actuation:
        prof = dataclasses.replace(prof, actuation=Actuation())
    lo, hi = _band()
    assert lo <= _mean_nees(prof) <= hi, (lo, hi)


@pytest.mark.slow
def test_folding_the_offset_into_white_steering_noise_is_overconfident(monkeypatch):
    """The check has teeth: the filter as it was before it estimated the offset (the offset's
    size folded into the white steering sigma, no offset state) gives a mean NEES above the
    band on a car with a fixed 1 deg offset, where the filter with the offset state is inside
    it."""
    prof = dataclasses.replace(load_profile("apollo-kit-real"),
                               actuation=Actuation(steer_offset_rad=0.0175))
    lo, hi = _band()
    assert lo <= _mean_nees(prof) <= hi
    real = sensors.EstimatorNoise

    def folded(*args):
        n = real(*args)
        return dataclasses.replace(n, steer_offset_sigma_rad=0.0, steer_sigma_rad=float(
            np.hypot(n.steer_sigma_rad, n.steer_offset_sigma_rad)))
    monkeypatch.setattr(sensors, "EstimatorNoise", folded)
    assert _mean_nees(prof) > hi
