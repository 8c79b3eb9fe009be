"""The controller without ROS, closing the loop on the model's MidpointIntegrator (an independent plant).

Targets are closed-form: the commanded velocity itself, a rest state, a Lyapunov function that must
not grow. Figures (settling times, V growth) go to the test report through ``record_property``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_control.command_limits import CommandLimits
from omnibase_control.commands import VelocityCommand
from omnibase_control.wheel_controller import CommandStatus, WheelController
from omnibase_model import chassis_to_wheel_rates
from omnibase_model.pid import PidGains

GAINS = PidGains(kp=0.7, ki=8.75, kd=0.002)


def hold(frame: str, velocity) -> callable:
    """A command source re-sending one command every period (a teleop at the control rate)."""
    return lambda now: VelocityCommand(now, frame, tuple(velocity))


def settling_time(t: np.ndarray, y: np.ndarray, target: float, band: float) -> float:
    """First time after which |y - target| stays within ``band``."""
    outside = np.nonzero(np.abs(y - target) > band)[0]
    return 0.0 if outside.size == 0 else float(t[min(outside[-1] + 1, t.size - 1)])


@pytest.mark.parametrize('eta', [(0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 2.0), (0.3, -0.2, 1.0)],
                         ids=['x', 'y', 'yaw', 'combined'])
def test_step_commands_reach_the_velocity_within_one_percent(params, default_settings, offline, plant, eta,
                                                             record_property) -> None:
    controller = WheelController(params, **default_settings)
    samples = offline(controller, params, plant[0](params)).run(3.0, hold('base_link', eta))
    t = np.array([s.t for s in samples])
    twist = np.array([plant[1](params, s.state) for s in samples])
    scale = max(abs(v) for v in eta)
    assert np.max(np.abs(twist[-100:] - eta)) < 0.01 * scale  # the last 0.5 s
    main = int(np.argmax(np.abs(eta)))
    settle = settling_time(t, twist[:, main], eta[main], 0.02 * scale)
    record_property('settling_time_2pct_s', settle)
    assert settle < 1.0
    assert_allclose(samples[-1].step.reference, chassis_to_wheel_rates(params, eta), rtol=1e-12)  # (3)


def test_regulation_to_rest_v_does_not_grow_and_decays(params, offline, plant, record_property) -> None:
    controller = WheelController(params, GAINS, derivative_time_constant=0.005)  # no saturation, no limits
    loop = offline(controller, params, plant[0](params, pose=(0.3, -0.2, 0.7), eta=(0.2, 0.1, 0.5)))
    v = np.array([s.step.lyapunov for s in loop.run(3.0)])
    growth = float(np.max(np.diff(v)) / v[0])
    record_property('max_V_increase_over_V0', growth)
    assert growth <= 1e-9  # discretisation allowance; measured: V decreases at every sample
    assert v[-1] < 1e-12 * v[0]
    kinetic0 = 0.5 * sum(m * w**2 for m, w in zip(params.mass_matrix_diagonal, (0.2, 0.1, 0.5)))
    assert v[0] == pytest.approx(kinetic0 + 0.5 * 0.002 * np.sum(chassis_to_wheel_rates(params, (0.2, 0.1, 0.5))**2)
                                 + 0.5 * 8.75 * np.sum((0.005 * chassis_to_wheel_rates(params, (0.2, 0.1, 0.5)))**2))


def overshoot(params, offline, plant, speed: float, anti_windup: bool) -> float:
    controller = WheelController(params, GAINS, torque_limit=0.3, anti_windup=anti_windup,
                                 derivative_time_constant=0.005)
    samples = offline(controller, params, plant[0](params)).run(6.0, hold('base_link', (speed, 0.0, 0.0)))
    vx = np.array([plant[1](params, s.state)[0] for s in samples])
    assert abs(vx[-1] - speed) < 0.01 * speed  # both settle eventually
    return float(vx.max() / speed - 1.0)


def test_anti_windup_keeps_the_overshoot_from_growing_with_the_saturated_time(params, offline, plant,
                                                                              record_property) -> None:
    short = {aw: overshoot(params, offline, plant, 0.1, aw) for aw in (True, False)}
    long = {aw: overshoot(params, offline, plant, 0.6, aw) for aw in (True, False)}
    record_property('overshoot_short_long_with_aw', (short[True], long[True]))
    record_property('overshoot_short_long_without_aw', (short[False], long[False]))
    assert long[True] <= short[True] + 0.01  # no growth with anti-windup
    assert long[False] > short[False] + 0.1  # without it, the longer saturated time winds the integral up
    assert long[False] > 10.0 * long[True]


def test_a_timed_out_command_brakes_the_base_to_rest(params, default_settings, offline, plant) -> None:
    controller = WheelController(params, **default_settings)
    loop = offline(controller, params, plant[0](params))
    once = lambda now: VelocityCommand(0, 'base_link', (0.4, 0.0, 0.0)) if now == 0 else None  # noqa: E731
    samples = loop.run(2.0, once)
    statuses = [s.step.status for s in samples]
    timeout_index = statuses.index(CommandStatus.TIMED_OUT)
    assert samples[timeout_index].t == pytest.approx(0.5 + 0.005)  # first sample with age > 0.5 s
    assert plant[1](params, samples[timeout_index].state)[0] == pytest.approx(0.4, rel=0.01)
    assert np.all([np.asarray(s.step.reference) == 0.0 for s in samples[timeout_index + 60:]])
    assert np.max(np.abs(plant[1](params, samples[-1].state))) < 1e-3  # braked to rest


def test_stale_nan_and_absurd_commands_are_refused(params, default_settings) -> None:
    controller = WheelController(params, **default_settings)
    now = 10_000_000_000
    refused = [controller.submit(VelocityCommand(now - 600_000_000, 'base_link', (0.1, 0.0, 0.0)), now),
               controller.submit(VelocityCommand(now, 'base_link', (math.nan, 0.0, 0.0)), now),
               controller.submit(VelocityCommand(now, 'base_link', (50.0, 0.0, 0.0)), now),
               controller.submit(VelocityCommand(now, 'map', (0.1, 0.0, 0.0)), now)]
    assert [r.kind for r in refused] == ['stale', 'non-finite', 'too fast', 'frame']
    assert 'stamped 0.600 s ago' in refused[0].reason and 'neither' in refused[3].reason
    step = controller.step(np.zeros(3), now, 0.0, 0.005)
    assert step.status is CommandStatus.NONE and np.all(np.asarray(step.reference) == 0.0)
    assert controller.submit(VelocityCommand(now - 400_000_000, 'base_link', (0.1, 0.0, 0.0)), now) is None


def test_fixed_frame_command_needs_the_pose(params, default_settings) -> None:
    controller = WheelController(params, **default_settings)
    controller.submit(VelocityCommand(0, 'odom', (0.2, 0.0, 0.0)), 0)
    assert controller.step(np.zeros(3), 0, None, 0.005).status is CommandStatus.NO_POSE


def test_strafe_while_spinning_follows_the_fixed_frame_velocity(params, default_settings, offline, plant) -> None:
    """odom command (0.3, 0) m/s at 1.5 rad/s: the chassis turns, its fixed-frame velocity must not."""
    controller = WheelController(params, **default_settings)
    samples = offline(controller, params, plant[0](params, pose=(0.0, 0.0, 0.4))).run(
        4.0, hold('odom', (0.3, 0.0, 1.5)))
    late = samples[200:]  # after 1 s
    qdot = np.array([np.array(s.state[3:6]) / params.mass_matrix_diagonal for s in late])
    assert_allclose(qdot, np.tile([0.3, 0.0, 1.5], (len(late), 1)), atol=0.01 * 1.5)
    assert late[-1].state[2] - late[0].state[2] == pytest.approx(1.5 * (late[-1].t - late[0].t), rel=0.01)
    path = np.array([s.state[:2] for s in samples])
    assert np.max(np.abs(path[:, 1])) < 0.01  # a straight line along odom x


def test_wheel_speed_limit_scales_the_reference_keeping_the_direction(params) -> None:
    limits = CommandLimits(max_wheel_speed=10.0)
    controller = WheelController(params, GAINS, limits=limits)
    eta = np.array([0.5, 0.3, 1.0])  # wheel rates up to 21 rad/s
    controller.submit(VelocityCommand(0, 'base_link', tuple(eta)), 0)
    step = controller.step(np.zeros(3), 0, 0.0, 0.005)
    assert np.max(np.abs(step.reference)) == pytest.approx(10.0)
    assert_allclose(np.asarray(step.command) / step.wheel_speed_factor, eta, rtol=1e-12)  # same direction, shorter
    assert_allclose(step.reference, chassis_to_wheel_rates(params, step.command), rtol=1e-12)


def steady_state_under_friction(params_friction, offline, plant):
    controller = WheelController(params_friction, GAINS, derivative_time_constant=0.005)
    loop = offline(controller, params_friction, plant[0](params_friction))
    command = hold('base_link', (0.3, 0.1, 0.5))
    loop.run(3.0, command)
    return controller, loop, command


def test_gain_change_is_bumpless(offline, plant) -> None:
    from omnibase_model import BaseParameters
    params = BaseParameters(wheel_friction=0.004)  # friction: the integral holds a non-zero torque
    controller, loop, command = steady_state_under_friction(params, offline, plant)
    before = loop.run(0.05, command)[-1].step
    integral_torque = np.asarray(GAINS.ki) * before.pid.integral
    assert np.max(np.abs(integral_torque)) > 0.02  # a jump would show
    new = PidGains(kp=1.4, ki=20.0, kd=0.004)
    controller.set_gains(new)
    after = loop.run(0.005, command)[-1].step
    naive_jump = np.max(np.abs((np.asarray(new.ki) - np.asarray(GAINS.ki)) * before.pid.integral))
    jump = np.max(np.abs(np.subtract(after.pid.torque, before.pid.torque)))
    assert jump < 0.01 * naive_jump and jump < 1e-3
    assert_allclose(after.pid.integral * np.asarray(new.ki), integral_torque, rtol=1e-3)


def test_torque_limit_change_keeps_the_integral(offline, plant) -> None:
    from omnibase_model import BaseParameters
    params = BaseParameters(wheel_friction=0.004)
    controller, loop, command = steady_state_under_friction(params, offline, plant)
    before = loop.run(0.05, command)[-1].step
    controller.set_torque_limit(0.5)
    after = loop.run(0.005, command)[-1].step
    assert controller.torque_limit == 0.5
    assert np.max(np.abs(np.subtract(after.pid.torque, before.pid.torque))) < 1e-3
    controller.set_torque_limit(0.01)
    assert np.max(np.abs(loop.run(0.005, command)[-1].step.pid.torque)) == pytest.approx(0.01)


def test_switching_command_frames_keeps_the_limited_command_continuous(params) -> None:
    limits = CommandLimits(max_linear_acceleration=1.0)
    controller = WheelController(params, GAINS, limits=limits)
    phi, dt = 1.2, 0.005
    for k in range(100):  # ramp to 0.3 m/s along base_link x
        controller.submit(VelocityCommand(k, 'base_link', (0.3, 0.0, 0.0)), k)
        before = controller.step(np.zeros(3), k, phi, dt)
    # the same motion expressed in odom: R^T (0.3, 0) = 0.3 (cos phi, sin phi)
    same = (0.3 * math.cos(phi), 0.3 * math.sin(phi), 0.0)
    controller.submit(VelocityCommand(100, 'odom', same), 100)
    after = controller.step(np.zeros(3), 100, phi, dt)
    assert_allclose(after.reference, before.reference, atol=1e-12)
