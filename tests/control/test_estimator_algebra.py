"""The filter's algebra against the textbook, computed here on its own: the prediction's
Jacobian against finite differences of the bicycle arc, its covariance against F P F^T + Q +
G W G^T built in full, the update against the Joseph form with a LAPACK solve, and the 3 x 3
cofactor inverse against numpy's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parksuite.control import ekf_kernels
from parksuite.control.estimator import BicycleEKF, EstimatorNoise

NOISE = EstimatorNoise(position_sigma_m=0.03, heading_sigma_rad=0.02,
                       bias_walk_m_per_sqrt_s=0.002, speed_sigma_m_s=0.02,
                       speed_scale_sigma=0.01, steer_sigma_rad=0.004,
                       steer_offset_sigma_rad=0.01, wander_sigma_m=0.03, wander_tau_s=8.0)
WB, DT = 2.7, 0.05  # m, s


def _filter() -> BicycleEKF:
    return BicycleEKF(wheelbase=WB, dt=DT, noise=NOISE, initial=(1.0, -2.0, 0.3))


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


def _arc(state: np.ndarray, v: float, delta_meas: float, phi: float) -> np.ndarray:
    """The motion model of the module docstring, written out."""
    x, y, yaw, bx, by, wx, wy, bd = state
    d, k = v * DT, math.tan(delta_meas + bd) / WB
    return np.array([x + d * math.cos(yaw + d * k / 2), y + d * math.sin(yaw + d * k / 2),
                     yaw + d * k, bx, by, phi * wx, phi * wy, bd])


def test_pose_nees_is_the_error_through_a_lapack_solve():
    """The compiled NEES (cofactor inverse, wrapped heading error) against numpy's solve on
    random covariances, a heading error across +-pi among them."""
    rng = np.random.default_rng(3)
    for i in range(50):
        a = rng.standard_normal((8, 8))
        P = a @ a.T + 0.1 * np.eye(8)
        x = rng.standard_normal(8)
        pose = x[:3] + rng.standard_normal(3)
        if i % 5 == 0:
            pose[2] = x[2] + 2 * math.pi + 0.3  # wraps to 0.3
        e = pose - x[:3]
        e[2] = (e[2] + math.pi) % (2 * math.pi) - math.pi
        want = float(e @ np.linalg.solve(P[:3, :3], e))
        assert ekf_kernels.pose_nees(x, P, *pose) == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("v, delta", [(1.2, 0.3), (-0.8, -0.45), (0.0, 0.1)])
def test_prediction_is_the_linearised_arc_with_its_input_noise(v, delta):
    ekf, rng = _filter(), np.random.default_rng(5)
    x = np.array([0.4, 1.1, -0.7, 0.02, -0.01, 0.03, 0.01, 0.008])
    P = _spd(rng, 8) * 1e-3
    xn, Pn = ekf._predict(x, P, v, delta)
    phi = math.exp(-DT / NOISE.wander_tau_s)
    assert xn == pytest.approx(_arc(x, v, delta, phi), abs=1e-14)
    h = 1e-6  # central differences of the arc: the state Jacobian F
    F = np.column_stack([(_arc(x + h * e, v, delta, phi) - _arc(x - h * e, v, delta, phi))
                         / (2 * h) for e in np.eye(8)])
    # the inputs d = v dt and k = tan(delta) / l through their Jacobian columns
    d, k = v * DT, math.tan(delta + x[7]) / WB
    yaw_mid = x[2] + d * k / 2
    G = np.zeros((8, 2))
    G[:3, 0] = (math.cos(yaw_mid) - d * k / 2 * math.sin(yaw_mid),
                math.sin(yaw_mid) + d * k / 2 * math.cos(yaw_mid), k)
    G[:3, 1] = (-d * d / 2 * math.sin(yaw_mid), d * d / 2 * math.cos(yaw_mid), d)
    sd = math.hypot(NOISE.speed_sigma_m_s, NOISE.speed_scale_sigma * abs(v)) * DT
    sk = NOISE.steer_sigma_rad / (WB * math.cos(delta + x[7]) ** 2)
    Q = np.zeros((8, 8))
    Q[3, 3] = Q[4, 4] = NOISE.bias_walk_m_per_sqrt_s**2 * DT
    Q[5, 5] = Q[6, 6] = (1 - phi**2) * NOISE.wander_sigma_m**2
    want = F @ P @ F.T + Q + G @ np.diag([sd * sd, sk * sk]) @ G.T
    assert Pn == pytest.approx(want, rel=1e-6, abs=1e-12)


def test_update_is_the_joseph_form():
    ekf, rng = _filter(), np.random.default_rng(11)
    x = np.array([0.4, 1.1, 3.1, 0.02, -0.01, 0.03, 0.01, 0.008])
    P = _spd(rng, 8) * 1e-3
    z = (0.5, 1.0, -3.1)  # the heading residual wraps: -3.1 - 3.1 + 2 pi
    H = np.zeros((3, 8))
    H[0, [0, 3, 5]] = H[1, [1, 4, 6]] = H[2, 2] = 1.0
    R = np.diag([NOISE.position_sigma_m**2] * 2 + [NOISE.heading_sigma_rad**2])
    K = np.linalg.solve(H @ P @ H.T + R, H @ P).T
    y = np.array([z[0] - x[0] - x[3] - x[5], z[1] - x[1] - x[4] - x[6],
                  z[2] - x[2] + 2 * math.pi])
    A = np.eye(8) - K @ H
    xn, Pn = ekf._update(x, P, z)
    assert xn == pytest.approx(x + K @ y, abs=1e-12)
    assert Pn == pytest.approx(A @ P @ A.T + K @ R @ K.T, rel=1e-9, abs=1e-15)
    assert np.array_equal(Pn, Pn.T)


def test_nees_is_the_pose_error_through_its_covariance():
    ekf = _filter()
    ekf.step(1.0, 0.2, [(0, 1.01, -1.98, 0.31)])
    e = np.array([1.1, -1.9, 0.25]) - ekf.x[:3]
    assert ekf.nees(1.1, -1.9, 0.25) == pytest.approx(
        float(e @ np.linalg.solve(ekf.P[:3, :3], e)), rel=1e-10)
