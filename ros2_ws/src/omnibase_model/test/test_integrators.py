"""The implicit midpoint integrator: passivity, order, closed-form solutions, batch = single."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import (
    BaseParameters,
    BatchMidpointIntegrator,
    MidpointIntegrator,
    dissipated_power,
    hamiltonian,
    output,
    rk4_step,
    rotation,
    state_derivative,
    supplied_power,
    wheel_matrix,
)

solve_ivp = pytest.importorskip('scipy.integrate').solve_ivp

HEAVY_WHEELS = BaseParameters(wheel_radius=0.05, base_radius=0.2, base_mass=4.0, base_inertia=0.05,
                              wheel_inertia=5e-3, wheel_friction=0.0)


def with_friction(params: BaseParameters, b: float) -> BaseParameters:
    return BaseParameters(**{**params.__dict__, 'wheel_friction': b})


def random_state(rng: np.random.Generator, params: BaseParameters) -> list[float]:
    M = np.array(params.mass_matrix_diagonal)
    qdot = rng.normal(size=3) * [0.5, 0.5, 3.0]
    return [*rng.normal(size=2), rng.uniform(-4, 4), *(M * qdot), *rng.uniform(-3, 3, 3)]


@pytest.mark.parametrize('layout', [{}, {'first_wheel_angle': 0.4, 'wheel_axis_directions': (-1, 1, -1)}],
                         ids=['paper-layout', 'other-layout'])
@pytest.mark.parametrize('friction', [0.0, 0.02], ids=['frictionless', 'friction'])
def test_discrete_passivity(friction: float, layout: dict) -> None:
    """H_{k+1} - H_k = supplied - dissipated at every step; the sums telescope over 10,000 steps.

    The balance is checked twice: with the energies the step reports, and with an independent
    route, dt (u^T y - b |Omega_r|^2) of the port-Hamiltonian model (21) evaluated at the
    midpoint state (x_k + x_{k+1}) / 2.
    """
    params = BaseParameters(**{**with_friction(HEAVY_WHEELS, friction).__dict__, **layout})
    rng = np.random.default_rng(40)
    dt = 1e-3
    integrator = MidpointIntegrator(params, dt)
    state = random_state(rng, params)
    H = [hamiltonian(params, state[:6])]
    balance, independent = [], []
    for _ in range(10_000):
        u = rng.normal(size=6) * [5, 5, 0.5, 0.3, 0.3, 0.3]
        before = np.array(state[:6])
        supplied, dissipated = integrator.step(state, u.tolist())
        H.append(hamiltonian(params, state[:6]))
        balance.append(supplied - dissipated)
        midpoint = 0.5 * (before + np.array(state[:6]))
        independent.append(dt * (supplied_power(params, midpoint, u) - dissipated_power(params, midpoint)))
        assert dissipated >= 0.0
    H, balance, independent = np.array(H), np.array(balance), np.array(independent)
    scale = np.maximum(H[1:], H[:-1])
    for steps in (balance, independent):
        assert np.all(np.abs(np.diff(H) - steps) <= 1e-13 * scale)
        assert abs((H[-1] - H[0]) - steps.sum()) <= 1e-11 * H.max()
    assert np.ptp(H) > 0.1 * H.max()  # the input really moves energy in and out


@pytest.mark.parametrize('friction', [0.0, 0.02], ids=['frictionless', 'friction'])
def test_free_motion_energy(friction: float) -> None:
    """Without input H is constant (no friction) or decreases by exactly the dissipated energy."""
    params = with_friction(HEAVY_WHEELS, friction)
    integrator = MidpointIntegrator(params, 1e-3)
    state = random_state(np.random.default_rng(41), params)
    H0 = hamiltonian(params, state[:6])
    lost = sum(integrator.step(state, [0.0] * 6)[1] for _ in range(2000))
    H1 = hamiltonian(params, state[:6])
    assert_allclose(H0 - H1, lost, rtol=1e-9, atol=1e-12 * H0)
    assert (lost > 1e-3 * H0) == (friction > 0)


def augmented_rhs(params: BaseParameters, u: np.ndarray):
    """[xdot; theta_dot] with theta_dot = Omega_r, the second half of the output y (21)."""

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        return np.concatenate([state_derivative(params, z[:6], u), output(params, z[:6])[3:]])

    return rhs


def reference(params: BaseParameters, z0: np.ndarray, u: np.ndarray, T: float) -> np.ndarray:
    sol = solve_ivp(augmented_rhs(params, u), (0, T), z0, method='DOP853', rtol=1e-12, atol=1e-12)
    return sol.y[:, -1]


def fitted_order(errors: list[float]) -> float:
    steps = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    return float(np.mean(steps))


@pytest.mark.parametrize('friction', [0.0, 0.05], ids=['frictionless', 'friction'])
def test_midpoint_order_two(friction: float) -> None:
    params = with_friction(HEAVY_WHEELS, friction)
    rng = np.random.default_rng(42)
    z0 = np.array(random_state(rng, params))
    u = rng.normal(size=6) * [2, 2, 0.2, 0.2, 0.2, 0.2]
    T = 0.5
    exact = reference(params, z0, u, T)
    errors = []
    for n in (50, 100, 200, 400):
        integrator = MidpointIntegrator(params, T / n)
        state = z0.tolist()
        for _ in range(n):
            integrator.step(state, u.tolist())
        errors.append(np.abs(np.array(state) - exact).max())
    assert 1.9 <= fitted_order(errors) <= 2.1, errors


def test_rk4_order_four() -> None:
    params = with_friction(HEAVY_WHEELS, 0.05)
    rng = np.random.default_rng(43)
    z0 = np.array(random_state(rng, params))
    u = rng.normal(size=6) * [2, 2, 0.2, 0.2, 0.2, 0.2]
    T = 0.5
    exact = reference(params, z0, u, T)[:6]
    errors = []
    for n in (10, 20, 40):
        x = z0[:6]
        for _ in range(n):
            x = rk4_step(params, x, u, T / n)
        errors.append(np.abs(x - exact).max())
    assert min(errors) > 1e-9  # well above the reference's own error
    assert 3.8 <= fitted_order(errors) <= 4.2, errors


def run(params: BaseParameters, state: list[float], u: list[float], dt: float, T: float) -> list[float]:
    integrator = MidpointIntegrator(params, dt)
    for _ in range(round(T / dt)):
        integrator.step(state, u)
    return state


def test_closed_form_yaw_spin_up_with_friction() -> None:
    r"""Equal wheel torques tau0 from rest: no planar force, yaw torque tau_z = 3 L tau0 / r.

    With c = 3 b L^2 / r^2 (b G G^T, third diagonal entry): M33 phiddot = tau_z - c phidot,
    so phidot(t) = (tau_z / c)(1 - exp(-c t / M33)),
    phi(t) = (tau_z / c)(t - (M33 / c)(1 - exp(-c t / M33))), and each wheel turns L phi / r.
    """
    params = with_friction(HEAVY_WHEELS, 0.01)
    r, L, b = params.wheel_radius, params.base_radius, params.wheel_friction
    tau0, T = 0.05, 2.0
    M33 = params.base_inertia + 3 * params.wheel_inertia * L**2 / r**2
    c, tau_z = 3 * b * L**2 / r**2, 3 * L * tau0 / r
    decay = 1.0 - math.exp(-c * T / M33)
    phi = (tau_z / c) * (T - (M33 / c) * decay)
    phidot = (tau_z / c) * decay
    errors = []
    for dt in (4e-3, 2e-3):
        s = run(params, [0.0] * 9, [0.0, 0.0, 0.0, tau0, tau0, tau0], dt, T)
        assert s[0] == 0.0 and s[1] == 0.0 and s[3] == 0.0 and s[4] == 0.0
        assert_allclose(s[6:], [L * s[2] / r] * 3, rtol=1e-12)
        errors.append(max(abs(s[2] - phi) / phi, abs(s[5] / M33 - phidot) / phidot))
    assert errors[-1] < 1e-5
    assert 3.6 < errors[0] / errors[1] < 4.4


def test_closed_form_uniform_acceleration() -> None:
    r"""No spin, no friction, constant h_e: C = 0 (phidot = 0), so qddot = h_e / M11 and
    x(t) = x0 + v0 t + F t^2 / (2 M11) with M11 = m_b + 3 J_r / (2 r^2); the wheels turn by
    E R(phi0) (q(t) - q0). The midpoint rule integrates a quadratic exactly."""
    params = HEAVY_WHEELS
    M11 = params.base_mass + 1.5 * params.wheel_inertia / params.wheel_radius**2
    rng = np.random.default_rng(44)
    q0 = np.array([*rng.normal(size=2), rng.uniform(-3, 3)])
    v0 = np.array([*rng.normal(size=2), 0.0])
    F = np.array([*rng.normal(size=2) * 3, 0.0])
    T = 1.5
    s = run(params, [*q0, *(M11 * v0[:2]), 0.0, 0.0, 0.0, 0.0], [*F, 0.0, 0.0, 0.0], 1e-2, T)
    q_exact = q0 + v0 * T + F * T**2 / (2 * M11)
    assert_allclose(s[:3], q_exact, rtol=1e-12, atol=1e-12)
    assert_allclose(s[3:5], M11 * (v0[:2] + F[:2] * T / M11), rtol=1e-12)
    theta = wheel_matrix(params) @ rotation(q0[2]) @ (q_exact - q0)
    assert_allclose(s[6:], theta, rtol=1e-10, atol=1e-12)


def test_closed_form_free_spin_rotates_the_momentum() -> None:
    r"""No input, no friction, spin w: p3 and w stay constant; with k = 3 J_r / (2 r^2),
    pdot_xy = -C qdot = -k w [ydot, -xdot], i.e. in complex form pdot = i (k w / M11) p:
    the fixed-frame momentum rotates at rate Omega_p = k w / M11, p(t) = p0 exp(i Omega_p t),
    and the base moves on a circle, z(t) = z0 + p0 (exp(i Omega_p t) - 1) / (i Omega_p M11)."""
    params = HEAVY_WHEELS
    k = 1.5 * params.wheel_inertia / params.wheel_radius**2
    M11 = params.base_mass + k
    M33 = params.base_inertia + 3 * params.wheel_inertia * params.base_radius**2 / params.wheel_radius**2
    w, p0, z0, T = 6.0, 0.8 - 0.5j, 0.3 + 0.1j, 2.0
    rate = k * w / M11
    p_exact = p0 * np.exp(1j * rate * T)
    z_exact = z0 + p0 * (np.exp(1j * rate * T) - 1) / (1j * rate * M11)
    errors = []
    for dt in (4e-3, 2e-3):
        s = run(params, [z0.real, z0.imag, 0.0, p0.real, p0.imag, M33 * w, 0, 0, 0], [0.0] * 6, dt, T)
        assert_allclose(s[5], M33 * w, rtol=1e-15)
        assert_allclose(s[2], w * T, rtol=1e-12)
        assert_allclose(abs(s[3] + 1j * s[4]), abs(p0), rtol=1e-12)  # a pure rotation per step
        errors.append(max(abs(s[3] + 1j * s[4] - p_exact), abs(s[0] + 1j * s[1] - z_exact)))
    assert errors[-1] < 3e-5
    assert 3.6 < errors[0] / errors[1] < 4.4


@pytest.mark.parametrize('n, threads', [(257, 1), (257, 2), (5, 1)], ids=['one-thread', 'two-threads', 'scalar-path'])
@pytest.mark.parametrize('friction', [0.0, 0.03], ids=['frictionless', 'friction'])
def test_batch_equals_single(n: int, threads: int, friction: float) -> None:
    params = with_friction(HEAVY_WHEELS, friction)
    rng = np.random.default_rng(45)
    states = np.array([random_state(rng, params) for _ in range(n)])
    states[:, 2] *= 30.0  # many turns
    batch = BatchMidpointIntegrator(params, 2e-3, states, threads=threads)
    single = MidpointIntegrator(params, 2e-3)
    rows = states.tolist()
    try:
        for _ in range(5):
            u = rng.normal(size=(n, 6))
            batch.step(u, energies=True)
            energies = np.array([single.step(rows[i], u[i].tolist()) for i in range(n)])
            scale = np.abs(rows).max(axis=0)  # per component, so tiny entries are not over-weighted
            assert_allclose(batch.states() / scale, np.array(rows) / scale, rtol=1e-14, atol=1e-14)
            assert_allclose(batch.supplied_energy, energies[:, 0], rtol=1e-13, atol=1e-14 * np.abs(energies).max())
            assert_allclose(batch.dissipated_energy, energies[:, 1], rtol=1e-13, atol=1e-300)
        batch.step(np.zeros((n, 6)))  # energies=False leaves the last energies alone
        assert_allclose(batch.supplied_energy, energies[:, 0], rtol=1e-13, atol=1e-14 * np.abs(energies).max())
    finally:
        batch.close()


def test_step_is_periodic_in_yaw() -> None:
    """Shifting phi by whole turns changes nothing but phi (the step reduces angles itself)."""
    params = with_friction(HEAVY_WHEELS, 0.02)
    rng = np.random.default_rng(47)
    integrator = MidpointIntegrator(params, 1e-3)
    for turns in (-7, -1, 1, 3, 1000):
        base = random_state(rng, params)
        base[2] = rng.uniform(-np.pi, np.pi)
        shifted = list(base)
        shifted[2] += 2 * np.pi * turns
        u = rng.normal(size=6).tolist()
        integrator.step(base, u)
        integrator.step(shifted, u)
        assert_allclose(shifted[2] - 2 * np.pi * turns, base[2], atol=1e-12 * (1 + abs(turns)))
        others = [0, 1, 3, 4, 5, 6, 7, 8]
        assert_allclose([shifted[i] for i in others], [base[i] for i in others], rtol=1e-11, atol=1e-12 * (1 + abs(turns)))


def test_step_array_matches_step_and_rk4() -> None:
    params = with_friction(HEAVY_WHEELS, 0.02)
    rng = np.random.default_rng(46)
    state = random_state(rng, params)
    u = rng.normal(size=6)
    result = MidpointIntegrator(params, 1e-4).step_array(state[:6], state[6:], u)
    copy = list(state)
    energies = MidpointIntegrator(params, 1e-4).step(copy, u.tolist())
    assert_allclose(result.x, copy[:6], rtol=0, atol=0)
    assert_allclose(result.theta, copy[6:], rtol=0, atol=0)
    assert (result.supplied_energy, result.dissipated_energy) == energies
    # one short step agrees with RK4 to the local error O(dt^3)
    assert_allclose(result.x, rk4_step(params, state[:6], u, 1e-4), rtol=1e-9, atol=1e-10)
