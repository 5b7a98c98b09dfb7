"""The real-car stage's bookkeeping: its groups cover every magnitude of the kit's profile once,
the sensitivity crossing is interpolated in log-log, the consistency band is chi-square's, and
the verdict follows the percentile rule."""

from __future__ import annotations

import pytest

from parksuite.experiments.report.sections_real_car import consistency_band, real_car_verdict
from parksuite.experiments.validate.stages_real_car import BREAKDOWN, GROUPS, _crossing
from parksuite.sim.errors.profiles import load_profile


@pytest.mark.parametrize("groups", [GROUPS, BREAKDOWN], ids=["sensitivity", "breakdown"])
def test_the_groups_cover_every_magnitude_once(groups):
    keys = [k for g in groups.values() for k in g]
    mags = [k for k in load_profile("apollo-kit-real").magnitudes()
            if k != "localisation.wander_tau_s"]  # the wander's parameter, not scaled
    assert sorted(keys) == sorted(mags)


def _rows(medians):
    return [{"multiple": m, "held_at_bound": False,
             "stats": {"measured whole run": {"p50_m": e}, "passed": 8, "n": 8}}
            for m, e in medians]


def test_the_crossing_is_interpolated_in_log_log():
    # a median proportional to the multiple (slope 1 in log-log): 0.057 m at 4 * 0.057 / 0.04
    d = _crossing(_rows([(1, 0.01), (4, 0.04), (16, 0.16), (64, 0.64)]))
    assert d["multiple_for_paper"] == pytest.approx(4 * 0.057 / 0.04, rel=1e-9)
    # a square law between 1 and 4: e = 0.01 m^2, so m = sqrt(5.7)
    d = _crossing(_rows([(1, 0.01), (4, 0.16)]))
    assert d["multiple_for_paper"] == pytest.approx(5.7**0.5, rel=1e-9)
    assert _crossing(_rows([(1, 0.06), (4, 0.2)]))["multiple_for_paper"] == 1
    assert _crossing(_rows([(1, 0.001), (64, 0.01)]))["multiple_for_paper"] is None


def test_the_consistency_band_is_chi_squares():
    # chi-square quantiles with 90 degrees of freedom (tables): 65.647 and 118.136
    lo, hi = consistency_band(30)
    assert lo == pytest.approx(65.647 / 30, abs=1e-3) and hi == pytest.approx(118.136 / 30,
                                                                             abs=1e-3)


@pytest.mark.parametrize("pct, verdict", [(100.0, "differs"), (96.0, "differs"),
                                          (67.0, "matches"), (5.0, "matches"),
                                          (2.0, "differs")])
def test_the_verdict_follows_the_percentile(pct, verdict):
    assert real_car_verdict({"measured whole run": {"paper_percentile": pct}}) == (verdict, pct)
