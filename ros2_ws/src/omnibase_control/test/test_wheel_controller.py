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
from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.wheel_controller import CommandStatus, WheelController
from omnibase_model import BaseParameters, DerivedConstants, Heading, chassis_to_wheel_rates, heading
from omnibase_model.pid import PidGains

GAINS = PidGains(kp=0.7, ki=8.75, kd=0.002)
NORTH = Heading(1.0, 0.0)
ROUND_OFF = 1e-9
"""The float form against the numpy form, relative: both are the same law, summed in other orders."""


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
    step = controller.step(np.zeros(3), now, NORTH, 0.005)
    assert step.status is CommandStatus.NONE and np.all(np.asarray(step.reference) == 0.0)
    assert controller.submit(VelocityCommand(now - 400_000_000, 'base_link', (0.1, 0.0, 0.0)), now) is None


@pytest.mark.parametrize('pose', [None, (math.nan, 0.0), (0.0, math.inf), 'north', (1.0,), 0.3], ids=str)
def test_fixed_frame_command_needs_the_pose(params, default_settings, pose) -> None:
    controller = WheelController(params, **default_settings)
    controller.submit(VelocityCommand(0, 'odom', (0.2, 0.0, 0.0)), 0)
    assert controller.step(np.zeros(3), 0, pose, 0.005).status is CommandStatus.NO_POSE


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
    step = controller.step(np.zeros(3), 0, NORTH, 0.005)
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
        before = controller.step(np.zeros(3), k, heading(phi), dt)
    # the same motion expressed in odom: R^T (0.3, 0) = 0.3 (cos phi, sin phi)
    same = (0.3 * math.cos(phi), 0.3 * math.sin(phi), 0.0)
    controller.submit(VelocityCommand(100, 'odom', same), 100)
    after = controller.step(np.zeros(3), 100, heading(phi), dt)
    assert_allclose(after.reference, before.reference, atol=1e-12)


# ------------------------------------------------------------------ the float form against the numpy form

def _bits(values) -> bytes:
    return np.asarray(values, dtype=float).tobytes()


def _random_settings(rng: np.random.Generator) -> dict:
    """Gains, limits and options drawn so that clipping, acceleration and wheel-speed limits, saturation
    and anti-windup all act in part of the runs."""
    def limit(low: float, high: float) -> float:
        return float(rng.choice([math.inf, rng.uniform(low, high)]))
    return dict(gains=PidGains(kp=tuple(rng.uniform(0.1, 2.0, 3)), ki=tuple(rng.uniform(1.0, 20.0, 3)),
                               kd=tuple(rng.uniform(1e-4, 0.01, 3))),
                limits=CommandLimits(limit(0.2, 1.5), limit(0.5, 4.0), limit(0.5, 5.0), limit(1.0, 20.0),
                                     limit(5.0, 40.0)),
                torque_limit=limit(0.05, 1.5), anti_windup=bool(rng.integers(2)),
                derivative_time_constant=float(rng.choice([0.0, 0.005])), command_timeout=0.2,
                max_dt=0.05)


def _close(fast, reference, where) -> None:
    """Within ROUND_OFF of the numpy form, relative to the largest entry (a component may be near zero)."""
    reference = np.asarray(reference, dtype=float)
    assert_allclose(fast, reference, rtol=ROUND_OFF, atol=ROUND_OFF * float(np.max(np.abs(reference), initial=1e-300)),
                    err_msg=str(where))


@pytest.mark.parametrize('seed', range(8))
def test_float_step_equals_the_numpy_reference_to_round_off(params, seed: int) -> None:
    """WheelController against ReferenceWheelController (the model's numpy functions): statuses, faults and
    saturation flags equal; torques, references, PID outputs, eta* and V within 1e-9 relative (round-off:
    the float form takes the heading, the reference the yaw, and each sums in its own order). Random
    commands in both frames (with exact and negative zeros), gaps that time them out, a pose given or
    None, frame changes of the limiter, dt irregular and sometimes a stall, gain and limit changes."""
    from omnibase_control.wheel_controller import ReferenceWheelController
    rng = np.random.default_rng(200 + seed)
    settings = {**_random_settings(rng), 'anti_windup': seed % 2 == 0,
                'torque_limit': (math.inf, 0.3, 0.3, 1.0)[seed % 4]}  # each option with saturation
    fast, reference = WheelController(params, **settings), ReferenceWheelController(params, **settings)
    now, phi, saturated = 0, 0.3, 0
    for k in range(400):
        if rng.random() < 0.15:
            velocity = rng.normal(size=3) * rng.choice([0.05, 0.5, 2.0])
            velocity[rng.random(3) < 0.2] = float(rng.choice([0.0, -0.0]))
            command = VelocityCommand(now, str(rng.choice(['base_link', 'odom'])), tuple(velocity.tolist()))
            assert fast.submit(command, now) == reference.submit(command, now)
        if rng.random() < 0.02:
            gains = _random_settings(rng)['gains']
            fast.set_gains(gains)
            reference.set_gains(gains)
        if rng.random() < 0.02:
            limit = float(rng.choice([math.inf, 0.2, 1.0]))
            fast.set_torque_limit(limit)
            reference.set_torque_limit(limit)
        dt = float(rng.choice([0.005, 0.005, 0.01, 0.0031, 0.3]))
        now += round(dt * 1e9)
        phi += float(rng.normal()) * 0.1
        pose = None if rng.random() < 0.05 else heading(phi)
        measured = rng.normal(size=3) * rng.choice([0.1, 3.0, 20.0])
        a, b = fast.step(measured, now, pose, dt), reference.step(measured, now, pose, dt)
        assert a.status is b.status and a.fault == b.fault is None
        _close(a.reference, b.reference, k)
        for name, x, y in zip(a.pid._fields, a.pid, b.pid):
            if name == 'saturated':
                assert tuple(x) == tuple(y), k
            else:
                _close(x, y, (name, k))
        assert a.wheel_speed_factor == pytest.approx(b.wheel_speed_factor, rel=1e-12)
        _close(a.command, b.command, k)
        assert a.lyapunov == pytest.approx(b.lyapunov, rel=1e-9, abs=1e-300)
        assert a.lyapunov_rate == pytest.approx(b.lyapunov_rate, rel=1e-6, abs=1e-9 * max(1.0, abs(b.lyapunov)))
        saturated += any(a.pid.saturated)
        if rng.random() < 0.1:  # a command that came late: the step redone with it
            late = VelocityCommand(now, 'base_link', tuple(rng.normal(size=3).tolist()))
            assert fast.submit(late, now) == reference.submit(late, now)
            a, b = fast.restep(now, pose), reference.restep(now, pose)
            assert (a is None) == (b is None)
            if a is not None:
                _close(a.reference, b.reference, k)
                _close(a.pid.torque, b.pid.torque, k)
    assert saturated > 20


@pytest.mark.parametrize('seed', range(4))
def test_a_restep_gives_the_step_that_had_the_late_command_in_hand(params, seed: int) -> None:
    """A controller that steps, then takes a command and redoes the step, outputs bit for bit what one
    given the command before that step outputs, and the two go on alike; nothing to redo before the first
    step, after a reset, a gain or a torque-limit change."""
    rng = np.random.default_rng(300 + seed)
    settings = _random_settings(rng)
    late, in_hand = WheelController(params, **settings), WheelController(params, **settings)
    assert late.restep(0, NORTH) is None
    now, phi, redone = 0, 0.2, 0
    for k in range(300):
        dt = float(rng.choice([0.005, 0.005, 0.0042, 0.3]))
        now += round(dt * 1e9)
        phi += 0.05
        measured = tuple((rng.normal(size=3) * 3.0).tolist())
        arrival = now + 1_000_000  # a millisecond after the state
        command = None
        if rng.random() < 0.4:
            command = VelocityCommand(arrival, str(rng.choice(['base_link', 'odom'])),
                                      tuple((rng.normal(size=3) * 0.5).tolist()))
        first = late.step(measured, now, heading(phi), dt)
        if command is None:
            expected = in_hand.step(measured, now, heading(phi), dt)
            assert _bits(first.pid.torque) == _bits(expected.pid.torque), k
            continue
        assert late.submit(command, arrival) is None and in_hand.submit(command, arrival) is None
        again, expected = late.restep(arrival, heading(phi)), in_hand.step(measured, arrival, heading(phi), dt)
        redone += 1
        assert again.status is expected.status and _bits(again.reference) == _bits(expected.reference), k
        for name, x, y in zip(again.pid._fields, again.pid, expected.pid):
            assert _bits(x) == _bits(y), (name, k)
        assert (again.lyapunov, again.lyapunov_rate) == (expected.lyapunov, expected.lyapunov_rate)
    assert redone > 80
    late.set_gains(settings['gains'])
    assert late.restep(now, NORTH) is None
    late.step((0.0, 0.0, 0.0), now, NORTH, 0.005)
    late.set_torque_limit(1.0)
    assert late.restep(now, NORTH) is None
    late.step((0.0, 0.0, 0.0), now, NORTH, 0.005)
    late.reset()
    assert late.restep(now, NORTH) is None


# ------------------------------------------------------------------ state that cannot be poisoned

def _tracking(params, default_settings, offline, plant, velocity=(0.3, 0.1, 0.5), **overrides):
    """A controller tracking ``velocity`` for 1 s on the model plant: (controller, loop, command)."""
    controller = WheelController(params, **{**default_settings, **overrides})
    loop = offline(controller, params, plant[0](params))
    command = hold('base_link', velocity)
    loop.run(1.0, command)
    return controller, loop, command


def _poisoned_step(controller, loop, rates) -> object:
    """One step on absurd measured rates, the torque held over one period, as OfflineLoop does."""
    now = loop.now_ns
    controller.submit(VelocityCommand(now, 'base_link', (0.3, 0.1, 0.5)), now)
    step = controller.step(rates, now, heading(loop.state[2]), loop.dt)
    for _ in range(loop.substeps):
        loop.integrator.step(loop.state, [0.0, 0.0, 0.0, *step.pid.torque])
    loop.k += 1
    return step


@pytest.mark.parametrize('value', [1e19, 1e308, 3.4e38, math.nan, -math.inf], ids=str)
def test_one_absurd_joint_state_is_refused_and_tracking_goes_on(params, default_settings, offline, plant, value):
    """Regression (issue 15): one state with huge rates poisoned the integral and the D filter for good."""
    controller, loop, command = _tracking(params, default_settings, offline, plant)
    step = _poisoned_step(controller, loop, [value, 0.2, -value])
    assert 'max_joint_rate' in step.fault and step.pid.torque == (0.0, 0.0, 0.0)
    samples = loop.run(2.0, command)
    assert all(s.step.fault is None and all(map(math.isfinite, s.step.pid.torque)) for s in samples)
    assert_allclose(plant[1](params, samples[-1].state), (0.3, 0.1, 0.5), atol=0.01 * 0.5)


@pytest.mark.parametrize('value', [1e19, 1e300], ids=str)
def test_absurd_rates_within_a_raised_bound_cannot_poison_the_state(params, default_settings, offline, plant,
                                                                   value):
    """Believed huge rates (max_joint_rate raised to 1e307): the bounded integral and, where a value
    overflows, the reset keep the state finite; the loop tracks again within 2 s."""
    controller, loop, command = _tracking(params, default_settings, offline, plant, max_joint_rate=1e307)
    step = _poisoned_step(controller, loop, [value, 0.2, -value])
    assert (step.fault is None) == (value < 1e300)  # 1e300 / dt overflows the D term: reset, zero torque
    samples = loop.run(2.0, command)
    assert all(all(map(math.isfinite, s.step.pid.torque)) for s in samples)
    assert all(abs(k * i) <= controller.torque_limit for s in samples for k, i in zip(GAINS.ki, s.step.pid.integral))
    assert_allclose(plant[1](params, samples[-1].state), (0.3, 0.1, 0.5), atol=0.01 * 0.5)


@pytest.mark.filterwarnings('ignore:overflow encountered')
def test_non_finite_step_resets_and_reports(params) -> None:
    """Every limit off and an absurd but finite command: E eta overflows; the step is zero, the state reset."""
    controller = WheelController(params, GAINS)
    controller.submit(VelocityCommand(0, 'base_link', (1e308, 1e308, 1e308)), 0)
    step = controller.step((0.0, 0.0, 0.0), 0, NORTH, 0.005)
    assert 'non-finite' in step.fault and step.pid.torque == (0.0, 0.0, 0.0)
    controller.submit(VelocityCommand(1, 'base_link', (0.1, 0.0, 0.0)), 1)
    after = controller.step((0.0, 0.0, 0.0), 1, NORTH, 0.005)
    assert after.fault is None and after.status is CommandStatus.ACTIVE
    assert_allclose(after.reference, chassis_to_wheel_rates(params, (0.1, 0.0, 0.0)), rtol=1e-12)


@pytest.mark.parametrize('rates, dt', [((0.0, 0.0), 0.005), ('abc', 0.005), (None, 0.005), ((0.0, 0.0, 0.0), 0.0),
                                       ((0.0, 0.0, 0.0), -1.0), ((0.0, 0.0, 0.0), math.nan),
                                       ((0.0, 0.0, 0.0), 'x'), (np.zeros((3, 1)), 0.005)],
                         ids=['two', 'string', 'none', 'dt-zero', 'dt-negative', 'dt-nan', 'dt-string', '3x1'])
def test_malformed_step_inputs_give_a_fault_not_an_exception(params, default_settings, rates, dt) -> None:
    controller = WheelController(params, **default_settings)
    step = controller.step(rates, 0, NORTH, dt)
    assert step.fault and step.pid.torque == (0.0, 0.0, 0.0)
    assert controller.step((0.1, 0.2, 0.3), 5_000_000, NORTH, 0.005).fault is None


def test_absurd_gains_are_refused_and_the_old_ones_kept(params, default_settings) -> None:
    from omnibase_model.exceptions import ParameterError
    controller = WheelController(params, **default_settings)
    with pytest.raises(ParameterError, match="'kd'"):
        controller.set_gains(PidGains(kp=0.7, ki=8.75, kd=1e308))
    assert controller.gains == default_settings['gains']
    with pytest.raises(ParameterError, match='max_joint_rate'):
        WheelController(params, GAINS, max_joint_rate=math.inf)
    with pytest.raises(ParameterError, match='max_dt'):
        controller.set_max_dt(0.0)


@pytest.mark.parametrize('max_dt', [0.02, 10.0], ids=['clamped', 'old-rule'])
def test_a_stall_costs_no_more_torque_than_its_tracking_error(params, default_settings, offline, plant, max_dt):
    """Regression (issue 15): after a 1.5 s stall (zero torque, the base coasting on at its velocity, the
    teleop's last command now stale) the first step braked at once: the limiter moved 1.5 s worth of
    deceleration in one step and the torque saturated (the old rule, kept here as max_dt = 10 s). With
    max_dt the limiter moves max_dt worth and the integral takes e max_dt."""
    controller, loop, command = _tracking(params, default_settings, offline, plant, (0.3, 0.1, 0.0), max_dt=max_dt)
    before = loop.run(0.005, command)[-1].step
    for _ in range(1500):  # 1.5 s of physics with zero torque while the controller is stopped
        loop.integrator.step(loop.state, [0.0] * 6)
    assert_allclose(plant[1](params, loop.state), (0.3, 0.1, 0.0), atol=1e-3)  # still tracking, no spin
    step = controller.step(plant[2](params, loop.state), loop.now_ns + 1_500_000_000, heading(loop.state[2]), 1.505)
    assert step.status is CommandStatus.TIMED_OUT and step.fault is None
    if max_dt > 1.505:
        assert any(step.pid.saturated) and max(map(abs, step.pid.torque)) == controller.torque_limit  # the spike
        return
    braking = default_settings['limits'].max_linear_acceleration * max_dt  # m/s of deceleration in one step
    assert math.hypot(*before.command[:2]) - math.hypot(*step.command[:2]) == pytest.approx(braking, rel=1e-9)
    assert_allclose(step.pid.integral, np.add(before.pid.integral, np.multiply(step.pid.error, max_dt)),
                    rtol=1e-9, atol=1e-15)
    assert not any(step.pid.saturated)


def test_the_float_form_reads_the_derived_constants() -> None:
    """E, E^-1 and the diagonal of M come from one :class:`DerivedConstants`, not private copies."""
    params = BaseParameters(wheel_radius=0.05, base_radius=0.2)
    controller = WheelController(params, GAINS)
    assert controller.constants == DerivedConstants.of(params)
    assert not {'_inverse_rows', '_m11', '_m33'} & set(vars(controller))


# ------------------------------------------------------------------ emergency stop

def _travelled(samples, params) -> float:
    """Path length (m) of the base over ``samples`` (fixed-frame positions)."""
    path = np.array([s.state[:2] for s in samples])
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def test_emergency_stop_brakes_within_the_acceleration_limits_then_holds_zero_torque(params, default_settings,
                                                                                     offline, plant) -> None:
    """From 1 m/s: at rest within v^2 / (2 a_max) (+5 %), zero torque from then on whatever the commands say;
    releasing alone moves nothing, a command stamped after the release drives again."""
    controller = WheelController(params, **default_settings)
    loop = offline(controller, params, plant[0](params))
    drive = hold('base_link', (1.0, 0.0, 0.0))
    loop.run(2.0, drive)
    assert plant[1](params, loop.state)[0] == pytest.approx(1.0, abs=0.01)
    controller.emergency_stop(True, loop.now_ns)
    braking = loop.run(1.5, drive)  # the teleop keeps sending 1 m/s
    a_max = default_settings['limits'].max_linear_acceleration
    assert _travelled(braking, params) <= 1.0 ** 2 / (2 * a_max) * 1.05
    at_rest = [s for s in braking if s.step.pid.torque == (0.0, 0.0, 0.0)]
    assert at_rest and all(s.step.status is CommandStatus.EMERGENCY_STOP for s in braking)
    first = braking.index(at_rest[0])
    assert all(s.step.pid.torque == (0.0, 0.0, 0.0) for s in braking[first:])  # holds zero output
    assert np.max(np.abs(plant[2](params, loop.state))) < 0.05  # wheels at rest
    controller.emergency_stop(False, loop.now_ns)
    waiting = loop.run(0.5)  # released, but no fresh command: still stopped
    assert all(s.step.status is CommandStatus.EMERGENCY_STOP and s.step.pid.torque == (0.0, 0.0, 0.0)
               for s in waiting)
    assert _travelled(waiting, params) < 1e-3
    again = loop.run(2.0, drive)  # commands stamped after the release
    assert again[-1].step.status is CommandStatus.ACTIVE
    assert plant[1](params, loop.state)[0] == pytest.approx(1.0, abs=0.01)


def test_an_emergency_stop_survives_a_redo_and_a_second_stop(params, default_settings) -> None:
    controller = WheelController(params, **default_settings)
    controller.submit(VelocityCommand(0, 'base_link', (0.5, 0.0, 0.0)), 0)
    controller.step((0.0, 0.0, 0.0), 0, NORTH, 0.005)
    controller.emergency_stop(True, 1)
    assert controller.stopped and controller.step((0.0, 0.0, 0.0), 5_000_000, NORTH, 0.005).status is \
        CommandStatus.EMERGENCY_STOP
    controller.emergency_stop(False, 6_000_000)
    controller.emergency_stop(True, 7_000_000)  # engaged again before a fresh command: the release is void
    controller.submit(VelocityCommand(8_000_000, 'base_link', (0.5, 0.0, 0.0)), 8_000_000)
    assert controller.step((0.0, 0.0, 0.0), 10_000_000, NORTH, 0.005).status is CommandStatus.EMERGENCY_STOP
    assert controller.restep(10_000_000, NORTH).status is CommandStatus.EMERGENCY_STOP
    controller.emergency_stop(False, 11_000_000)
    controller.submit(VelocityCommand(12_000_000, 'base_link', (0.5, 0.0, 0.0)), 12_000_000)
    assert controller.step((0.0, 0.0, 0.0), 15_000_000, NORTH, 0.005).status is CommandStatus.ACTIVE
    assert not controller.stopped
