"""Simulated annealing's schedule, bookkeeping and input checks on energies chosen so each
number follows from the schedule's definition (T_k = T0 alpha^(k-1), L trials per step, trial
width span * max(T_k / T0, min_step))."""

from __future__ import annotations

import numpy as np
import pytest

from parksuite.planner import anneal
from parksuite.planner.paper.annealing import StopReason


class Recorder:
    def __init__(self, fn):
        self.fn, self.xs = fn, []

    def __call__(self, x):
        self.xs.append(x)
        return self.fn(x)


def test_counts_history_and_best_iteration():
    rec = Recorder(lambda x: (x - 0.3) ** 2)
    res = anneal(rec, (0.0, 1.0), seed=1, n_temperatures=7, n_trials=5)
    assert res.n_evaluations == len(rec.xs) == 1 + 7 * 5
    assert len(res.history) == 7 and res.stop is StopReason.SCHEDULE_DONE
    assert all(b <= a for a, b in zip(res.history, res.history[1:], strict=False))
    assert res.history[-1] == res.fun == min((x - 0.3) ** 2 for x in rec.xs)
    assert res.x in rec.xs and (res.x - 0.3) ** 2 == res.fun
    first = next(k for k, h in enumerate(res.history, start=1) if h == res.fun)
    assert res.best_iteration == first


def test_the_start_is_the_middle_or_x0_clipped_into_the_bounds():
    for x0, first in ((None, 0.5), (0.2, 0.2), (5.0, 1.0), (-3.0, 0.0)):
        rec = Recorder(lambda x: 0.0)
        anneal(rec, (0.0, 1.0), x0=x0, n_temperatures=1, n_trials=1)
        assert rec.xs[0] == first
    # a start never beaten: best iteration 0
    res = anneal(lambda x: abs(x - 0.5), (0.0, 1.0), n_temperatures=3, n_trials=4)
    assert (res.x, res.fun, res.best_iteration) == (0.5, 0.0, 0)


def test_trial_width_shrinks_with_the_temperature_down_to_min_step():
    """On a flat energy every trial is accepted, so each evaluated point is a step from the
    previous one: within half the step's width, and near it over many trials."""
    rec = Recorder(lambda x: 0.0)
    span, m, trials, alpha, floor = 10.0, 30, 400, 0.8, 0.05
    anneal(rec, (-50.0, -40.0), seed=2, x0=-45.0, alpha=alpha, n_temperatures=m,
           n_trials=trials, min_step=floor)
    steps = np.abs(np.diff(rec.xs))
    for k in range(m):
        width = span * max(alpha**k, floor)
        mine = steps[k * trials:(k + 1) * trials]
        inner = mine[mine > 0]  # a step clipped at a bound is shorter
        assert inner.max() <= width / 2 + 1e-12, k
        assert inner.max() >= 0.45 * width, k  # 400 uniform draws reach past 0.9 of the half


def test_integer_search_evaluates_integers_and_finds_the_minimum():
    rec = Recorder(lambda x: (x - 3.0) ** 2)
    res = anneal(rec, (0.0, 10.0), seed=0, integer=True, n_temperatures=20, n_trials=10)
    assert res.x == 3.0 and res.fun == 0.0
    assert all(float(x).is_integer() and 0 <= x <= 10 for x in rec.xs)
    # a trial that rounds back onto the current point is nudged by one: no evaluation repeats
    # the point it was drawn from while the walk sits still on a flat energy
    flat = Recorder(lambda x: 0.0)
    anneal(flat, (0.0, 1000.0), seed=5, integer=True, x0=500, n_temperatures=3, n_trials=50,
           min_step=1e-6, alpha=1e-3)
    late = np.array(flat.xs[101:])  # the third step: width 1e-3 of the range, always < 1
    assert np.all(np.abs(np.diff(late)) == 1.0)


@pytest.mark.parametrize(("kw", "match"), [
    ({"bounds": (1.0, 1.0)}, "bounds"), ({"bounds": (2.0, 1.0)}, "bounds"),
    ({"t0": 0.0}, "t0"), ({"alpha": 0.0}, "alpha"), ({"alpha": 1.0}, "alpha"),
    ({"n_temperatures": 0}, "n_temperatures"), ({"n_trials": 0}, "n_trials"),
])
def test_bad_settings_are_refused(kw, match):
    args = {"bounds": (0.0, 1.0), **kw}
    with pytest.raises(ValueError, match=match):
        anneal(lambda x: x, args.pop("bounds"), **args)


def test_the_smallest_valid_settings_run():
    res = anneal(lambda x: x, (0.0, 1.0), t0=1e-9, alpha=1e-9, n_temperatures=1, n_trials=1)
    assert res.n_evaluations == 2
