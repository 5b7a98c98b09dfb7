"""The extended Kalman filter's predict and update
(:class:`parksuite.control.estimator.BicycleEKF`), compiled by numba: on the filter's 8 x 8 matrices
numpy's call overhead is most of the cost (a period's predict and update took ~40 us through numpy,
~3 us here). Plain loops; the algebra is tested against the textbook in
``tests/control/test_estimator_algebra.py``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# the state is [x, y, yaw, bx, by, wx, wy, bd] (parksuite.control.estimator): the steering offset
# last
jit = numba.njit(cache=True, nogil=True)


@jit
def sandwich(A: np.ndarray, P: np.ndarray) -> np.ndarray:
    """A P A' for square A and P (loops: numba compiles them; BLAS calls cost more here)."""
    n = P.shape[0]
    AP = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            a = A[i, k]
            if a != 0.0:
                for j in range(n):
                    AP[i, j] += a * P[k, j]
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += AP[i, k] * A[j, k]
            out[i, j] = acc
    return out


@jit
def predict_arc(x: np.ndarray, P: np.ndarray, v: float, delta_meas: float, wb: float,
                 dt: float, phi: float, Q: np.ndarray, speed_sigma: float, scale_sigma: float,
                 steer_sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """The prediction over one period (the module docstring's arc): the state, and
    F P F' + Q + G diag(sd^2, sk^2) G' with the state Jacobian F and the input Jacobian G
    (columns d (x, y, yaw) / d d and / d k, d = v dt, k = tan(delta) / wb)."""
    bd = x.size - 1  # the steering offset
    delta = delta_meas + x[bd]
    k = math.tan(delta) / wb
    dk_dd = 1.0 / (wb * math.cos(delta) ** 2)
    d = v * dt
    yaw_mid = x[2] + 0.5 * d * k
    c, s = math.cos(yaw_mid), math.sin(yaw_mid)
    xn = x.copy()
    xn[0] += d * c
    xn[1] += d * s
    xn[2] += d * k
    xn[5] *= phi
    xn[6] *= phi
    g1 = np.array([c - 0.5 * d * k * s, s + 0.5 * d * k * c, k])
    g2 = np.array([-0.5 * d * d * s, 0.5 * d * d * c, d])
    F = np.eye(x.size)
    F[0, 2] = -d * s
    F[1, 2] = d * c
    F[5, 5] = phi
    F[6, 6] = phi
    for i in range(3):
        F[i, bd] = g2[i] * dk_dd
    sd = math.hypot(speed_sigma, scale_sigma * abs(v)) * dt  # sigma of d, m
    sk = steer_sigma * dk_dd  # sigma of k, 1/m
    Pn = sandwich(F, P) + Q
    for i in range(3):
        for j in range(3):
            Pn[i, j] += sd * sd * g1[i] * g1[j] + sk * sk * g2[i] * g2[j]
    return xn, Pn


@jit
def inv3(M: np.ndarray) -> np.ndarray:
    """The inverse of a 3 x 3 matrix by its cofactors (for the filter's well-conditioned
    innovation and pose covariances: no LAPACK call)."""
    a, b, c = M[0, 0], M[0, 1], M[0, 2]
    d, e, f = M[1, 0], M[1, 1], M[1, 2]
    g, h, i = M[2, 0], M[2, 1], M[2, 2]
    co = np.array([[e * i - f * h, c * h - b * i, b * f - c * e],
                   [f * g - d * i, a * i - c * g, c * d - a * f],
                   [d * h - e * g, b * g - a * h, a * e - b * d]])
    return co / (a * co[0, 0] + b * co[1, 0] + c * co[2, 0])


@jit
def update_fix(x: np.ndarray, P: np.ndarray, z0: float, z1: float, z2: float,
                R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The update with the fix z = (z0, z1, z2) (measurement matrix ``H``: x + bx + wx,
    y + by + wy, yaw), in Joseph form (stays symmetric positive semi-definite), the 3 x 3
    innovation covariance inverted by its cofactors."""
    n = x.size
    HP = np.empty((3, n))  # H P
    for j in range(n):
        HP[0, j] = P[0, j] + P[3, j] + P[5, j]
        HP[1, j] = P[1, j] + P[4, j] + P[6, j]
        HP[2, j] = P[2, j]
    S = np.empty((3, 3))  # H P H' + R
    for i in range(3):
        S[i, 0] = HP[i, 0] + HP[i, 3] + HP[i, 5] + R[i, 0]
        S[i, 1] = HP[i, 1] + HP[i, 4] + HP[i, 6] + R[i, 1]
        S[i, 2] = HP[i, 2] + R[i, 2]
    Si = inv3(S)
    K = np.zeros((n, 3))  # P H' S^-1 = (S^-1 H P)'
    for r in range(n):
        for col in range(3):
            K[r, col] = Si[col, 0] * HP[0, r] + Si[col, 1] * HP[1, r] + Si[col, 2] * HP[2, r]
    yaw_res = (z2 - x[2] + math.pi) % (2.0 * math.pi) - math.pi
    y = (z0 - x[0] - x[3] - x[5], z1 - x[1] - x[4] - x[6], yaw_res)
    xn = x.copy()
    for r in range(n):
        xn[r] += K[r, 0] * y[0] + K[r, 1] * y[1] + K[r, 2] * y[2]
    A = np.eye(n)  # I - K H
    for r in range(n):
        A[r, 0] -= K[r, 0]
        A[r, 3] -= K[r, 0]
        A[r, 5] -= K[r, 0]
        A[r, 1] -= K[r, 1]
        A[r, 4] -= K[r, 1]
        A[r, 6] -= K[r, 1]
        A[r, 2] -= K[r, 2]
    Pn = sandwich(A, P)
    for r in range(n):  # + K R K'
        for col in range(n):
            acc = 0.0
            for m in range(3):
                for q in range(3):
                    acc += K[r, m] * R[m, q] * K[col, q]
            Pn[r, col] += acc
    for r in range(n):  # symmetrised
        for col in range(r + 1, n):
            mean = 0.5 * (Pn[r, col] + Pn[col, r])
            Pn[r, col] = mean
            Pn[col, r] = mean
    return xn, Pn


@jit
def pose_nees(x: np.ndarray, P: np.ndarray, px: float, py: float, pyaw: float) -> float:
    """The normalised estimation error squared e' P_pose^-1 e of the pose (px, py, pyaw)
    against the estimate's (x, y, yaw), the heading error wrapped."""
    e = (px - x[0], py - x[1], (pyaw - x[2] + math.pi) % (2.0 * math.pi) - math.pi)
    inv = inv3(P[:3, :3])
    acc = 0.0
    for i in range(3):
        for j in range(3):
            acc += e[i] * inv[i, j] * e[j]
    return acc
