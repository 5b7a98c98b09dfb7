"""J1 on the pruned grid (``J1Objective._band``) against J1 on the whole grid, written out from
Eq. (16) here: the same number to the bit, for any w1, on curves of every scenario family."""

from __future__ import annotations

import numpy as np
import pytest

from parksuite.models import get_scenario
from parksuite.planner.paper import objective
from parksuite.planner.paper.annealing import anneal
from parksuite.planner.paper.curves import Quintic, Sigmoid, curvature
from parksuite.planner.paper.objective import N_BANDS, J1Objective

W2, W3 = 2.0, 13.0  # Eq. (16)'s weights, from the paper


def _full_j1(obj: J1Objective, w1: float) -> float:
    k = np.abs(curvature(obj.g1 + w1 * obj.d1, obj.g2 + w1 * obj.d2))
    return W2 * (k[0] + k[-1]) + W3 * k.max()


def _objective(name: str, shift: float, compiled: bool, monkeypatch) -> J1Objective:
    """J1 of scenario ``name``'s curves from its start moved ``shift`` m along x, through the
    compiled pass or numpy's (a process's first objectives use numpy's, later ones numba's)."""
    monkeypatch.setattr(objective, "_EVALUATORS",
                        objective._Evaluators(numpy_first=0 if compiled else 10**9))
    sc = get_scenario(name)
    start = (sc.start[0] + shift, sc.start[1])
    return J1Objective(Quintic.fit(start, sc.goal), Sigmoid.fit(start, sc.goal), start[0],
                       sc.goal[0])


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("name, shift", [("paper", 0.0), ("paper", 1.5), ("apollo-kit", 0.0),
                                         ("apollo-kit", 0.6), ("paper", -0.4)])
def test_pruned_j1_is_the_full_grids_to_the_bit(name, shift, compiled, monkeypatch):
    # numpy's pass for a process's first objectives, numba's after: each must be the full
    # grid's to the bit, so that which one ran never shows in a result
    obj = _objective(name, shift, compiled, monkeypatch)
    rng = np.random.default_rng(7)
    edges = np.arange(N_BANDS + 1) / N_BANDS  # band edges, and points just either side
    ws = np.concatenate([rng.random(3000), edges, np.clip(edges + 1e-12, 0, 1),
                         np.clip(edges - 1e-12, 0, 1), [-0.2, 1.3]])
    got = np.array([obj(w) for w in ws])
    want = np.array([_full_j1(obj, w) for w in ws])
    assert np.array_equal(got, want), f"{np.sum(got != want)} of {ws.size} differ"
    # and it prunes: fewer points than the grid in every band the scan visited
    assert all(b[0].size < obj.x.size for b in obj._bands.values())


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("name, shift", [("paper", 0.0), ("paper", 1.5), ("apollo-kit", 0.6),
                                         ("paper", -0.4)])
def test_the_objectives_annealing_is_annealings_to_the_bit(name, shift, compiled, monkeypatch):
    # J1Objective.anneal runs annealing.anneal's loop compiled where J1's pass is compiled:
    # the same result, history and count as the Python loop on the same objective, for the
    # schedules a plan uses and for others (a start, a short schedule, bounds past [0, 1])
    obj = _objective(name, shift, compiled, monkeypatch)
    settings = [dict(seed=s) for s in range(4)] + [
        dict(seed=9, x0=0.05, t0=3.0, alpha=0.5, n_temperatures=7, n_trials=13,
             min_step=0.2),
        dict(seed=2, bounds=(-0.3, 1.4), n_temperatures=20, n_trials=10)]
    for kw in settings:
        bounds = kw.pop("bounds", (0.0, 1.0))
        want = anneal(obj, bounds, **kw)
        got = obj.anneal(bounds, **kw)
        assert got == want, (kw, got.x, want.x)
        assert got.n_evaluations == 1 + len(got.history) * kw.get("n_trials", 50)


def test_the_objectives_annealing_checks_its_schedule_as_annealing_does(monkeypatch):
    obj = _objective("paper", 0.0, True, monkeypatch)
    with pytest.raises(ValueError, match="bounds"):
        obj.anneal((1.0, 0.0))
    with pytest.raises(ValueError, match="alpha"):
        obj.anneal(alpha=1.5)


@pytest.mark.parametrize("name, shift", [("paper", 0.0), ("paper", 1.5), ("apollo-kit", 0.6),
                                         ("max-vehicle", 0.3)])
def test_compiled_bands_and_scans_are_numpys(name, shift, monkeypatch):
    # the compiled band mask and the compiled dense scan of minimise_exact give what numpy's
    # pass gives, to the bit: the same points kept, the same minimiser and value
    objs = {c: _objective(name, shift, c, monkeypatch) for c in (False, True)}
    for j in range(N_BANDS):
        assert np.array_equal(objs[True]._band(j), objs[False]._band(j)), j
    for exact in (False, True):
        assert objs[True].minimise_exact(exact) == objs[False].minimise_exact(exact), exact


def test_the_band_mask_keeps_every_maximiser_and_is_numpys_compiled():
    # random derivative rows, h' and h'' changing sign inside the band at some points, bands
    # from nearly a point (where the slack for rounding decides) to all of [0, 1] (where the
    # sign changes do): the compiled mask is numpy's, and for any w1 in the band the point
    # of largest |kappa| (from the curvature's definition, on the whole row) is kept
    from parksuite.planner.paper import j1_kernels

    rng = np.random.default_rng(3)
    pruned = 0
    for trial in range(40):
        n = 301
        full = rng.normal(size=(4, n)) * rng.choice([0.2, 1.0, 5.0], size=(4, 1))
        full[2] += np.linspace(-1.0, 1.0, n) * trial / 10
        width = (1e-9, 1e-3, 0.1, 1.0)[trial % 4]
        a = rng.uniform(0.0, 1.0 - width)
        b = a + width
        keep = objective._band_keep(full, a, b)
        assert np.array_equal(j1_kernels.band_keep(full, a, b), keep), trial
        assert keep[0] and keep[-1], trial
        pruned += keep.sum() < n
        for w in np.linspace(a, b, 17):
            k = np.abs(curvature(full[0] + w * full[1], full[2] + w * full[3]))
            assert keep[int(np.argmax(k))], (trial, w)
    assert pruned >= 30  # and it prunes
    # h'' of one point swinging from -5 to +5 over the band (its |kappa| 0 in the middle),
    # another's constant at 4: the latter holds the maximum at w1 = 0.5 and is kept
    full = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.1, -5.0, 4.0, 0.1],
                     [0.0, 10.0, 0.0, 0.0]])
    for keep in (objective._band_keep(full, 0.0, 1.0), j1_kernels.band_keep(full, 0.0, 1.0)):
        assert keep.tolist() == [True, True, True, True]
