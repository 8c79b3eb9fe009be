"""The PID velocity law of Sec. IV: Lyapunov balance, the sampled law, anti-windup, bumpless gains."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.signal import lfilter

from omnibase_model.exceptions import InputError, ParameterError
from omnibase_model.kinematics import input_matrix, input_matrix_rate, world_to_wheel_rates
from omnibase_model.newton import mass_matrix, newton_dynamics
from omnibase_model.base_parameters import BaseParameters
from omnibase_model.pid import (
    MAX_GAINS,
    PidGains,
    PidOutput,
    ScalarWheelVelocityPid,
    WheelVelocityPid,
    closed_loop_derivative,
    lyapunov,
    lyapunov_rate,
    reference_from_chassis,
    reference_from_world,
)

PARAMS = {
    'frictionless': BaseParameters(),
    'friction': BaseParameters(wheel_friction=0.004),
    'heavy-wheels': BaseParameters(wheel_radius=0.06, base_radius=0.2, base_mass=4.0, base_inertia=0.05, wheel_inertia=5e-3, wheel_friction=0.01),
}
LOOP_GAINS = PidGains(kp=(0.3, 0.5, 0.4), ki=(2.0, 1.5, 2.5), kd=(0.01, 0.02, 0.015))


def v_from_state(params: BaseParameters, gains: PidGains, x: np.ndarray) -> float:
    """V written out from the state [q, qdot, theta~] (Omega* = 0, so Omega~ = G^T qdot).

    The kinetic term is that of the bare chassis plus the spinning wheels, not the package's M.
    """
    qdot, theta = x[3:6], x[6:9]
    omega = input_matrix(params, x[2]).T @ qdot
    kinetic = params.base_mass * qdot[:2] @ qdot[:2] + params.base_inertia * qdot[2] ** 2 + params.wheel_inertia * omega @ omega
    return 0.5 * (theta @ np.diag(gains.ki) @ theta + omega @ np.diag(gains.kd) @ omega + kinetic)


def loop_states(seed: int, count: int) -> np.ndarray:
    """``count`` random closed-loop states [q, qdot, theta~], shape (count, 9)."""
    return np.random.default_rng(seed).normal(size=(count, 9))


# --------------------------------------------------------------------------- continuous loop


@pytest.mark.parametrize('name', list(PARAMS), ids=list(PARAMS))
def test_lyapunov_balance_along_the_closed_loop(name: str) -> None:
    """Sec. IV: V(T) - V(0) = -int (Omega~^T K_P Omega~ + b |Omega~|^2) dt along the continuous loop (DOP853)."""
    params = PARAMS[name]
    kp = np.diag(LOOP_GAINS.kp)

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        x = z[:9]
        omega = input_matrix(params, x[2]).T @ x[3:6]
        dissipated = omega @ kp @ omega + params.wheel_friction * omega @ omega
        return np.append(closed_loop_derivative(params, LOOP_GAINS, x), dissipated)

    x0 = np.array([0.2, -0.1, 0.7, 0.4, -0.3, 2.0, 0.05, -0.08, 0.03])
    T = 12.0
    sol = solve_ivp(rhs, (0.0, T), np.append(x0, 0.0), method='DOP853', rtol=1e-12, atol=1e-14, dense_output=True)
    assert sol.success
    v0 = v_from_state(params, LOOP_GAINS, x0)
    vT = v_from_state(params, LOOP_GAINS, sol.y[:9, -1])
    assert vT - v0 == pytest.approx(-sol.y[9, -1], abs=1e-9 * v0)
    values = [v_from_state(params, LOOP_GAINS, sol.sol(t)[:9]) for t in np.linspace(0.0, T, 400)]
    assert np.all(np.diff(values) <= 1e-12 * v0)  # non-increasing
    assert vT < 1e-4 * v0  # decays toward 0


def test_lyapunov_function_matches_the_state_formula() -> None:
    """V of Sec. IV against the energies written out from the state."""
    params = PARAMS['heavy-wheels']
    for x in loop_states(11, 50):
        omega = input_matrix(params, x[2]).T @ x[3:6]
        p = mass_matrix(params) @ x[3:6]
        assert lyapunov(params, LOOP_GAINS, x[6:9], omega, p) == pytest.approx(v_from_state(params, LOOP_GAINS, x), rel=1e-12)


@pytest.mark.parametrize('name', list(PARAMS), ids=list(PARAMS))
def test_lyapunov_rate_is_the_derivative_along_the_flow(name: str) -> None:
    """dV/dt by a central difference along closed_loop_derivative equals lyapunov_rate."""
    params = PARAMS[name]
    for x in loop_states(12, 20):
        f = closed_loop_derivative(params, LOOP_GAINS, x)
        h = 1e-6
        numeric = (v_from_state(params, LOOP_GAINS, x + h * f) - v_from_state(params, LOOP_GAINS, x - h * f)) / (2 * h)
        omega = input_matrix(params, x[2]).T @ x[3:6]
        assert lyapunov_rate(params, LOOP_GAINS, omega) == pytest.approx(numeric, rel=1e-6, abs=1e-9)
        assert lyapunov_rate(params, LOOP_GAINS, omega) <= 0.0


@pytest.mark.parametrize('name', list(PARAMS), ids=list(PARAMS))
def test_closed_loop_solves_the_implicit_d_term(name: str) -> None:
    """The torque of the PID law, with Omegadot from the returned qddot, makes Newton give that qddot."""
    params = PARAMS[name]
    rng = np.random.default_rng(13)
    for x, h_e in zip(rng.normal(size=(50, 9)), rng.normal(size=(50, 3))):
        q, qdot, theta = x[:3], x[3:6], x[6:9]
        xdot = closed_loop_derivative(params, LOOP_GAINS, x, h_e)
        qddot = xdot[3:6]
        G, G_dot = input_matrix(params, q[2]), input_matrix_rate(params, q[2], qdot[2])
        omega, omegadot = G.T @ qdot, G.T @ qddot + G_dot.T @ qdot
        tau = -np.multiply(LOOP_GAINS.kp, omega) - np.multiply(LOOP_GAINS.ki, theta) - np.multiply(LOOP_GAINS.kd, omegadot)
        assert_allclose(qddot, newton_dynamics(params, q, qdot, tau, h_e).qddot, rtol=1e-10, atol=1e-12)
        assert_allclose(xdot[:3], qdot)
        assert_allclose(xdot[6:], omega)


# --------------------------------------------------------------------------- sampled law


@pytest.mark.parametrize('time_constant', [0.0, 0.05], ids=['unfiltered', 'filtered'])
def test_discrete_law_matches_the_formula(time_constant: float) -> None:
    rng = np.random.default_rng(21)
    gains = PidGains(kp=(0.5, 0.7, 0.9), ki=(3.0, 2.0, 1.0), kd=(0.01, 0.03, 0.02))
    pid = WheelVelocityPid(gains, derivative_time_constant=time_constant)
    dt, n = 0.01, 80
    measured = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    reference = rng.normal(size=(n, 3))
    error = measured - reference
    theta = np.cumsum(error, axis=0) * dt
    raw = np.vstack([np.zeros(3), np.diff(measured, axis=0) / dt])
    alpha = dt / (time_constant + dt)
    derivative = lfilter([alpha], [1.0, alpha - 1.0], raw, axis=0)
    expected = -error * gains.kp - theta * gains.ki - derivative * gains.kd
    for k in range(n):
        out = pid.update(measured[k], reference[k], dt)
        assert_allclose(out.torque, expected[k], rtol=1e-10, atol=1e-12)
        assert_allclose(out.error, error[k], rtol=1e-12, atol=1e-12)
        assert_allclose(out.integral, theta[k], rtol=1e-10, atol=1e-14)
        assert_allclose(out.derivative, derivative[k], rtol=1e-10, atol=1e-9)
        assert not out.saturated.any()


def test_saturation_clips_and_flags() -> None:
    gains = PidGains(kp=1.0, ki=1.0, kd=1e-3)
    pid = WheelVelocityPid(gains, torque_limit=(0.5, 1.0, 2.0), anti_windup=False)
    out = pid.update([1.5, -1.5, 1.0], [0.0, 0.0, 0.0], 0.01)
    unsaturated = -np.array([1.5, -1.5, 1.0]) * 1.01  # kp e + ki e dt, no derivative on the first sample
    assert_allclose(out.torque, np.clip(unsaturated, [-0.5, -1.0, -2.0], [0.5, 1.0, 2.0]))
    assert out.saturated.tolist() == [True, True, False]


def test_anti_windup_holds_only_the_deepening_direction() -> None:
    gains = PidGains(kp=1.0, ki=10.0, kd=1e-6)
    pid = WheelVelocityPid(gains, torque_limit=1.0)
    dt = 0.01
    for _ in range(200):  # e = -0.5: the integral drives the torque up to the limit, then stops
        out = pid.update([-0.5] * 3, [0.0] * 3, dt)
    held = out.integral.copy()
    assert out.saturated.all() and held[0] == pytest.approx(-0.05, abs=dt * 0.5)
    out = pid.update([-0.5] * 3, [0.0] * 3, dt)
    assert_allclose(out.integral, held)  # deepening: not integrated
    out = pid.update([0.2] * 3, [0.0] * 3, dt)  # still saturated? the step must integrate back
    assert_allclose(out.integral, held + 0.2 * dt)


def simulate(
    params: BaseParameters,
    pid: WheelVelocityPid,
    reference: np.ndarray,
    duration: float,
    dt: float,
    h_e: np.ndarray | None = None,
    gain_change: tuple[float, PidGains] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Sampled PID (zero-order hold) on the Newton model integrated by RK4; returns (Omega, tau) per sample."""
    h_e = np.zeros(3) if h_e is None else h_e
    x = np.zeros(6)

    def f(state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([state[3:], newton_dynamics(params, state[:3], state[3:], tau, h_e).qddot])

    rates, torques = [], []
    for k in range(int(round(duration / dt))):
        if gain_change is not None and math.isclose(k * dt, gain_change[0]):
            pid.set_gains(gain_change[1])
        omega = world_to_wheel_rates(params, x[2], x[3:])
        tau = pid.update(omega, reference, dt).torque
        rates.append(omega)
        torques.append(tau)
        k1 = f(x, tau)
        k2 = f(x + 0.5 * dt * k1, tau)
        k3 = f(x + 0.5 * dt * k2, tau)
        k4 = f(x + dt * k3, tau)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(rates), np.array(torques)


def test_anti_windup_reduces_overshoot_after_a_saturated_transient() -> None:
    params = BaseParameters()
    gains = PidGains(kp=0.02, ki=0.2, kd=1e-4)
    reference = reference_from_chassis(params, [0.5, 0.0, 0.0])
    dt = 0.002

    def overshoot(anti_windup: bool) -> tuple[float, float]:
        pid = WheelVelocityPid(gains, torque_limit=0.05, anti_windup=anti_windup)
        rates, torques = simulate(params, pid, reference, 8.0, dt)
        saturated_time = dt * np.count_nonzero(np.isclose(np.abs(torques), 0.05).any(axis=1))
        wheel = int(np.argmax(np.abs(reference)))
        excess = (rates[:, wheel] - reference[wheel]) * np.sign(reference[wheel])
        return float(excess.max() / abs(reference[wheel])), saturated_time

    with_aw, saturated_with = overshoot(True)
    without_aw, saturated_without = overshoot(False)
    assert saturated_with > 1.0 and saturated_without > 1.0  # a long saturated transient
    print(f'overshoot: {with_aw:.3f} with anti-windup, {without_aw:.3f} without')
    assert with_aw < 0.5 * without_aw
    assert with_aw < 0.1 and without_aw > 0.2


# --------------------------------------------------------------------------- gain changes


def test_bumpless_gain_change_hand_fed() -> None:
    old = PidGains(kp=0.5, ki=2.0, kd=0.01)
    new = PidGains(kp=(1.0, 0.2, 0.7), ki=(8.0, 0.5, 3.0), kd=(0.02, 0.005, 0.01))
    pid = WheelVelocityPid(old)
    measured = np.array([1.0, -2.0, 0.5])
    for _ in range(100):  # build an integral, then hold the error at zero
        pid.update(measured, measured - [0.3, -0.2, 0.1], 0.01)
    before = pid.update(measured, measured, 0.01)
    pid.set_gains(new)
    after = pid.update(measured, measured, 0.01)
    assert_allclose(after.torque, before.torque, rtol=1e-12)
    assert_allclose(after.integral * new.ki, before.integral * old.ki, rtol=1e-12)
    naive_jump = np.abs((np.array(new.ki) - old.ki) * before.integral)
    assert naive_jump.min() > 0.05  # what a plain gain swap would have done


def test_bumpless_gain_change_in_closed_loop() -> None:
    """Steady state against a constant push: the torque does not jump when the gains change."""
    params = BaseParameters(wheel_friction=0.002)
    old = PidGains(kp=0.05, ki=0.5, kd=1e-3)
    new = PidGains(kp=0.1, ki=2.0, kd=2e-3)
    pid = WheelVelocityPid(old)
    dt, change = 0.002, 6.0
    _, torques = simulate(params, pid, np.zeros(3), 6.2, dt, h_e=np.array([3.0, -1.0, 0.2]), gain_change=(change, new))
    k = int(round(change / dt))
    steps = np.abs(np.diff(torques, axis=0))
    jump = steps[k - 1]  # from the last sample with the old gains to the first with the new
    assert np.abs(torques[k - 1]).max() > 0.05  # the integral carries a real load
    assert jump.max() < 1e-3 * np.abs(torques[k - 1]).max()


def test_reset_forgets_the_state() -> None:
    pid = WheelVelocityPid(PidGains(1.0, 1.0, 0.1))
    first = pid.update([1.0, 2.0, 3.0], [0.0, 0.0, 0.0], 0.1)
    pid.update([2.0, 1.0, 0.0], [0.0, 0.0, 0.0], 0.1)
    pid.reset()
    assert_allclose(pid.integral, np.zeros(3))
    assert_allclose(pid.update([1.0, 2.0, 3.0], [0.0, 0.0, 0.0], 0.1).torque, first.torque)


# --------------------------------------------------------------------------- references and validation


def test_references_are_the_inverse_kinematics(geometric_wheel_rates) -> None:
    """Omega* = G^T qdot* and Omega* = E eta*, against the wheel rates of the geometry."""
    params = BaseParameters(wheel_radius=0.05, base_radius=0.2)
    phi, qdot = 0.8, np.array([0.3, -0.4, 1.2])
    G = input_matrix(params, phi)
    assert_allclose(reference_from_world(params, phi, qdot), G.T @ qdot, rtol=1e-12)
    assert_allclose(reference_from_world(params, phi, qdot), geometric_wheel_rates(params, phi, qdot), rtol=1e-12)
    eta = np.array([0.3, -0.4, 1.2])
    at_zero_yaw = geometric_wheel_rates(params, 0.0, eta)  # at phi = 0 the chassis twist is qdot
    assert_allclose(reference_from_chassis(params, eta), at_zero_yaw, rtol=1e-12)
    # a chassis-frame command needs no pose: E eta = G(q)^T R(q)^T eta for any yaw
    c, s = np.cos(phi), np.sin(phi)
    world = np.array([c * eta[0] - s * eta[1], s * eta[0] + c * eta[1], eta[2]])
    assert_allclose(reference_from_chassis(params, eta), geometric_wheel_rates(params, phi, world), rtol=1e-12)


def test_scalar_gains_broadcast() -> None:
    gains = PidGains(kp=1, ki=np.float64(2.0), kd=[0.1, 0.2, 0.3])
    assert gains.kp == (1.0, 1.0, 1.0) and gains.ki == (2.0, 2.0, 2.0) and gains.kd == (0.1, 0.2, 0.3)


@pytest.mark.parametrize(
    ('field', 'value'),
    [
        ('kp', 0.0),
        ('kp', -1.0),
        ('ki', math.inf),
        ('ki', math.nan),
        ('kd', (0.1, 0.2)),
        ('kd', (0.1, -0.2, 0.3)),
        ('kp', 'fast'),
        ('ki', True),
        ('kd', None),
        ('kd', 1e308),
        ('kp', (1.0, MAX_GAINS['kp'] * 1.01, 1.0)),
        ('ki', 3.4e38),
    ],
    ids=['zero', 'negative', 'inf', 'nan', 'two-entries', 'negative-entry', 'string', 'bool', 'none', 'kd-1e308',
         'kp-above-bound', 'ki-3.4e38'],
)
def test_gain_validation_names_the_field(field: str, value: object) -> None:
    kwargs: dict[str, object] = {'kp': 1.0, 'ki': 1.0, 'kd': 1.0, field: value}
    with pytest.raises(ParameterError, match=f"'{field}'") as info:
        PidGains(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_controller_options_are_validated() -> None:
    gains = PidGains(1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match='torque_limit'):
        WheelVelocityPid(gains, torque_limit=0.0)
    with pytest.raises(ParameterError, match='derivative_time_constant'):
        WheelVelocityPid(gains, derivative_time_constant=-0.1)
    pid = WheelVelocityPid(gains, torque_limit=np.array([1.0, 2.0, math.inf]))
    assert_allclose(pid.torque_limit, [1.0, 2.0, math.inf])
    with pytest.raises(InputError, match="'dt'"):
        pid.update(np.zeros(3), np.zeros(3), 0.0)
    with pytest.raises(InputError, match="'measured_rates'"):
        pid.update(np.zeros(2), np.zeros(3), 0.01)


# --------------------------------------------------------------------------- the float form, bounds


def _bits(values) -> bytes:
    return np.asarray(values, dtype=float).tobytes()


@pytest.mark.parametrize('seed', range(4))
def test_scalar_law_equals_the_numpy_law_bit_for_bit(seed: int) -> None:
    """ScalarWheelVelocityPid against WheelVelocityPid: every output float's bits, over random gains,
    limits (saturation), anti-windup on and off, filters, steps, restarts, gain and limit changes."""
    rng = np.random.default_rng(100 + seed)

    def gains() -> PidGains:
        return PidGains(kp=tuple(rng.uniform(0.05, 3.0, 3)), ki=tuple(rng.uniform(0.5, 30.0, 3)),
                        kd=tuple(rng.uniform(1e-4, 0.02, 3)))

    saturated = 0
    for _ in range(40):
        settings = dict(torque_limit=float(rng.choice([math.inf, 0.05, 0.4, 2.0])),
                        anti_windup=bool(rng.integers(2)),
                        derivative_time_constant=float(rng.choice([0.0, 0.005, 0.05])))
        first = gains()
        reference, scalar = WheelVelocityPid(first, **settings), ScalarWheelVelocityPid(first, **settings)
        for k in range(150):
            measured = rng.normal(size=3) * rng.choice([0.01, 1.0, 20.0])
            target = np.where(rng.random(3) < 0.2, 0.0, rng.normal(size=3) * 5.0)  # exact zeros too
            dt = float(rng.choice([0.001, 0.005, 0.01, 0.0137]))
            event = rng.random()
            if event < 0.02:
                new = gains()
                reference.set_gains(new)
                scalar.set_gains(new)
            elif event < 0.04:
                limit = float(rng.choice([math.inf, 0.1, 1.0]))
                reference.set_torque_limit(limit)
                scalar.set_torque_limit(limit)
            elif event < 0.06:
                reference.forget_previous_sample()
                scalar.forget_previous_sample()
            expected = reference.update(measured, target, dt)
            got = scalar.update(tuple(measured.tolist()), tuple(target.tolist()), dt)
            for name, a, b in zip(PidOutput._fields, expected, got):
                assert _bits(a) == _bits(b), (name, k, a, b)
            saturated += bool(expected.saturated.any())
    assert saturated > 1000  # saturation and anti-windup were exercised


def test_integral_term_never_exceeds_the_torque_limit_with_anti_windup() -> None:
    """|K_I theta~| <= limit with anti-windup at every step; without it theta~ is the plain sum of e dt.

    The measured rate ramps up towards a reference far above it, against a strong D term on the rising
    rate that opposes the integral term's torque.
    """
    gains, limit, dt, n = PidGains(kp=0.01, ki=5.0, kd=10.0), 1.0, 0.01, 300
    bounded = WheelVelocityPid(gains, torque_limit=limit)
    free = WheelVelocityPid(gains, torque_limit=limit, anti_windup=False)
    for k in range(n):
        measured = np.full(3, 0.01 * k)  # d = 1 rad/s^2 after the first step
        out = bounded.update(measured, np.full(3, 10.0), dt)
        assert np.all(np.abs(np.asarray(gains.ki) * out.integral) <= limit)
        unbounded = free.update(measured, np.full(3, 10.0), dt).integral
    assert_allclose(np.asarray(gains.ki) * out.integral, -limit, rtol=1e-12)  # held at the bound
    expected = dt * sum(0.01 * k - 10.0 for k in range(n))  # the plain sum of e dt
    assert unbounded[0] == pytest.approx(expected, rel=1e-12) and abs(gains.ki[0] * expected) > 100 * limit


def test_lowering_the_limit_clips_the_held_integral() -> None:
    pid = WheelVelocityPid(PidGains(kp=0.1, ki=10.0, kd=1e-4), torque_limit=2.0)
    for _ in range(100):
        pid.update([0.5, -0.5, 0.5], np.zeros(3), 0.01)  # integrates until the torque saturates
    assert np.all(np.abs(pid.integral) * 10.0 > 1.5)
    pid.set_torque_limit(0.1)
    assert_allclose(np.abs(pid.integral) * 10.0, [0.1, 0.1, 0.1], rtol=1e-12)


def test_forgetting_the_previous_sample_restarts_the_difference_quotient() -> None:
    """After forget_previous_sample the next D estimate only decays, d = d_prev (1 - dt / (T_f + dt))."""
    tf, dt = 0.02, 0.01
    pid = WheelVelocityPid(PidGains(1.0, 1.0, 0.01), derivative_time_constant=tf)
    pid.update([0.0, 0.0, 0.0], np.zeros(3), dt)
    before = pid.update([1.0, -2.0, 3.0], np.zeros(3), dt).derivative  # a real rate: 100, -200, 300 filtered
    pid.forget_previous_sample()
    after = pid.update([50.0, 50.0, 50.0], np.zeros(3), dt).derivative  # a jump that must not count
    assert_allclose(after, before * (1.0 - dt / (tf + dt)), rtol=1e-12)
