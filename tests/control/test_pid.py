"""The PID speed loop and the drive/brake split, against sequences worked by hand."""

from __future__ import annotations

import pytest

from parksuite.control.pid import PID, split_longitudinal


def test_derivative_term_is_the_error_rate_from_the_second_step():
    """u = kd de/dt with de/dt = (e_k - e_{k-1}) / dt; no derivative kick on the first step."""
    pid = PID(kp=0.0, ki=0.0, kd=0.5, limit=100.0)
    assert pid.step(1.0, 0.0, 0.1) == 0.0  # first step: no previous error
    assert pid.step(2.0, 0.0, 0.1) == pytest.approx(0.5 * (2.0 - 1.0) / 0.1)  # 5.0
    assert pid.step(2.0, 0.5, 0.1) == pytest.approx(0.5 * (1.5 - 2.0) / 0.1)  # -2.5
    pid.reset()
    assert pid.step(3.0, 0.0, 0.1) == 0.0  # reset forgets the previous error


def test_integrator_freezes_while_saturated_in_the_errors_direction():
    """kp = ki = 1, dt = 0.1: four steps of e = 0.5 integrate to 0.2; then e = 0.9 would give
    0.9 + 0.29 > 1, so the integrator holds 0.2 and the output is 1.1 clipped to 1; the next
    e = 0.5 gives 0.5 + 0.25 = 0.75 (0.84 had it integrated the 0.9)."""
    pid = PID(kp=1.0, ki=1.0)
    for k in range(1, 5):
        assert pid.step(0.5, 0.0, 0.1) == pytest.approx(0.5 + 0.05 * k)
    assert pid.step(0.9, 0.0, 0.1) == 1.0
    assert pid.step(0.5, 0.0, 0.1) == pytest.approx(0.75)


def test_frozen_output_keeps_the_integral_term():
    """Limit 1.5, I = 0.2 (as above): e = 1.25 saturates (1.25 + 0.325 > 1.5), the frozen
    output is 1.25 + 0.2 = 1.45 (inside the limit), not 1.25 - 0.2."""
    pid = PID(kp=1.0, ki=1.0, limit=1.5)
    for _ in range(4):
        pid.step(0.5, 0.0, 0.1)
    assert pid.step(1.25, 0.0, 0.1) == pytest.approx(1.45)


def test_saturation_is_judged_against_the_limit_not_one():
    """Limit 0.5: e = 0.8 (kp = 1, ki = 0.5, dt = 0.1) gives 0.84 > 0.5, saturated the way e
    points, so the integral stays 0 and the next e = 0.1 gives exactly 0.1 + 0.5 * 0.01."""
    pid = PID(kp=1.0, ki=0.5, limit=0.5)
    assert pid.step(0.8, 0.0, 0.1) == 0.5
    assert pid.step(0.1, 0.0, 0.1) == pytest.approx(0.1 + 0.5 * 0.1 * 0.1)


def test_frozen_output_keeps_the_derivative_term():
    """kp = ki = 1, kd = 0.01, dt = 0.1, limit 1.5: e = 0.5 then 1.3; the second step's trial
    1.3 + 0.18 + 0.01 * 8 = 1.56 saturates, so its output is 1.3 + 0.05 + 0.08 = 1.43."""
    pid = PID(kp=1.0, ki=1.0, kd=0.01, limit=1.5)
    assert pid.step(0.5, 0.0, 0.1) == pytest.approx(0.55)
    assert pid.step(1.3, 0.0, 0.1) == pytest.approx(1.43)


def test_output_exactly_at_the_limit_still_integrates():
    """kp = 0.5, ki = 1, e = 1, dt = 0.5: u = 0.5 + 0.5 = 1.0 exactly, not over the limit, so
    the integral becomes 0.5; the next e = 0 then gives 0.5."""
    pid = PID(kp=0.5, ki=1.0)
    assert pid.step(1.0, 0.0, 0.5) == 1.0
    assert pid.step(0.0, 0.0, 0.5) == pytest.approx(0.5)


def test_negative_saturation_clips_and_freezes_too():
    pid = PID(kp=1.0, ki=1.0)
    assert pid.step(-3.0, 0.0, 0.1) == -1.0
    assert pid.step(-0.2, 0.0, 0.1) == pytest.approx(-0.2 - 0.02)  # integral was frozen at 0


@pytest.mark.parametrize(("u", "v", "expected"), [
    (0.5, 1.0, (0.5, 0.0)),     # along the motion: drive
    (-0.5, 1.0, (0.0, 0.5)),    # against it: brake by |u|
    (0.5, -1.0, (0.0, 0.5)),    # reversing, a forward command brakes
    (-1.5, 1.0, (0.0, 1.0)),    # the brake saturates at 1
    (-0.5, 0.02, (-0.5, 0.0)),  # at v_eps exactly the car counts as stopped: drive
    (-0.5, 0.0, (-0.5, 0.0)),   # from rest: drive either way
])
def test_split_longitudinal(u, v, expected):
    assert split_longitudinal(u, v) == expected
