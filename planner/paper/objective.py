"""J1, the objective the annealing minimises over w1 (paper Eq. 16), on a fixed x grid, and the
curvature summary of a curve.

Reference: "Parallel Parking Path Planning and Tracking Control Based on Simulated Annealing
Algorithm", section 3, Eq. (16): J1 = w2 (|k_start| + |k_goal|) + w3 k_max.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from parksuite.models.deferred import Deferred
from parksuite.planner.paper.annealing import (
    ALPHA,
    MIN_STEP,
    N_TEMPERATURES,
    N_TRIALS,
    T0,
    AnnealResult,
    StopReason,
    anneal,
    checked,
)
from parksuite.planner.paper.curves import Hybrid, Quintic, Sigmoid, curvature

# numba: 0.2 s at every command's start otherwise; only a plan needs it
j1_kernels = Deferred("parksuite.planner.paper.j1_kernels")
optimize = Deferred("scipy.optimize")  # as in curves.py

W2 = 2.0  # Eq. (16) weight of the end curvatures
W3 = 13.0  # Eq. (16) weight of the maximum curvature
N_GRID = 2001  # x samples on which J1 is evaluated
N_BANDS = 8  # bands of w1 in [0, 1] over which J1 prunes the grid (a power of 2: exact w1 * N)


@dataclass(frozen=True)
class CurveStats:
    """Curvature summary of one curve, 1/m (absolute values)."""

    kappa_start: float
    kappa_goal: float
    kappa_max: float


def _j1_numpy(rows: np.ndarray, w1: float, w2: float, w3: float) -> float:
    """:func:`parksuite.planner.paper.j1_kernels.j1_points` through numpy's
    :func:`~parksuite.planner.paper.curves.curvature`: the same numbers."""
    g1, d1, g2, d2 = rows
    k = np.abs(curvature(d1 * w1 + g1, d2 * w1 + g2))
    return w2 * (k[0] + k[-1]) + w3 * k.max()


def _band_keep(full: np.ndarray, a: float, b: float) -> np.ndarray:
    """Which columns of ``full`` (rows g', f' - g', g'', f'' - g'') can hold the largest
    |kappa| for some w1 in [a, b], and the two ends (``J1Objective._band``)."""
    g1, d1, g2, d2 = full
    na, nb = g2 + a * d2, g2 + b * d2
    ha, hb = g1 + a * d1, g1 + b * d1
    num_lo = np.where(na * nb <= 0.0, 0.0, np.minimum(np.abs(na), np.abs(nb)))
    num_hi = np.maximum(np.abs(na), np.abs(nb))
    h_lo = np.where(ha * hb <= 0.0, 0.0, np.minimum(np.abs(ha), np.abs(hb)))
    h_hi = np.maximum(np.abs(ha), np.abs(hb))
    lower = num_lo / (1.0 + h_hi * h_hi) ** 1.5
    upper = num_hi / (1.0 + h_lo * h_lo) ** 1.5
    keep = upper >= lower.max() * (1.0 - 1e-6)
    keep[0] = keep[-1] = True
    return keep


def _kernel():
    """J1's compiled pass (:mod:`parksuite.planner.paper.j1_kernels`, imported on first use
    and cached on disk)."""
    return j1_kernels.j1_points


class _Evaluators:
    """Which J1 pass a new objective uses: numpy's for the first ``numpy_first`` objectives of
    a process (importing numba costs ~0.4 s, more than a few plans save), then the compiled
    kernel; at once where numba is loaded already (a filter loaded it). Both give the same
    numbers to the bit (``tests/planner/test_objective_bands.py``), so the choice is speed
    alone."""

    def __init__(self, numpy_first: int = 8) -> None:
        self.numpy_first, self.made = numpy_first, 0

    def next(self):
        self.made += 1
        if self.made <= self.numpy_first and "numba" not in sys.modules:
            return _j1_numpy
        return _kernel()


_EVALUATORS = _Evaluators()


def load_kernel() -> None:
    """Import numba and load (or compile) the J1 kernel now: a process about to fork workers
    that plan calls it once, and every worker inherits the kernel instead of loading it."""
    _kernel()


class J1Objective:
    """J1(w1) = w2 (|k_start| + |k_goal|) + w3 k_max on a fixed x grid.

    f and g do not depend on w1, so their first and second derivatives are computed once;
    each evaluation is one compiled curvature pass over the grid points that can hold the
    maximum for that w1 (:meth:`_band`). :meth:`anneal` minimises it.
    """

    def __init__(self, f: Quintic, g: Sigmoid, x_start: float, x_goal: float,
                 n: int = N_GRID) -> None:
        self.f, self.g = f, g
        self.x = np.linspace(x_goal, x_start, n)
        _, self.f1, self.f2 = f.derivs(self.x)
        _, self.g1, self.g2 = g.derivs(self.x)
        self.d1 = self.f1 - self.g1
        self.d2 = self.f2 - self.g2
        self._full = np.stack([self.g1, self.d1, self.g2, self.d2])
        self._bands: dict[int, np.ndarray] = {}
        self._eval = _EVALUATORS.next()

    def kappa(self, w1: float) -> np.ndarray:
        return curvature(self.g1 + w1 * self.d1, self.g2 + w1 * self.d2)

    def __call__(self, w1: float) -> float:
        # the annealing calls it some 2,500 times a plan: compiled (``j1_points``, after a
        # process's first few objectives: ``_Evaluators``), on the grid points that can hold
        # the maximum for a w1 in this band (``_band``): the full grid's J1 to the bit
        if 0.0 <= w1 <= 1.0:
            j = min(int(w1 * N_BANDS), N_BANDS - 1)
            band = self._bands.get(j)
            if band is None:
                band = self._bands[j] = self._band(j)
        else:
            band = self._full
        return self._eval(band, w1, W2, W3)

    def anneal(self, bounds: tuple[float, float] = (0.0, 1.0), *, seed: int = 0,
               x0: float | None = None, t0: float = T0, alpha: float = ALPHA,
               n_temperatures: int = N_TEMPERATURES, n_trials: int = N_TRIALS,
               min_step: float = MIN_STEP) -> AnnealResult:
        """:func:`parksuite.planner.paper.annealing.anneal` of J1 (arguments as there): in one
        compiled loop where the objective's pass is compiled
        (:func:`parksuite.planner.paper.j1_kernels.anneal_bands`; ``bench_planner.py`` times
        both), else that function itself; the same result to the bit either way."""
        if self._eval is _j1_numpy:
            return anneal(self, bounds, seed=seed, x0=x0, t0=t0, alpha=alpha,
                          n_temperatures=n_temperatures, n_trials=n_trials, min_step=min_step)
        lo, hi = checked(bounds, t0, alpha, n_temperatures, n_trials)
        x = min(max(0.5 * (lo + hi) if x0 is None else float(x0), lo), hi)
        # anneal's generator and its draws: one a trial, one more where the trial is worse
        draws = np.random.default_rng(seed).random(2 * n_temperatures * n_trials)
        rows, starts = self._banded()
        x, e, it, history, n = j1_kernels.anneal_bands(
            rows, starts, W2, W3, lo, hi, x, float(t0), float(alpha), int(n_temperatures),
            int(n_trials), float(min_step), draws)
        return AnnealResult(float(x), float(e), int(it), tuple(history.tolist()), int(n),
                            StopReason.SCHEDULE_DONE)

    def _banded(self) -> tuple[np.ndarray, np.ndarray]:
        """Every band's columns (:meth:`_band`) and then the whole grid's, side by side, and
        where each starts (a last entry for the end)."""
        for j in range(N_BANDS):
            if j not in self._bands:
                self._bands[j] = self._band(j)
        parts = [self._bands[j] for j in range(N_BANDS)] + [self._full]
        starts = np.cumsum([0] + [p.shape[1] for p in parts]).astype(np.int64)
        return np.ascontiguousarray(np.concatenate(parts, axis=1)), starts

    def _band(self, j: int) -> np.ndarray:
        """The grid points whose |kappa| can be the largest for some w1 in band ``j``
        ([j, j + 1] / N_BANDS), with the two ends (J1 reads them): their g', f' - g', g'' and
        f'' - g'' as the rows of one array.

        Over the band, h'' = g'' + w1 (f'' - g'') and h' are linear in w1, so each point's
        |kappa| = |h''| / (1 + h'^2)^(3/2) lies between a lower bound (the smaller |h''| at
        the band's ends, or 0 where h'' changes sign, over the larger denominator) and an upper
        one (the larger |h''| over the smaller denominator). The largest lower bound is at
        most max |kappa| for every w1 of the band, so a point whose upper bound is below it
        (less a relative 1e-6 for rounding) never holds the maximum."""
        a, b = j / N_BANDS, (j + 1) / N_BANDS
        # the same mask, compiled where the objective's pass is
        keep = (_band_keep if self._eval is _j1_numpy else j1_kernels.band_keep)(self._full, a, b)
        return np.ascontiguousarray(self._full[:, keep])

    def exact(self, w1: float) -> float:
        """J1 with k_max refined off the grid by a bounded scalar maximisation."""
        k = self.kappa(w1)
        return W2 * (abs(k[0]) + abs(k[-1])) + W3 * self.kappa_max(w1, k)

    def stats(self, w1: float) -> CurveStats:
        """The blend's curvature summary at ``w1`` (its maximum refined off the grid; the grid
        runs from the goal to the start)."""
        signed = self.kappa(w1)
        k = np.abs(signed)
        return CurveStats(float(k[-1]), float(k[0]), float(self.kappa_max(w1, signed)))

    def kappa_max(self, w1: float, kappa: np.ndarray | None = None) -> float:
        """The largest |curvature| of the blend at ``w1``, refined off the grid around the
        grid's largest (``kappa``: the grid's signed curvature at ``w1``, if already known)."""
        k = np.abs(self.kappa(w1) if kappa is None else kappa)
        i = int(np.argmax(k))
        lo, hi = self.x[max(i - 1, 0)], self.x[min(i + 1, self.x.size - 1)]
        h = Hybrid(self.f, self.g, w1)
        res = optimize.minimize_scalar(lambda x: -abs(float(h.curvature(x))), bounds=(lo, hi),
                                       method="bounded", options={"xatol": 1e-10})
        return max(float(k[i]), -float(res.fun))

    def minimise_exact(self, exact: bool = True) -> tuple[float, float]:
        """Global minimiser of J1 on [0, 1]: dense scan, then bounded Brent on the bracket, of
        J1 with k_max refined off the grid (``exact``), or of J1 on the grid after a scan of a
        quarter the density (a fifth of the cost)."""
        ws = np.linspace(0.0, 1.0, 401 if exact else 101)
        if self._eval is _j1_numpy:
            vals = [self(w) for w in ws]
        else:  # the same values in one compiled call
            rows, starts = self._banded()
            vals = j1_kernels.j1_many(rows, starts, ws, W2, W3)
        i = int(np.argmin(vals))
        lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, ws.size - 1)]
        res = optimize.minimize_scalar(self.exact if exact else self, bounds=(lo, hi),
                                       method="bounded", options={"xatol": 1e-9})
        return float(res.x), float(res.fun)


def curve_stats(d1: np.ndarray, d2: np.ndarray) -> CurveStats:
    """|curvature| at the start (the grid's last point), at the goal (its first) and its
    maximum over the grid, 1/m, from the first and second derivatives on the grid."""
    k = np.abs(curvature(d1, d2))
    return CurveStats(float(k[-1]), float(k[0]), float(k.max()))
