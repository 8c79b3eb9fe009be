"""The driver's watchdog: coasting or braking while no torque command is held, against closed forms.

Braking is short-circuit damping, -c Omega_r on each wheel, entered as the axle friction b is. With
zero torque and no wrench, (7) becomes M qddot + C qdot = -(b + c) G G^T qdot with
G G^T = diag(3 / (2 r^2), 3 / (2 r^2), 3 L^2 / r^2) (E^T E, R orthogonal) and M, C of (8), so

    w(t) = w0 exp(-t c_phi / M33),   c_phi = 3 (b + c) L^2 / r^2,   M33 = I_b + 3 J_r L^2 / r^2
    z(t) = z0 exp(-t c_xy / M11) exp(i (k / M11) (phi(t) - phi0)),   z = xdot + i ydot (fixed frame),
    phi(t) = phi0 + w0 (M33 / c_phi) (1 - exp(-t c_phi / M33)),
    c_xy = 3 (b + c) / (2 r^2),   M11 = m_b + 3 J_r / (2 r^2),   k = 3 J_r / (2 r^2)

(the planar rows: M11 zdot = (i k w - c_xy) z).  Every constant below is computed here from the
parameters, not taken from the model's code.
"""
from __future__ import annotations

import cmath
import math

import pytest

from omnibase_model import BaseParameters, MidpointIntegrator, StateReadout
from omnibase_sim.simulation import Simulation

B, C = 0.002, 0.05  # axle friction b and brake damping c (N m s/rad)
PARAMS = BaseParameters(wheel_friction=B)


def _constants(params: BaseParameters, damping: float) -> dict[str, float]:
    r, L, jr = params.wheel_radius, params.base_radius, params.wheel_inertia
    return dict(m11=params.base_mass + 3 * jr / (2 * r * r), m33=params.base_inertia + 3 * jr * L * L / (r * r),
                c_xy=3 * damping / (2 * r * r), c_phi=3 * damping * L * L / (r * r), k=3 * jr / (2 * r * r))


def _closed_form(twist: tuple[float, float, float], phi0: float, t: float) -> tuple[float, float, float, float]:
    """Chassis twist (vx, vy, w) and yaw at ``t`` of the braked base started at ``twist``, ``phi0``."""
    k = _constants(PARAMS, B + C)
    vx, vy, w0 = twist
    z0 = complex(vx, vy) * cmath.exp(1j * phi0)  # qdot = R^T eta (1)
    decay_phi = math.exp(-t * k['c_phi'] / k['m33'])
    phi = phi0 + w0 * k['m33'] / k['c_phi'] * (1.0 - decay_phi)
    z = z0 * math.exp(-t * k['c_xy'] / k['m11']) * cmath.exp(1j * (k['k'] / k['m11']) * (phi - phi0))
    eta = z * cmath.exp(-1j * phi)  # eta = R qdot (1)
    return eta.real, eta.imag, w0 * decay_phi, phi


@pytest.mark.parametrize('twist', [(0.4, -0.3, 0.0), (0.0, 0.0, 2.0), (0.4, -0.3, 1.5)],
                         ids=['translation', 'spin', 'both'])
def test_braked_velocity_follows_the_closed_form_of_the_damping(twist) -> None:
    # 20 kHz: the midpoint rule's relative error after n steps is about n (lambda dt)^3 / 12, here
    # at most 3e-7 over 2 s (lambda = c_phi / M33 = 8.7 /s, the fastest decay).
    rate, phi0 = 20_000, 0.4
    sim = Simulation(PARAMS, rate, pose=(0.1, -0.2, phi0), twist=twist, timeout_action='brake', brake_damping=C)
    assert sim.braking  # no command held from the start
    for tenth in range(1, 21):
        for _ in range(rate // 10):
            sim.step()
        t = tenth / 10
        snap = sim.snapshot()
        vx, vy, w, phi = _closed_form(twist, phi0, t)
        speed = math.hypot(vx, vy)
        if speed:
            assert math.hypot(snap.observed.twist[0] - vx, snap.observed.twist[1] - vy) <= 1e-6 * speed, t
            if twist[2] == 0.0:  # pure translation: each component decays on its own
                assert snap.observed.twist[0] == pytest.approx(vx, rel=1e-6)
                assert snap.observed.twist[1] == pytest.approx(vy, rel=1e-6)
        assert snap.observed.twist[2] == pytest.approx(w, rel=1e-6, abs=1e-300)
        assert snap.pose[2] == pytest.approx(phi, abs=1e-8)
        assert abs(snap.balance_residual) < 1e-9
        assert snap.supplied_energy == 0.0 and snap.torque == [0.0, 0.0, 0.0]
    assert snap.dissipated_energy > 0.99 * _kinetic(twist)  # nearly all of it went into the brake


def _kinetic(twist) -> float:
    k = _constants(PARAMS, B + C)
    vx, vy, w = twist
    return 0.5 * (k['m11'] * (vx * vx + vy * vy) + k['m33'] * w * w)


def _drive_until_the_watchdog_fires(sim: Simulation, torque: list[float]):
    """Latch ``torque`` and step until it expires; the snapshot of the state the watchdog acted at."""
    sim.command(torque)
    sim.latch()
    assert not sim.braking  # the command released the brake
    for _ in range(100_000):
        before = sim.snapshot()
        if sim.step():
            return before
    raise AssertionError('the watchdog never fired')


def test_stopping_distance_after_the_watchdog_fires_is_v0_m11_over_c_xy() -> None:
    # tau = (0.1, -0.1, 0): sum of the torques zero, so E^T tau has no yaw part: a straight line.
    sim = Simulation(PARAMS, 1000, command_timeout=0.5, timeout_action='brake', brake_damping=C)
    assert sim.braking
    fired = _drive_until_the_watchdog_fires(sim, [0.1, -0.1, 0.0])
    assert sim.braking  # the watchdog put it back on
    assert fired.time_ns == 501_000_000  # the step starting at age 0.501 s > command_timeout
    v0 = math.hypot(*fired.observed.twist[:2])
    assert v0 > 0.01 and abs(fired.observed.twist[2]) < 1e-15
    for _ in range(6000):  # 6 s: 26 time constants M11 / c_xy
        sim.step()
        snap = sim.snapshot()
        assert abs(snap.balance_residual) < 1e-9
    k = _constants(PARAMS, B + C)
    distance = math.hypot(snap.pose[0] - fired.pose[0], snap.pose[1] - fired.pose[1])
    assert distance == pytest.approx(v0 * k['m11'] / k['c_xy'], rel=0.01)
    assert math.hypot(*snap.observed.twist[:2]) < 1e-9 * v0
    # Energy: what the motors supplied went into H, the friction and the brake; at rest H is gone too.
    assert snap.dissipated_energy == pytest.approx(snap.supplied_energy, rel=1e-9)


def test_coast_keeps_the_velocity_without_friction() -> None:
    params = BaseParameters()  # b = 0
    sim = Simulation(params, 1000, command_timeout=0.2, timeout_action='coast')
    fired = _drive_until_the_watchdog_fires(sim, [0.1, -0.1, 0.0])
    assert not sim.braking
    for _ in range(2000):
        sim.step()
    snap = sim.snapshot()
    assert snap.observed.twist[0] == pytest.approx(fired.observed.twist[0], rel=1e-12)
    assert snap.observed.twist[1] == pytest.approx(fired.observed.twist[1], rel=1e-12)
    assert snap.dissipated_energy == 0.0 and abs(snap.balance_residual) < 1e-12


def test_braking_steps_are_the_models_with_friction_b_plus_c_and_a_command_releases_the_brake() -> None:
    """Bit for bit: the braked steps are the model's integrator with friction b + c, the released ones with b."""
    rate = 1000
    sim = Simulation(PARAMS, rate, pose=(0.0, 0.0, 0.3), twist=(0.2, 0.1, 0.5), timeout_action='brake',
                     brake_damping=C)
    braked = MidpointIntegrator(BaseParameters(wheel_friction=B + C), 1.0 / rate)
    driven = MidpointIntegrator(PARAMS, 1.0 / rate)
    state = list(sim.state)
    for _ in range(50):
        sim.step()
        braked.step(state, [0.0] * 6)
    assert sim.state == state
    observed = StateReadout(BaseParameters(wheel_friction=B + C)).observe(state, [0.0] * 6)
    assert sim.snapshot().observed == observed  # the readout of the braked model: lambda, the dissipation
    sim.command([0.05, 0.02, -0.01])
    sim.latch()
    assert not sim.braking
    torque = [0.0, 0.0, 0.0, 0.05, 0.02, -0.01]
    for _ in range(50):
        sim.step()
        driven.step(state, torque)
    assert sim.state == state
    assert sim.snapshot().observed == StateReadout(PARAMS).observe(state, torque)


def test_reset_and_refused_steps_brake_and_the_action_and_damping_change_at_run_time() -> None:
    sim = Simulation(PARAMS, 1000, command_timeout=10.0, timeout_action='brake', brake_damping=C)
    sim.command([0.1, 0.1, 0.1])
    sim.latch()
    assert not sim.braking
    sim.reset((0.0, 0.0, 0.0), (0.3, 0.0, 0.0))
    assert sim.braking  # a reset drops the held command
    sim.timeout_action = 'coast'
    assert not sim.braking and sim.timeout_action == 'coast'
    sim.timeout_action = 'brake'
    sim.brake_damping = 0.2
    state = list(sim.state)
    sim.step()
    MidpointIntegrator(BaseParameters(wheel_friction=B + 0.2), 1e-3).step(state, [0.0] * 6)
    assert sim.state == state
    with pytest.raises(ValueError, match='timeout_action'):
        sim.timeout_action = 'hold'
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='brake_damping'):
            sim.brake_damping = bad
    assert sim.brake_damping == 0.2


def test_a_held_command_is_not_braked_while_it_is_held() -> None:
    sim = Simulation(PARAMS, 1000, command_timeout=10.0, timeout_action='brake', brake_damping=C,
                     twist=(0.3, 0.0, 0.0))
    sim.command([0.0, 0.0, 0.0])  # a zero torque command is a command: the motors hold zero torque, no brake
    sim.latch()
    sim.timeout_action = 'brake'
    assert not sim.braking
