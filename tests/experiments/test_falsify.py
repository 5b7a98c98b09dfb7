"""Falsification by CMA-ES (experiments/rare/falsify.py) on functions whose minimum is known:
a shifted quadratic in 3 dimensions (minimum at a stated point), a one-dimensional one (the
dummy second dimension CMA-ES needs), and a budget smaller than a generation refused."""

from __future__ import annotations

import numpy as np
import pytest

from parksuite.experiments.rare.falsify import falsify

TARGET = np.array([0.2, 0.7, 0.9])


def test_cma_es_finds_a_known_minimum():
    f = falsify(lambda x: ((x - TARGET) ** 2).sum(axis=1) - 1e-3, 3, 400, seed=1)
    assert f.runs <= 400
    assert f.margins[f.best] < -1e-3 + 1e-6  # within 1e-3 m of the minimum's value
    assert np.allclose(f.points[f.best], TARGET, atol=2e-3)
    assert (f.margins[f.worst(5)] == np.sort(f.margins)[:5]).all()
    again = falsify(lambda x: ((x - TARGET) ** 2).sum(axis=1) - 1e-3, 3, 400, seed=1)
    assert np.array_equal(again.points, f.points)  # deterministic per seed


def test_one_dimension_searches_the_unit_interval():
    f = falsify(lambda x: (x[:, 0] - 0.3) ** 2, 1, 200, seed=2)
    assert f.points.shape[1] == 1
    assert f.points[f.best, 0] == pytest.approx(0.3, abs=1e-3)
    assert (f.points >= 0).all() and (f.points <= 1).all()


def test_a_budget_below_one_generation_is_refused():
    with pytest.raises(ValueError, match="budget"):
        falsify(lambda x: x[:, 0], 2, 3, seed=0)
