"""The points a video draws a planned path through (parksuite.sim.physics.video.drawn_points): few,
and the drawn chords close to the path."""

import numpy as np

from parksuite.sim.physics.video import PLAN_STEP_M, PLAN_TURN_RAD, drawn_points


def _chord_error(x, y, keep) -> float:
    """The largest distance from a path sample to the chord between the kept points around
    it, m."""
    worst = 0.0
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        p0, p1 = np.array([x[a], y[a]]), np.array([x[b], y[b]])
        d = p1 - p0
        pts = np.stack([x[a:b + 1], y[a:b + 1]], axis=1) - p0
        t = np.clip(pts @ d / (d @ d), 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(pts - t[:, None] * d, axis=1).max()))
    return worst


def test_an_arc_is_drawn_within_a_centimetre_through_few_points():
    s = np.arange(0.0, 10.0, 0.01)  # 10 m of a 5 m radius, 1 cm samples
    yaw = s / 5.0
    x, y = 5.0 * np.sin(yaw), 5.0 * (1.0 - np.cos(yaw))
    keep = drawn_points(yaw, s)
    assert keep[0] == 0 and keep[-1] == s.size - 1
    assert keep.size <= 2.0 / PLAN_TURN_RAD + 2  # 2 rad of turn
    assert np.diff(yaw[keep]).max() <= PLAN_TURN_RAD + 0.01 / 5.0 + 1e-9  # one sample past
    assert _chord_error(x, y, keep) < PLAN_STEP_M * PLAN_TURN_RAD / 8


def test_a_straight_is_drawn_in_steps_of_at_most_a_metre():
    s = np.arange(0.0, 7.3, 0.01)
    keep = drawn_points(np.zeros_like(s), s)
    assert keep[0] == 0 and keep[-1] == s.size - 1
    assert np.diff(s[keep]).max() <= PLAN_STEP_M + 0.01
    assert keep.size <= 9


def test_a_heading_across_pi_is_a_small_turn():
    s = np.arange(0.0, 1.5, 0.01)
    yaw = np.where(np.arange(s.size) % 2 == 0, np.pi - 1e-3, -np.pi + 1e-3)  # the same heading
    assert drawn_points(yaw, s).size == 3  # start, the 1 m step, end
