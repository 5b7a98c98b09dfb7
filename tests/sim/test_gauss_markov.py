"""The Gauss-Markov GNSS wander (sim/errors/gauss_markov.py) against its own definition:
steady-state sigma and autocorrelation exp(-lag / tau) from a long series, the exact discretisation
at any step, and the sensing that adds it to the fixes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.control import Observation
from parksuite.models import ScenarioError, get_scenario
from parksuite.sim import track
from parksuite.sim.errors.gauss_markov import GaussMarkov
from parksuite.sim.errors.profiles import ErrorProfile, Localisation, profile_from_dict
from parksuite.sim.errors.sensors import Sensing
from parksuite.sim.request import TrackRequest

SIGMA_M, TAU_S, DT_S = 0.02, 2.0, 0.05
T_S = 20_000.0  # series length: 5,000 correlation times


def _series(h: float = DT_S, seed: int = 1) -> np.ndarray:
    gm = GaussMarkov(SIGMA_M, TAU_S, np.random.default_rng(seed), dims=1)
    n = int(T_S / h)
    return np.array([gm.at(k * h)[0] for k in range(n)])


def _autocorr(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


@pytest.fixture(scope="module")
def series():
    return _series()


@pytest.mark.slow  # a 20,000 s series (3 s)
def test_steady_state_sigma(series):
    # effective samples ~ T / (2 tau) = 5,000: the sample sigma's relative error ~ 1 %
    assert series.std() == pytest.approx(SIGMA_M, rel=0.04)
    assert abs(series.mean()) < 4 * SIGMA_M / math.sqrt(T_S / (2 * TAU_S))


@pytest.mark.slow  # a 20,000 s series (3 s)
@pytest.mark.parametrize("lag_s", [DT_S, 1.0, TAU_S, 2 * TAU_S])
def test_autocorrelation_is_exp_of_minus_lag_over_tau(series, lag_s):
    """Bartlett: the sample autocorrelation's sigma is about sqrt(tau / T) = 0.01 here."""
    got = _autocorr(series, round(lag_s / DT_S))
    assert got == pytest.approx(math.exp(-lag_s / TAU_S), abs=0.04)


@pytest.mark.slow
def test_the_discretisation_is_exact_at_any_step():
    """Steps of 1 s give the same sigma and the same correlation at 2 s as steps of 0.05 s
    (an Euler step would not: its variance and correlation depend on the step)."""
    coarse = _series(h=1.0, seed=2)
    assert coarse.std() == pytest.approx(SIGMA_M, rel=0.04)
    assert _autocorr(coarse, 2) == pytest.approx(math.exp(-1.0), abs=0.04)


def test_a_profile_with_no_correlation_time_is_one_line_naming_the_key():
    with pytest.raises(ScenarioError, match="localisation.wander_tau_s"):
        profile_from_dict({"localisation": {"wander_sigma_m": 0.01, "wander_tau_s": 0.0}})


def test_bad_parameters_are_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="tau_s"):
        GaussMarkov(0.01, 0.0, rng)
    with pytest.raises(ValueError, match="sigma"):
        GaussMarkov(-0.01, 1.0, rng)


def _fix_errors(loc: Localisation, n: int = 4000) -> np.ndarray:
    sc = get_scenario("paper")
    s = Sensing(ErrorProfile(localisation=loc), np.random.default_rng(3), vehicle=sc.vehicle,
                dt=DT_S)
    errs = []
    for k in range(n):
        obs = Observation(k * DT_S, 0.0, 0.0, 0.0, 0.0, 0.0)
        errs.append(s._fix(obs)[0])  # the x error of the fix (the true x is 0)
    return np.array(errs)


def test_the_sensing_adds_the_wander_to_the_fixes():
    white = _fix_errors(Localisation(position_sigma_m=SIGMA_M))
    wander = _fix_errors(Localisation(wander_sigma_m=SIGMA_M, wander_tau_s=TAU_S))
    lag = round(1.0 / DT_S)
    assert abs(_autocorr(white, lag)) < 0.1  # white: no correlation at 1 s
    assert _autocorr(wander, lag) > 0.4  # exp(-0.5) = 0.61, from a 200 s series
    assert wander.std() == pytest.approx(SIGMA_M, rel=0.5)


def test_the_error_after_the_first_metre_leaves_the_start_offset_out():
    """A car placed 0.05 m off its path's start: the whole-run maximum is the offset, the
    maximum after the first metre travelled is the tracking error (a few mm)."""
    sc = get_scenario("paper")
    res = track(TrackRequest(sc, "mpc", start_offset=(0.0, 0.05, 0.0)))
    m = res.metrics
    assert m["max_lateral_error_m"] == pytest.approx(0.05, abs=0.005)
    assert m["max_lateral_error_after_1m_m"] < 0.5 * m["max_lateral_error_m"]
    assert m["measured_max_lateral_error_after_1m_m"] == m["max_lateral_error_after_1m_m"]
