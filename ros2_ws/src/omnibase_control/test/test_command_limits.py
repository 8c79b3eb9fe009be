"""Command limits: speed clipping keeps the direction, bounded acceleration, common wheel scaling."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_control.command_limits import AccelerationLimiter, CommandLimits, clip_velocity, scale_to_wheel_speed

LIMITS = CommandLimits(max_linear_velocity=1.0, max_angular_velocity=2.0, max_linear_acceleration=0.5,
                       max_angular_acceleration=4.0, max_wheel_speed=10.0)


@pytest.mark.parametrize('command, expected', [
    ([0.3, 0.4, 1.0], [0.3, 0.4, 1.0]),
    ([3.0, 4.0, 0.0], [0.6, 0.8, 0.0]),
    ([0.0, 0.0, -5.0], [0.0, 0.0, -2.0]),
], ids=['inside', 'linear-too-fast', 'yaw-too-fast'])
def test_clip_velocity_keeps_the_planar_direction(command, expected) -> None:
    assert_allclose(clip_velocity(np.array(command), LIMITS), expected)


def test_acceleration_limiter_reaches_the_target_at_the_limited_rate() -> None:
    limiter = AccelerationLimiter()
    dt, target = 0.01, np.array([0.3, 0.4, 1.0])
    outputs = np.array([limiter.update(target, dt, LIMITS) for _ in range(200)])
    steps = np.diff(np.vstack([np.zeros(3), outputs]), axis=0)
    assert np.all(np.hypot(steps[:, 0], steps[:, 1]) <= 0.5 * dt + 1e-12)
    assert np.all(np.abs(steps[:, 2]) <= 4.0 * dt + 1e-12)
    # the planar part moves along the straight line to the target: |target| / a_max = 1 s = 100 steps
    assert_allclose(outputs[49, :2], 0.5 * target[:2], atol=1e-12)
    assert_allclose(outputs[99:], np.tile(target, (101, 1)), atol=1e-12)
    assert_allclose(outputs[24, 2], 1.0, atol=1e-12)  # yaw: 1 rad/s at 4 rad/s^2 = 0.25 s


def test_no_limit_passes_the_command_through() -> None:
    limiter, free = AccelerationLimiter(), CommandLimits()
    command = np.array([7.0, -3.0, 20.0])
    assert_allclose(limiter.update(clip_velocity(command, free), 0.005, free), command)


def test_wheel_speed_scaling_is_common_to_the_three_wheels() -> None:
    rates = np.array([4.0, -20.0, 16.0])
    scaled, factor = scale_to_wheel_speed(rates, 10.0)
    assert factor == pytest.approx(0.5)
    assert_allclose(scaled, [2.0, -10.0, 8.0])
    unchanged, one = scale_to_wheel_speed(rates, math.inf)
    assert one == 1.0 and np.allclose(unchanged, rates)


@pytest.mark.parametrize('field', ['max_linear_velocity', 'max_wheel_speed'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan])
def test_limits_refuse_non_positive_values(field, value) -> None:
    with pytest.raises(ValueError, match=field):
        CommandLimits(**{field: value})
