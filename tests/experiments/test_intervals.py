"""The campaigns' pure statistics (experiments/campaign/intervals.py): the binomial intervals
against scipy's, the zero-failure bound, and the paired difference of two controllers on the
same samples worked by hand."""

from __future__ import annotations

import pytest
from scipy import stats

from parksuite.experiments.campaign.intervals import (
    clopper_pearson,
    failure_upper_bound,
    paired_difference,
    wilson,
)


@pytest.mark.parametrize("k, n", [(0, 10), (1, 10), (5, 10), (10, 10), (37, 200), (200, 200)])
def test_intervals_against_scipy(k, n):
    ref = stats.binomtest(k, n)
    assert wilson(k, n) == pytest.approx(tuple(ref.proportion_ci(method="wilson")), abs=1e-12)
    assert clopper_pearson(k, n) == pytest.approx(tuple(ref.proportion_ci(method="exact")),
                                                  abs=1e-9)
    if k == n:
        assert failure_upper_bound(n) == pytest.approx(
            1 - ref.proportion_ci(method="exact").low, abs=1e-12)


def test_paired_difference_by_hand():
    # 10 pairs: 6 both pass, A alone 3, B alone 1
    a = [True] * 6 + [True] * 3 + [False] * 1
    b = [True] * 6 + [False] * 3 + [True] * 1
    pd = paired_difference(a, b)
    assert (pd.both_pass, pd.only_a, pd.only_b, pd.both_fail) == (6, 3, 1, 0)
    assert pd.difference == pytest.approx(0.2)
    assert pd.mcnemar_p == pytest.approx(0.625)  # 2 * P(X <= 1), X ~ Bin(4, 1/2) = 2 * 5/16
    lo, hi = pd.ci95
    assert lo < 0.2 < hi and -1 <= lo and hi <= 1
    # no discordant pairs still gives an interval, not a point
    same = paired_difference([True] * 20, [True] * 20)
    assert same.difference == 0 and same.ci95[0] < 0 < same.ci95[1]
