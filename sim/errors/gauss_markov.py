"""A first-order Gauss-Markov process: the slow wander of an RTK GNSS position error beside
walls and parked cars (multipath), correlated over seconds, which white noise at the fix rate
is not (an estimator averages white noise down; it cannot average a wander).

    x(t + h) = phi x(t) + sqrt(1 - phi^2) sigma w,   phi = exp(-h / tau),   w ~ N(0, 1)

is the exact discretisation of dx = -x / tau dt + sigma sqrt(2 / tau) dW for any step h: the
process is stationary with standard deviation ``sigma`` and autocorrelation exp(-|lag| / tau)
(Brown and Hwang, *Introduction to Random Signals and Applied Kalman Filtering*, 4th ed., 2012,
sec. 2.9). It starts from its stationary distribution, so a run's first fix already carries a
wander of the process's size.
"""

from __future__ import annotations

import math

import numpy as np


class GaussMarkov:
    """``dims`` independent first-order Gauss-Markov processes of standard deviation
    ``sigma`` (in its unit) and correlation time ``tau_s`` (s), drawn from ``rng``."""

    def __init__(self, sigma: float, tau_s: float, rng: np.random.Generator,
                 dims: int = 2) -> None:
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"sigma: must be a finite number >= 0, got {sigma!r}")
        if not (math.isfinite(tau_s) and tau_s > 0):
            raise ValueError(f"tau_s: the correlation time must be > 0 s, got {tau_s!r}")
        self.sigma, self.tau_s, self.rng = sigma, tau_s, rng
        self.value = sigma * rng.standard_normal(dims)
        self.t = 0.0

    def at(self, t: float) -> np.ndarray:
        """The process at time ``t`` (s, not before the last time asked for)."""
        h = t - self.t
        if h > 0:
            phi = math.exp(-h / self.tau_s)
            self.value = phi * self.value + math.sqrt(1.0 - phi * phi) * self.sigma * \
                self.rng.standard_normal(self.value.shape)
            self.t = t
        return self.value
