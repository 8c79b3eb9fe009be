"""The simulated driver's joint states: encoder counts, seeded noise, delay and drops (no ROS).

Each effect is checked against a route of its own: the true angles and rates of a simulation run
without the sensor, statistics of the noise, the stamps and publication times of the readings.
"""
from __future__ import annotations

import math
import random

import pytest

from omnibase_model import BaseParameters
from omnibase_sim.joint_state_sensor import JointStateSensor
from omnibase_sim.simulation import Simulation

MS = 1_000_000
PERIOD_STEPS = 10  # 1 kHz physics, states at 100 Hz


def _states(count: int, seed: int = 3):
    """(time_ns, angles, rates, torque) of ``count`` state instants of a base driven by changing torques."""
    rng = random.Random(seed)
    sim = Simulation(BaseParameters(wheel_friction=0.002), 1000, command_timeout=10.0, twist=(0.2, -0.1, 0.8))
    states = []
    for k in range(count):
        if k % 20 == 0:
            sim.command([rng.uniform(-0.3, 0.3) for _ in range(3)])
            sim.latch()
        snap = sim.snapshot()
        states.append((snap.time_ns, list(snap.wheel_angles), tuple(snap.observed.wheel_rates), list(snap.torque)))
        for _ in range(PERIOD_STEPS):
            sim.step()
    return states


def _published(sensor: JointStateSensor, states) -> list[tuple[int, object]]:
    """(sim time of publication, reading) of everything the sensor gives out over ``states``."""
    out = []
    for time_ns, angles, rates, torque in states:
        out += [(time_ns, reading) for reading in sensor.measure(time_ns, angles, rates, torque)]
    return out


def test_defaults_give_the_exact_joint_state_at_once() -> None:
    sensor = JointStateSensor()
    assert sensor.exact
    for time_ns, angles, rates, torque in _states(30):
        (reading,) = sensor.measure(time_ns, angles, rates, torque)
        assert reading == (time_ns, tuple(angles), rates, tuple(torque))


@pytest.mark.parametrize('counts', [1024, 4096, 100_000])
def test_encoder_positions_are_whole_steps_below_the_true_angle_and_velocities_their_differences(counts) -> None:
    sensor = JointStateSensor(encoder_resolution=counts)
    assert not sensor.exact
    step = 2 * math.pi / counts
    states = _states(200)
    readings = [reading for _, reading in _published(sensor, states)]
    assert len(readings) == len(states)
    moved = 0
    for (time_ns, angles, _, _), reading in zip(states, readings):
        assert reading.time_ns == time_ns
        for position, angle in zip(reading.position, angles):
            count = round(position / step)
            assert position == count * step  # a multiple of the step (the count, times the step)
            assert 0.0 <= angle - position < step * (1 + 1e-9)  # at most one step below the true angle
            moved += count != 0
    assert moved > 100  # the wheels turned through many steps
    assert readings[0].velocity == (0.0, 0.0, 0.0)  # no previous count at the first state
    for before, after in zip(readings, readings[1:]):
        period = (after.time_ns - before.time_ns) / 1e9
        assert period == 0.01
        assert after.velocity == tuple((p - q) / period for p, q in zip(after.position, before.position))


def test_encoder_velocity_is_close_to_the_true_rate_within_a_step_per_period() -> None:
    counts = 4096
    step = 2 * math.pi / counts
    states = _states(200)
    readings = [reading for _, reading in _published(JointStateSensor(encoder_resolution=counts), states)]
    for k in range(1, len(states)):
        for wheel in range(3):
            mean_rate = (states[k][1][wheel] - states[k - 1][1][wheel]) / 0.01  # the true angle difference
            assert abs(readings[k].velocity[wheel] - mean_rate) < step / 0.01 * (1 + 1e-9)


def test_restart_zeroes_the_encoder_difference() -> None:
    sensor = JointStateSensor(encoder_resolution=1024)
    states = _states(5)
    for state in states[:3]:
        sensor.measure(*state)
    sensor.restart()
    (reading,) = sensor.measure(*states[3])
    assert reading.velocity == (0.0, 0.0, 0.0)
    (reading,) = sensor.measure(*states[4])
    assert any(reading.velocity)


def _noise(seed: int, sigma: float, count: int, **kwargs) -> list[float]:
    """published - exact velocity of every wheel over ``count`` states."""
    states = _states(count)
    residuals = []
    for _, reading in _published(JointStateSensor(noise=sigma, seed=seed, **kwargs), states):
        exact = next(s[2] for s in states if s[0] == reading.time_ns)
        residuals += [v - e for v, e in zip(reading.velocity, exact)]
    return residuals


def test_noise_has_the_mean_and_standard_deviation_asked_for() -> None:
    sigma, count = 0.05, 4000
    residuals = _noise(11, sigma, count)
    n = len(residuals)
    assert n == 3 * count
    mean = math.fsum(residuals) / n
    std = math.sqrt(math.fsum((r - mean) ** 2 for r in residuals) / (n - 1))
    # 5 standard errors: sigma / sqrt(n) for the mean, about sigma / sqrt(2 n) for the standard deviation
    assert abs(mean) < 5 * sigma / math.sqrt(n)
    assert abs(std - sigma) < 5 * sigma / math.sqrt(2 * n)
    # Gaussian: the share within one sigma is 68.27 % (binomial bound, 5 standard errors)
    inside = sum(abs(r) < sigma for r in residuals) / n
    p = math.erf(1 / math.sqrt(2))
    assert abs(inside - p) < 5 * math.sqrt(p * (1 - p) / n)
    # wheels independent: the correlation of wheel 1 and wheel 2 is within 5 / sqrt(count) of zero
    w1, w2 = residuals[0::3], residuals[1::3]
    correlation = math.fsum(a * b for a, b in zip(w1, w2)) / (count * sigma * sigma)
    assert abs(correlation) < 5 / math.sqrt(count)


def test_noise_positions_stay_exact_and_the_noise_adds_to_the_encoder_difference() -> None:
    states = _states(50)
    plain = [r for _, r in _published(JointStateSensor(encoder_resolution=2048), states)]
    noisy = [r for _, r in _published(JointStateSensor(encoder_resolution=2048, noise=0.1, seed=4), states)]
    assert [r.position for r in noisy] == [r.position for r in plain]
    assert all(n.velocity != p.velocity for n, p in zip(noisy, plain))
    for n, p in zip(noisy, plain):
        assert all(abs(a - b) < 9 * 0.1 for a, b in zip(n.velocity, p.velocity))  # Box-Muller ends at 8.6 sigma


def test_same_seed_same_bits_other_seed_other_values() -> None:
    first, again, other = _noise(5, 0.02, 300), _noise(5, 0.02, 300), _noise(6, 0.02, 300)
    assert [v.hex() for v in first] == [v.hex() for v in again]
    assert all(a != b for a, b in zip(first, other))


def test_delay_publishes_each_state_stamped_t_at_the_first_state_instant_from_t_plus_delay() -> None:
    states = _states(100)
    for delay_ms, published_after_ms in ((30, 30), (25, 30), (10, 10), (1, 10)):
        sensor = JointStateSensor(delay_ns=delay_ms * MS)
        out = _published(sensor, states)
        assert [reading.time_ns for _, reading in out] == [s[0] for s in states[:len(out)]]  # in order, none lost
        assert len(out) == len(states) - published_after_ms // 10
        for published_ns, reading in out:
            assert published_ns >= reading.time_ns + delay_ms * MS  # never before sim time reached t + delay
            assert published_ns == reading.time_ns + published_after_ms * MS  # at the first instant from then
            exact = next(s for s in states if s[0] == reading.time_ns)
            assert reading.position == tuple(exact[1]) and reading.velocity == exact[2]  # values of time t


def test_drop_loses_the_fraction_asked_for_and_the_same_stamps_for_the_same_seed() -> None:
    states = _states(3000)
    for drop, seed in ((0.1, 1), (0.5, 2), (0.02, 3)):
        kept = [reading.time_ns for _, reading in _published(JointStateSensor(drop=drop, seed=seed), states)]
        n = len(states)
        lost = n - len(kept)
        assert abs(lost - drop * n) < 5 * math.sqrt(n * drop * (1 - drop))  # binomial, 5 standard deviations
        again = [reading.time_ns for _, reading in _published(JointStateSensor(drop=drop, seed=seed), states)]
        other = [reading.time_ns for _, reading in _published(JointStateSensor(drop=drop, seed=seed + 10), states)]
        assert again == kept and other != kept
        assert kept == sorted(set(kept))


def test_dropped_states_still_count_for_the_encoder_difference_and_delay_and_drop_combine() -> None:
    counts, step = 1024, 2 * math.pi / 1024
    states = _states(400)
    out = _published(JointStateSensor(encoder_resolution=counts, delay_ns=20 * MS, drop=0.3, seed=8), states)
    assert 0.6 * 398 < len(out) < 0.8 * 400
    by_time = {s[0]: s for s in states}
    for published_ns, reading in out:
        assert published_ns == reading.time_ns + 20 * MS
        k = reading.time_ns // (10 * MS)
        if k == 0:
            continue
        now, before = by_time[reading.time_ns][1], by_time[reading.time_ns - 10 * MS][1]
        expected = tuple((math.floor(a / step) * step - math.floor(b / step) * step) / 0.01
                         for a, b in zip(now, before))  # the previous measured state, published or not
        assert reading.velocity == expected


@pytest.mark.parametrize('kwargs', [dict(encoder_resolution=-1), dict(noise=-0.1), dict(noise=math.nan),
                                    dict(delay_ns=-1), dict(drop=1.0), dict(drop=-0.1)])
def test_invalid_settings_are_refused(kwargs) -> None:
    with pytest.raises(ValueError):
        JointStateSensor(**kwargs)
