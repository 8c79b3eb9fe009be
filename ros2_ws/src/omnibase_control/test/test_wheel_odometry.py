"""Wheel odometry against closed forms (constant twists) and against the model's integrator (the order)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_control.wheel_odometry import WheelOdometry
from omnibase_model import BaseParameters, MidpointIntegrator, chassis_to_wheel_rates, world_to_wheel_rates

LAYOUTS = [BaseParameters(), BaseParameters(wheel_radius=0.05, base_radius=0.2, first_wheel_angle=0.4,
                                            wheel_axis_directions=(-1, 1, -1))]


def _exact_pose(pose: np.ndarray, twist: np.ndarray, duration: float) -> np.ndarray:
    """The pose after ``duration`` s of the constant chassis twist (vx, vy, w), in closed form."""
    x, y, phi = pose
    vx, vy, w = twist
    end = phi + w * duration
    if abs(w) < 1e-12:
        return np.array([x + (vx * math.cos(phi) - vy * math.sin(phi)) * duration,
                         y + (vx * math.sin(phi) + vy * math.cos(phi)) * duration, end])
    return np.array([x + (vx * (math.sin(end) - math.sin(phi)) + vy * (math.cos(end) - math.cos(phi))) / w,
                     y + (-vx * (math.cos(end) - math.cos(phi)) + vy * (math.sin(end) - math.sin(phi))) / w, end])


@pytest.mark.parametrize('params', LAYOUTS, ids=['paper-layout', 'other-layout'])
def test_piecewise_constant_wheel_rates_give_the_closed_form_pose(params) -> None:
    """From positions: segments of constant twist, each a few samples long (the rates changing between two
    samples), give the closed-form pose at every sample within 1e-9 m and rad, and the segment's twist."""
    rng = np.random.default_rng(60)
    odometry = WheelOdometry(params, True, max_rate=1e4)
    pose = np.array([0.3, -1.2, 0.7])
    odometry.reset(*pose)
    angles, stamp, period, worst = np.zeros(3), 0, 5_000_000, 0.0
    odometry.update(stamp, tuple(angles), (0.0, 0.0, 0.0))
    for _ in range(40):
        twist = rng.normal(size=3) * [0.5, 0.5, 2.0]
        rates = chassis_to_wheel_rates(params, twist)
        for _ in range(int(rng.integers(1, 30))):
            stamp += period
            angles = angles + rates * (period * 1e-9)
            pose = _exact_pose(pose, twist, period * 1e-9)
            assert odometry.update(stamp, tuple(angles), tuple(rates)) is None
            got = odometry.pose
            worst = max(worst, abs(got.x - pose[0]), abs(got.y - pose[1]), abs(got.yaw - pose[2]))
            assert_allclose(got.twist, twist, rtol=1e-9, atol=1e-12)
    assert worst <= 1e-9  # m and rad, over 40 segments
    assert odometry.pose.stamp_ns == stamp
    assert odometry.pose.heading == pytest.approx((math.cos(pose[2]), math.sin(pose[2])), abs=1e-12)


@pytest.mark.parametrize('from_positions', [True, False], ids=['positions', 'velocities'])
def test_a_constant_twist_from_velocities_and_positions_is_exact(from_positions: bool) -> None:
    params = LAYOUTS[1]
    twist = np.array([0.4, -0.3, 1.7])
    rates = chassis_to_wheel_rates(params, twist)
    odometry = WheelOdometry(params, from_positions, max_rate=1e4)
    odometry.reset(1.0, 2.0, -3.0)
    for k in range(2001):  # 10 s at 200 Hz
        odometry.update(k * 5_000_000, tuple(rates * k * 0.005), tuple(rates))
    pose = _exact_pose(np.array([1.0, 2.0, -3.0]), twist, 10.0)
    got = odometry.pose
    assert abs(got.x - pose[0]) < 1e-9 and abs(got.y - pose[1]) < 1e-9 and abs(got.yaw - pose[2]) < 1e-9
    assert_allclose(got.twist, twist, rtol=1e-9)


def _plant_run(params: BaseParameters, sample_every: int, from_positions: bool) -> float:
    """The odometry of a sampled run of the model (physics at 4 kHz, the torques changing smoothly), against
    the model's own pose at the end: its largest position or yaw error."""
    integrator = MidpointIntegrator(params, 1.0 / 4000)
    state = [0.0] * 9
    odometry = WheelOdometry(params, from_positions, max_rate=1e4)
    M = np.array(params.mass_matrix_diagonal)
    worst = 0.0
    for k in range(4001):
        if k % sample_every == 0:
            qdot = np.array(state[3:6]) / M
            rates = world_to_wheel_rates(params, state[2], qdot)  # Omega_r = G^T qdot (3)
            odometry.update(k * 250_000, tuple(state[6:9]), tuple(rates.tolist()))
            got = odometry.pose
            worst = max(worst, math.hypot(got.x - state[0], got.y - state[1]), abs(got.yaw - state[2]))
        t = k / 4000
        torque = [0.3 * math.sin(2.0 * t), 0.2 * math.cos(3.0 * t), 0.25 * math.sin(1.3 * t + 1.0)]
        integrator.step(state, [0.0, 0.0, 0.0, *torque])
    return worst


@pytest.mark.parametrize('from_positions', [True, False], ids=['positions', 'velocities'])
def test_a_varying_twist_is_integrated_to_second_order(from_positions: bool) -> None:
    """Halving the sampling period quarters the error (O(dt^2) over the run); at 200 Hz on a 1 s run of
    smoothly varying torques it stays under a millimetre."""
    params = LAYOUTS[0]
    coarse, fine = _plant_run(params, 40, from_positions), _plant_run(params, 20, from_positions)  # 100 Hz, 200 Hz
    assert fine < 1e-3
    assert 3.0 < coarse / fine < 5.0


def test_skipped_intervals_keep_the_pose_and_say_why() -> None:
    odometry = WheelOdometry(LAYOUTS[0], True, max_rate=100.0)
    assert odometry.update(0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) is None
    assert odometry.update(10_000_000, (0.01, 0.01, 0.01), (1.0, 1.0, 1.0)) is None  # a spin
    pose = odometry.pose
    assert 'not after' in odometry.update(10_000_000, (0.02, 0.02, 0.02), (1.0, 1.0, 1.0))
    assert 'faster than max_joint_rate' in odometry.update(20_000_000, (5.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert 'not finite' in odometry.update(30_000_000, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0))  # not taken
    assert odometry.pose[1:4] == pose[1:4]  # the pose kept
    assert odometry.update(40_000_000, (5.01, 0.01, 0.01), (0.0, 0.0, 0.0)) is None  # from the jumped sample on
    r, L = LAYOUTS[0].wheel_radius, LAYOUTS[0].base_radius
    assert odometry.pose.yaw == pytest.approx(pose.yaw + 3 * 0.01 * r / (3 * L))  # E^-1: r / (3 L) per wheel


def test_reset_moves_the_pose_and_keeps_the_wheels() -> None:
    params = LAYOUTS[0]
    odometry = WheelOdometry(params, True, max_rate=1e4)
    rates = chassis_to_wheel_rates(params, [0.2, 0.0, 0.0])
    odometry.update(0, (0.0, 0.0, 0.0), tuple(rates))
    odometry.update(1_000_000_000, tuple(rates), tuple(rates))
    assert odometry.pose.x == pytest.approx(0.2)
    odometry.reset(5.0, -1.0, math.pi / 2)
    odometry.update(2_000_000_000, tuple(2 * rates), tuple(rates))  # 0.2 m along base_link x, now odom y
    got = odometry.pose
    assert (got.x, got.y, got.yaw) == pytest.approx((5.0, -0.8, math.pi / 2), abs=1e-12)
