"""SUMO <-> model conventions: hand-computed cases in all four quadrants, the wrap, and the round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sumo_scenarios.convert import (
    heading_to_sumo_angle,
    model_to_sumo,
    sumo_angle_to_heading,
    sumo_to_model,
    wrap_angle,
)

# (SUMO angle in degrees clockwise from north, heading in radians counter-clockwise from +x)
CASES = [
    (0.0, math.pi / 2),  # north
    (90.0, 0.0),  # east
    (180.0, -math.pi / 2),  # south
    (270.0, math.pi),  # west: the wrap keeps +pi
    (45.0, math.pi / 4),  # first quadrant (north-east)
    (135.0, -math.pi / 4),  # fourth quadrant (south-east)
    (225.0, -3 * math.pi / 4),  # third quadrant (south-west)
    (315.0, 3 * math.pi / 4),  # second quadrant (north-west)
    (360.0, math.pi / 2),
    (-90.0, math.pi),
]


@pytest.mark.parametrize(("angle", "heading"), CASES)
def test_angle_to_heading(angle: float, heading: float) -> None:
    assert sumo_angle_to_heading(angle) == pytest.approx(heading, abs=1e-12)


def test_wrap_interval() -> None:
    theta = np.array([math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, 2 * math.pi, -0.5 * math.pi, 7.0])
    w = wrap_angle(theta)
    np.testing.assert_allclose(w, [math.pi, math.pi, math.pi, math.pi, 0.0, 0.0, -0.5 * math.pi, 7.0 - 2 * math.pi])
    assert np.all(w > -math.pi) and np.all(w <= math.pi)


def test_sumo_to_model_quadrants_by_hand() -> None:
    # a 4 m vehicle: the centre lies 2 m behind the front bumper along the heading
    front_x = np.array([10.0, 10.0, 10.0, 10.0, 0.0, 0.0])
    front_y = np.array([5.0, 5.0, 5.0, 5.0, 0.0, 0.0])
    angle = np.array([0.0, 90.0, 180.0, 270.0, 45.0, 225.0])
    x, y, h = sumo_to_model(front_x, front_y, angle, 4.0)
    r = math.sqrt(2.0)  # 2 m along a diagonal
    np.testing.assert_allclose(x, [10.0, 8.0, 10.0, 12.0, -r, r], atol=1e-12)
    np.testing.assert_allclose(y, [3.0, 5.0, 7.0, 5.0, -r, r], atol=1e-12)
    np.testing.assert_allclose(h, [math.pi / 2, 0.0, -math.pi / 2, math.pi, math.pi / 4, -3 * math.pi / 4], atol=1e-12)


def test_per_vehicle_lengths_broadcast() -> None:
    x, y, h = sumo_to_model([0.0, 0.0], [0.0, 0.0], [90.0, 90.0], np.array([2.0, 12.0]))
    np.testing.assert_allclose(x, [-1.0, -6.0])
    np.testing.assert_allclose(y, [0.0, 0.0], atol=1e-12)


def test_round_trip() -> None:
    rng = np.random.default_rng(0)
    fx, fy = rng.uniform(-500, 500, 200), rng.uniform(-500, 500, 200)
    angle = rng.uniform(0, 360, 200)
    length = rng.uniform(2, 15, 200)
    x, y, h = sumo_to_model(fx, fy, angle, length)
    fx2, fy2, angle2 = model_to_sumo(x, y, h, length)
    np.testing.assert_allclose(fx2, fx, atol=1e-9)
    np.testing.assert_allclose(fy2, fy, atol=1e-9)
    np.testing.assert_allclose(angle2, angle, atol=1e-9)
    assert np.all((heading_to_sumo_angle(h) >= 0) & (heading_to_sumo_angle(h) < 360))
