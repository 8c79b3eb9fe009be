"""Command limits: speed clipping keeps the direction, bounded acceleration, common wheel scaling."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_control.command_limits import (AccelerationLimiter, CommandLimits, clip_velocity, clipped_velocity,
                                             limited_step, planar_norm, scale_to_wheel_speed, scaled_to_wheel_speed)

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


# ------------------------------------------------------------------ the float forms against the numpy forms

ROUND_OFF = 1e-14
"""Relative: the float forms and the numpy forms are the same limits, rounded in other orders."""


def _close(fast, reference) -> None:
    reference = np.asarray(reference, dtype=float)
    np.testing.assert_allclose(fast, reference, rtol=ROUND_OFF,
                               atol=ROUND_OFF * float(np.max(np.abs(reference), initial=1e-300)))


def _vectors(rng: np.random.Generator, count: int) -> np.ndarray:
    """Random [vx, vy, wz] of several scales, with exact and negative zeros mixed in."""
    values = rng.normal(size=(count, 3)) * rng.choice([1e-6, 0.01, 0.5, 3.0, 1e3], size=(count, 1))
    values[rng.random((count, 3)) < 0.1] = 0.0
    values[rng.random((count, 3)) < 0.05] = -0.0
    return values


def test_planar_norm_is_within_an_ulp_of_the_exact_norm() -> None:
    """sqrt(x x + y y) against the norm in exact rational arithmetic (rounded once at the end)."""
    from fractions import Fraction
    rng = np.random.default_rng(30)
    for x, y in _vectors(rng, 5000)[:, :2].tolist():
        exact = math.sqrt(float(Fraction(x) ** 2 + Fraction(y) ** 2))  # one rounding of the sum, one of the root
        assert abs(planar_norm(x, y) - exact) <= math.ulp(exact)


def test_float_limits_agree_with_the_numpy_limits() -> None:
    """clipped_velocity, limited_step and scaled_to_wheel_speed against their numpy forms, with limits
    at the scale of the values (clipping and limiting active about half the time, and near the edge)."""
    rng = np.random.default_rng(31)
    for _ in range(200):
        limits = CommandLimits(*(float(rng.choice([math.inf, rng.uniform(0.01, 2.0)])) for _ in range(5)))
        limiter, output = AccelerationLimiter(), (0.0, 0.0, 0.0)
        for target in _vectors(rng, 50):
            dt = float(rng.choice([0.005, 0.01, 0.1]))
            clipped = clip_velocity(target, limits)
            _close(clipped_velocity(tuple(target.tolist()), limits), clipped)
            expected = limiter.update(clipped, dt, limits)
            output = limited_step(output, tuple(clipped.tolist()), dt, limits)
            _close(output, expected)
            limiter.reset(np.array(output))  # each form from the same state: no drift of round-off
            scaled, factor = scale_to_wheel_speed(target, limits.max_wheel_speed)
            got, got_factor = scaled_to_wheel_speed(tuple(target.tolist()), limits.max_wheel_speed)
            _close(got, scaled)
            assert got_factor == factor  # the same max and one division
    edge = CommandLimits(max_linear_velocity=0.5)
    for scale in (1.0 - 1e-16, 1.0, 1.0 + 1e-16, 0.999, 1.001):  # at the shortcut's margin and the limit
        command = np.array([0.3, 0.4, 0.0]) * scale
        clipped = clipped_velocity(tuple(command.tolist()), edge)
        _close(clipped, clip_velocity(command, edge))
        assert math.hypot(clipped[0], clipped[1]) <= 0.5 * (1.0 + 2e-16)
