"""Simulated annealing (paper section 3.3, Table 1, Eq. 17; reused for Np and ld in section 4).

Schedule: M temperature steps T_k = T0 alpha^k, L trials each. A trial perturbs the current
point by a uniform step whose width shrinks with the temperature (T_k / T0 of the search range,
never below ``min_step`` of it), and is accepted by the Metropolis rule: always when the energy
does not rise, otherwise with probability exp(-(E' - E) / T_k). (The paper's Eq. (17) prints the
denominator as "aT"; read with its Table 1, it is the current temperature alpha^k T0.)

An "iteration" is one temperature step, numbered from 1, as in the paper's Figs. 8 and Table 2.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Table 1's schedule
T0 = 100.0  # initial temperature (in the energy's units)
ALPHA = 0.9  # cooling factor per temperature step
N_TEMPERATURES = 50  # M, temperature steps
N_TRIALS = 50  # L, trials per temperature step
MIN_STEP = 0.01  # smallest trial-step width, as a share of the search range


class StopReason(enum.Enum):
    """Why the annealer stopped."""

    SCHEDULE_DONE = "schedule_done"  # all M temperature steps ran


@dataclass(frozen=True)
class AnnealResult:
    """Outcome of :func:`anneal`.

    Attributes
    ----------
    x : float
        Best point found (an integer value when ``integer=True``).
    fun : float
        Energy at ``x``.
    best_iteration : int
        Temperature step (1-based) at which ``x`` was first found; 0 if the start point
        was never beaten.
    history : tuple of float
        Best-so-far energy after each temperature step (length M).
    n_evaluations : int
        Calls of the energy function (memoised repeats are still counted).
    stop : StopReason
    """

    x: float
    fun: float
    best_iteration: int
    history: tuple[float, ...]
    n_evaluations: int
    stop: StopReason


def checked(bounds: tuple[float, float], t0: float, alpha: float, n_temperatures: int,
            n_trials: int) -> tuple[float, float]:
    """The search interval (lower, upper) of :func:`anneal`'s arguments, once they are checked
    (ValueError naming what is wrong)."""
    lo, hi = float(bounds[0]), float(bounds[1])
    if not lo < hi:
        raise ValueError(f"bounds: need lower < upper, got {bounds!r}")
    if not (t0 > 0 and 0 < alpha < 1 and n_temperatures >= 1 and n_trials >= 1):
        raise ValueError("t0 > 0, 0 < alpha < 1, n_temperatures >= 1 and n_trials >= 1 required")
    return lo, hi


def anneal(
    energy: Callable[[float], float],
    bounds: tuple[float, float],
    *,
    seed: int = 0,
    x0: float | None = None,
    t0: float = T0,
    alpha: float = ALPHA,
    n_temperatures: int = N_TEMPERATURES,
    n_trials: int = N_TRIALS,
    integer: bool = False,
    min_step: float = MIN_STEP,
) -> AnnealResult:
    """Minimise a scalar ``energy`` on ``bounds`` by simulated annealing.

    Parameters
    ----------
    energy : callable
        Energy (objective) of one point.
    bounds : (float, float)
        Closed search interval.
    seed : int
        Seed of the random generator; the same seed gives the same result.
    x0 : float, optional
        Start point; the middle of ``bounds`` when omitted.
    t0, alpha, n_temperatures, n_trials : Table 1 settings (100, 0.9, 50, 50).
    integer : bool
        Search integers only (trial points are rounded).
    min_step : float
        Smallest trial-step width as a share of the search range.
    """
    lo, hi = checked(bounds, t0, alpha, n_temperatures, n_trials)
    rng = np.random.default_rng(seed)
    span = hi - lo

    def clip(x: float) -> float:
        x = min(max(x, lo), hi)
        return float(round(x)) if integer else x

    x = clip(0.5 * (lo + hi) if x0 is None else float(x0))
    e = float(energy(x))
    n_eval = 1
    best_x, best_e, best_it = x, e, 0
    history = []
    temp = t0
    for k in range(1, n_temperatures + 1):
        width = span * max(temp / t0, min_step)
        for _ in range(n_trials):
            cand = clip(x + width * (rng.random() - 0.5))
            if integer and cand == x:
                cand = clip(x + (1 if rng.random() < 0.5 else -1))
            e_cand = float(energy(cand))
            n_eval += 1
            if e_cand <= e or rng.random() < math.exp(-(e_cand - e) / temp):
                x, e = cand, e_cand
                if e < best_e:
                    best_x, best_e, best_it = x, e, k
        history.append(best_e)
        temp *= alpha
    return AnnealResult(best_x, best_e, best_it, tuple(history), n_eval,
                        StopReason.SCHEDULE_DONE)
