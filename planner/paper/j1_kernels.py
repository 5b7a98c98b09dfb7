"""J1 (paper Eq. 16) and its simulated annealing (section 3.3, Table 1) compiled by numba.

Why kernels: a plan anneals w1 over 2,501 evaluations of J1, each a curvature pass over the few
hundred grid points that can hold the maximum (``J1Objective._band``), and a start scan bounds
and scans J1 for hundreds of curves. Through Python, the call overhead of each evaluation and
the annealing loop's own steps cost several times the arithmetic (``bench_planner.py``); numpy
and scipy have no fused kernel for either, and scipy's annealers follow other schedules than
the paper's Table 1.

:func:`j1_points` does :func:`parksuite.planner.paper.curves.curvature`'s operations in the same
order; :func:`anneal_bands` is :func:`parksuite.planner.paper.annealing.anneal`'s loop step for
step (its schedule, trial steps, Metropolis rule and bookkeeping), consuming the same uniform
draws in the same order from an array the caller draws from the same generator. So both give
the Python passes' numbers to the bit (``tests/planner/test_objective_bands.py``,
``tests/planner/test_annealing.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

jit = numba.njit(cache=True, nogil=True)


@jit
def j1_points(rows: np.ndarray, w1: float, w2: float, w3: float) -> float:
    """J1 over the grid points whose (g', f' - g', g'', f'' - g'') are the columns of ``rows``
    (the first and last the curve's ends): the operations of
    :func:`parksuite.planner.paper.curves.curvature` on h = w1 f + (1 - w1) g, point by point, in
    the same order, so the same numbers."""
    n = rows.shape[1]
    k_max, k_first, k_last = 0.0, 0.0, 0.0
    for i in range(n):
        h1 = rows[1, i] * w1
        h1 += rows[0, i]  # h' = g' + w1 (f' - g')
        t = h1 * h1
        t += 1.0
        t *= np.sqrt(t)  # (1 + h'^2)^(3/2)
        h2 = rows[3, i] * w1
        h2 += rows[2, i]
        k = abs(h2 / t)
        if i == 0:
            k_first = k
        if i == n - 1:
            k_last = k
        if k > k_max:
            k_max = k
    return w2 * (k_first + k_last) + w3 * k_max


@jit
def _banded_j1(rows: np.ndarray, starts: np.ndarray, w1: float, w2: float, w3: float) -> float:
    """J1 at ``w1`` on its band's columns of ``rows`` (band j: columns starts[j]:starts[j + 1];
    the last band the whole grid, for a w1 outside [0, 1]), as ``J1Objective.__call__`` picks
    them."""
    n_bands = starts.size - 2
    if 0.0 <= w1 <= 1.0:
        j = min(int(w1 * n_bands), n_bands - 1)
    else:
        j = n_bands
    return j1_points(rows[:, starts[j]:starts[j + 1]], w1, w2, w3)


@jit
def anneal_bands(rows: np.ndarray, starts: np.ndarray, w2: float, w3: float, lo: float,
                 hi: float, x: float, t0: float, alpha: float, n_temperatures: int,
                 n_trials: int, min_step: float, draws: np.ndarray):
    """:func:`parksuite.planner.paper.annealing.anneal` of the banded J1 from the start ``x``
    (clipped into [lo, hi] already), taking its uniforms from ``draws`` in order (at least
    2 n_temperatures n_trials of them: one a trial, one more where the trial is worse).

    Returns (best x, best J1, best iteration, best-so-far J1 after each temperature step,
    evaluations)."""
    span = hi - lo
    e = _banded_j1(rows, starts, x, w2, w3)
    n_eval = 1
    best_x, best_e, best_it = x, e, 0
    history = np.empty(n_temperatures)
    temp = t0
    used = 0
    for k in range(1, n_temperatures + 1):
        width = span * max(temp / t0, min_step)
        for _ in range(n_trials):
            cand = min(max(x + width * (draws[used] - 0.5), lo), hi)
            used += 1
            e_cand = _banded_j1(rows, starts, cand, w2, w3)
            n_eval += 1
            accept = e_cand <= e
            if not accept:
                accept = draws[used] < math.exp(-(e_cand - e) / temp)
                used += 1
            if accept:
                x, e = cand, e_cand
                if e < best_e:
                    best_x, best_e, best_it = x, e, k
        history[k - 1] = best_e
        temp *= alpha
    return best_x, best_e, best_it, history, n_eval


@jit
def j1_many(rows: np.ndarray, starts: np.ndarray, ws: np.ndarray, w2: float,
            w3: float) -> np.ndarray:
    """J1 at each of ``ws`` on its band's columns (as :func:`anneal_bands` evaluates it): a
    scan's values in one call."""
    out = np.empty(ws.size)
    for i in range(ws.size):
        out[i] = _banded_j1(rows, starts, ws[i], w2, w3)
    return out


@jit
def band_keep(full: np.ndarray, a: float, b: float) -> np.ndarray:
    """Which columns of ``full`` (rows g', f' - g', g'', f'' - g'') can hold the largest
    |kappa| for some w1 in [a, b], and the two ends: ``J1Objective._band``'s bounds, point by
    point in its order of operations."""
    n = full.shape[1]
    lower = np.empty(n)
    upper = np.empty(n)
    lower_max = -np.inf
    for i in range(n):
        na = full[2, i] + a * full[3, i]
        nb = full[2, i] + b * full[3, i]
        ha = full[0, i] + a * full[1, i]
        hb = full[0, i] + b * full[1, i]
        num_lo = 0.0 if na * nb <= 0.0 else min(abs(na), abs(nb))
        num_hi = max(abs(na), abs(nb))
        h_lo = 0.0 if ha * hb <= 0.0 else min(abs(ha), abs(hb))
        h_hi = max(abs(ha), abs(hb))
        lower[i] = num_lo / (1.0 + h_hi * h_hi) ** 1.5
        upper[i] = num_hi / (1.0 + h_lo * h_lo) ** 1.5
        if lower[i] > lower_max:
            lower_max = lower[i]
    keep = upper >= lower_max * (1.0 - 1e-6)
    keep[0] = True
    keep[n - 1] = True
    return keep
