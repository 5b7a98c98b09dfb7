"""Path curves y(x) of paper section 3: quintic polynomial (Eqs. 4-10), improved sigmoid
(Eqs. 12-13) and their blend h = w1 f + (1 - w1) g (Eq. 15).

Reference: "Parallel Parking Path Planning and Tracking Control Based on Simulated Annealing
Algorithm", section 3. All derivatives are analytic; curvature of y(x) is
y'' / (1 + y'^2)^(3/2) (signed, 1/m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parksuite.models.deferred import Deferred

optimize = Deferred("scipy.optimize")  # most of scipy comes with it; only a plan needs it


class PlannerError(RuntimeError):
    """The planner could not build a curve (for example, a sigmoid solve did not converge)."""


def curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Signed curvature of y(x) from y' and y'', 1/m."""
    t = 1.0 + d1 * d1
    return d2 / (t * np.sqrt(t))  # t ** 1.5, six times faster in numpy


@dataclass(frozen=True)
class Quintic:
    """f(x) = sum a_i x^i with position, zero slope and zero second derivative at both ends.

    ``coeffs`` are a0..a5 in ascending powers.
    """

    coeffs: tuple[float, ...]

    @classmethod
    def fit(cls, start: tuple[float, float], goal: tuple[float, float]) -> Quintic:
        """Solve Eqs. (5)-(10), a 6x6 linear system."""
        (x1, y1), (x2, y2) = start, goal
        rows, rhs = [], []
        for x, y in ((x1, y1), (x2, y2)):
            rows.append([x**i for i in range(6)])
            rhs.append(y)
            rows.append([0.0] + [i * x ** (i - 1) for i in range(1, 6)])
            rhs.append(0.0)
            rows.append([0.0, 0.0] + [i * (i - 1) * x ** (i - 2) for i in range(2, 6)])
            rhs.append(0.0)
        a = np.linalg.solve(np.array(rows), np.array(rhs))
        return cls(tuple(float(c) for c in a))

    def derivs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, f', f'') at ``x``."""
        a = self.coeffs
        x = np.asarray(x, dtype=float)
        f = np.polynomial.polynomial.polyval(x, a)
        d1 = np.polynomial.polynomial.polyval(x, [i * a[i] for i in range(1, 6)])
        d2 = np.polynomial.polynomial.polyval(x, [i * (i - 1) * a[i] for i in range(2, 6)])
        return f, d1, d2


@dataclass(frozen=True)
class Sigmoid:
    """g(x) = b0 / (1 + exp(b1 x + b2)) + b3 x with position and zero slope at both ends."""

    b: tuple[float, float, float, float]

    def derivs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(g, g', g'') at ``x``."""
        b0, b1, b2, b3 = self.b
        x = np.asarray(x, dtype=float)
        z = b1 * x + b2
        sig = 1.0 / (1.0 + np.exp(z))  # sigma(z); d sigma/dz = -sigma (1 - sigma)
        s1 = sig * (1.0 - sig)
        g = b0 * sig + b3 * x
        d1 = -b0 * b1 * s1 + b3
        d2 = b0 * b1 * b1 * s1 * (1.0 - 2.0 * sig)
        return g, d1, d2

    @staticmethod
    def _residual(b: np.ndarray, x1: float, y1: float, x2: float, y2: float) -> np.ndarray:
        s = Sigmoid(tuple(b))
        g, d1, _ = s.derivs(np.array([x1, x2]))
        return np.array([g[0] - y1, g[1] - y2, d1[0], d1[1]])

    @staticmethod
    def _jacobian(b: np.ndarray, x1: float, y1: float, x2: float, y2: float) -> np.ndarray:
        b0, b1, b2, b3 = b
        jac = np.zeros((4, 4))
        for row, x in ((0, x1), (1, x2)):
            z = b1 * x + b2
            sig = 1.0 / (1.0 + np.exp(z))
            s1 = sig * (1.0 - sig)
            s2 = s1 * (1.0 - 2.0 * sig)  # -d(s1)/dz
            # position g = b0 sig + b3 x
            jac[row] = [sig, -b0 * s1 * x, -b0 * s1, x]
            # slope g' = -b0 b1 s1 + b3 ; d s1/dz = -s2
            jac[row + 2] = [-b1 * s1, -b0 * s1 + b0 * b1 * s2 * x, b0 * b1 * s2, 1.0]
        return jac

    @classmethod
    def initial_guess(cls, start: tuple[float, float],
                      goal: tuple[float, float]) -> np.ndarray:
        """Geometric initial guess: a sigmoid centred between the ends (b2 = -b1 x_mid).

        With the centre fixed the slope conditions coincide; for each half-steepness
        c = -b1 (x1 - x2) / 2 the end-difference and slope conditions give b0, b3 linearly, and c
        is the root of the remaining (sum-of-ends) condition. Uses only the geometry.
        """
        (x1, y1), (x2, y2) = start, goal
        dx, xm = x1 - x2, 0.5 * (x1 + x2)

        def coefficients(c: float | np.ndarray) -> tuple:  # elementwise on an array
            b1 = -2.0 * c / dx
            sig1 = 1.0 / (1.0 + np.exp(-c))
            s1 = sig1 * (1.0 - sig1)
            b0 = (y1 - y2) / ((2.0 * sig1 - 1.0) - 2.0 * c * s1)
            b3 = b0 * b1 * s1
            return b0, b1, -b1 * xm, b3

        def sum_residual(c: float) -> float:
            b0, _, _, b3 = coefficients(c)
            return b0 + b3 * (x1 + x2) - (y1 + y2)

        grid = np.geomspace(1e-2, 40.0, 400)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            vals = sum_residual(grid)  # elementwise: each the scalar call's value
        finite = np.isfinite(vals)
        sign_change = np.nonzero(finite[:-1] & finite[1:] & (np.sign(vals[:-1]) !=
                                                             np.sign(vals[1:])))[0]
        if sign_change.size:
            i = sign_change[0]
            c = optimize.brentq(sum_residual, grid[i], grid[i + 1], xtol=1e-14)
        else:
            c = grid[np.nanargmin(np.where(finite, np.abs(vals), np.nan))]
        return np.array(coefficients(c))

    @classmethod
    def fit(cls, start: tuple[float, float], goal: tuple[float, float],
            tol: float = 1e-10) -> Sigmoid:
        """Solve Eq. (13), a 4x4 nonlinear system, by Newton (MINPACK hybrj) from the
        geometric initial guess. Raises PlannerError with the residual if it does not converge.
        """
        (x1, y1), (x2, y2) = start, goal
        args = (x1, y1, x2, y2)
        guess = cls.initial_guess(start, goal)
        sol = optimize.root(cls._residual, guess, args=args, jac=cls._jacobian, method="hybr",
                            options={"xtol": 1e-14})
        res = np.abs(cls._residual(sol.x, *args)).max()
        if not np.all(np.isfinite(sol.x)) or not res < tol:
            raise PlannerError(
                f"sigmoid solve did not converge from start {start} to goal {goal}: "
                f"max residual {res:.3e} (tolerance {tol:.0e}); move the start further from "
                "the goal or closer to the lane")
        return cls(tuple(float(c) for c in sol.x))


@dataclass(frozen=True)
class Hybrid:
    """h(x) = w1 f(x) + (1 - w1) g(x), Eq. (15)."""

    quintic: Quintic
    sigmoid: Sigmoid
    w1: float

    def derivs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, h', h'') at ``x``."""
        fq, gq = self.quintic.derivs(x), self.sigmoid.derivs(x)
        w = self.w1
        return tuple(w * a + (1.0 - w) * b for a, b in zip(fq, gq, strict=True))

    def curvature(self, x: np.ndarray) -> np.ndarray:
        """Signed curvature of h, 1/m."""
        _, d1, d2 = self.derivs(x)
        return curvature(d1, d2)


def fit_curves(start: tuple[float, float], goal: tuple[float, float]) -> tuple[Quintic, Sigmoid]:
    """The quintic and sigmoid between ``start`` and ``goal``."""
    return Quintic.fit(start, goal), Sigmoid.fit(start, goal)
