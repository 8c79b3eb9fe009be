"""Gain design: mode inertias and poles against the model's closed loop, and the default gains."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS, pid_gains
from omnibase_control.gain_design import (loop_summary, mode_inertias, mode_response, sampled_loop_matrix,
                                          sampled_spectral_radius)
from omnibase_model import BaseParameters, wheel_matrix
from omnibase_model.newton import mass_matrix
from omnibase_model.pid import PidGains, WheelVelocityPid, closed_loop_derivative

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'controller.yaml'
DEFAULTS = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
BASES = {
    'default': BaseParameters(),
    'friction': BaseParameters(wheel_friction=0.003),
    'big-wheels': BaseParameters(wheel_radius=0.07, base_radius=0.25, base_mass=25.0, base_inertia=1.2, wheel_inertia=2e-3),
}


@pytest.mark.parametrize('name', list(BASES), ids=list(BASES))
def test_mode_inertias_are_the_eigenvalues_of_the_wheel_space_inertia(name) -> None:
    params = BASES[name]
    E = wheel_matrix(params)
    wheel_inertia = np.linalg.inv(E @ np.linalg.inv(mass_matrix(params)) @ E.T)
    translation, rotation = mode_inertias(params)
    assert_allclose(sorted(np.linalg.eigvalsh(wheel_inertia)), sorted([translation, translation, rotation]), rtol=1e-12)


@pytest.mark.parametrize('name', list(BASES), ids=list(BASES))
def test_mode_poles_are_the_eigenvalues_of_the_models_closed_loop(name) -> None:
    params = BASES[name]
    gains = PidGains(kp=0.7, ki=8.75, kd=0.002)
    # Jacobian of the model's continuous closed loop at rest (linear there), by central differences
    h = 1e-6
    jacobian = np.column_stack([
        (closed_loop_derivative(params, gains, h * e) - closed_loop_derivative(params, gains, -h * e)) / (2 * h)
        for e in np.eye(9)])
    eigenvalues = np.linalg.eigvals(jacobian)
    order = lambda z: (round(z.real, 4), round(z.imag, 4))  # noqa: E731
    moving = sorted((z for z in eigenvalues if abs(z) > 1e-6), key=order)
    expected = []
    for inertia, count in zip(mode_inertias(params), (2, 1)):
        expected += list(mode_response(inertia, 0.7, 8.75, 0.002, params.wheel_friction).poles) * count
    assert_allclose(moving, sorted(expected, key=order), rtol=1e-5)
    assert sum(abs(z) <= 1e-6 for z in eigenvalues) == 3  # the posture integrators


def test_default_gains_are_well_damped_for_the_default_base() -> None:
    params, gains = BaseParameters(), pid_gains(DEFAULTS)
    dt = 1.0 / DEFAULTS['control_rate']
    for inertia in mode_inertias(params):
        mode = mode_response(inertia, gains.kp[0], gains.ki[0], gains.kd[0])
        assert mode.damping_ratio >= 0.95  # no oscillatory mode
        assert all(p.real < -10.0 for p in mode.poles)  # faster than 0.1 s
        assert sampled_spectral_radius(inertia, gains.kp[0], gains.ki[0], gains.kd[0], dt,
                                       DEFAULTS['derivative_time_constant']) < 0.95
    text, stable = loop_summary(params, gains, dt, DEFAULTS['derivative_time_constant'])
    assert stable and 'zeta 1.00' in text and 'zeta 1.32' in text


def test_config_file_mirrors_the_parameter_table() -> None:
    values = yaml.safe_load(CONFIG.read_text())['/**/controller']['ros__parameters']
    assert values.keys() == DEFAULTS.keys()
    for name, value in values.items():
        assert value == (pytest.approx(DEFAULTS[name]) if isinstance(value, (float, list)) else DEFAULTS[name]), name


def test_sampled_loop_matrix_reproduces_the_pid_on_a_lone_inertia() -> None:
    """The 4x4 map against WheelVelocityPid driving J dOmega/dt = tau with the torque held."""
    inertia, dt, tf = 0.012, 0.005, 0.005
    pid = WheelVelocityPid(PidGains(0.7, 8.75, 0.002), derivative_time_constant=tf)
    omega, by_pid = 2.0, []
    for _ in range(60):
        by_pid.append(omega)
        omega += dt / inertia * pid.update(np.full(3, omega), np.zeros(3), dt).torque[0]
    matrix = sampled_loop_matrix(inertia, 0.7, 8.75, 0.002, dt, tf)
    x, by_matrix = np.array([2.0, 0.0, 0.0, 2.0]), []  # Omega_-1 = Omega_0: the PID's first d = 0
    for _ in range(60):
        by_matrix.append(x[0])
        x = matrix @ x
    assert_allclose(by_matrix, by_pid, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('rate, stable', [(50, False), (100, True)], ids=['50Hz', '100Hz'])
def test_spectral_radius_predicts_the_models_sampled_loop(offline, plant, rate, stable) -> None:
    from omnibase_control.wheel_controller import WheelController
    params = BaseParameters()
    radius = max(sampled_spectral_radius(j, 0.7, 8.75, 0.002, 1.0 / rate, 0.005) for j in mode_inertias(params))
    assert (radius < 1.0) == stable
    controller = WheelController(params, PidGains(0.7, 8.75, 0.002), derivative_time_constant=0.005)
    loop = offline(controller, params, plant[0](params, eta=(0.05, 0.0, 0.2)), control_rate=rate)
    v = [s.step.lyapunov for s in loop.run(2.0)]
    assert (v[-1] < 1e-6 * v[0]) == stable and (v[-1] > v[0]) != stable


@pytest.mark.parametrize('friction', [0.0, 0.004], ids=['no-friction', 'friction'])
def test_coupled_wheel_loop_equals_the_modes_for_equal_gains(friction) -> None:
    """The 12x12 loop of the three wheels has the spectral radius of the worse mode (another route)."""
    from omnibase_control.gain_design import wheel_loop_matrix
    params = BaseParameters(wheel_friction=friction)
    gains = PidGains((0.7,) * 3, (8.75,) * 3, (0.002,) * 3)
    coupled = np.max(np.abs(np.linalg.eigvals(wheel_loop_matrix(params, gains, 0.005, 0.005))))
    modes = [sampled_spectral_radius(j, 0.7, 8.75, 0.002, 0.005, 0.005, friction) for j in mode_inertias(params)]
    assert coupled == pytest.approx(max(modes), rel=1e-9)


def test_gain_problem_names_unstable_and_unanalysable_gains(monkeypatch) -> None:
    from omnibase_control import gain_design
    from omnibase_control.gain_design import gain_problem
    params = BaseParameters()
    assert gain_problem(params, PidGains((0.7,) * 3, (8.75,) * 3, (0.002,) * 3), 0.005, 0.005) is None
    assert 'unstable at 50 Hz' in gain_problem(params, PidGains((0.7,) * 3, (8.75,) * 3, (0.002,) * 3), 0.02, 0.005)
    assert 'unstable at 200 Hz' in gain_problem(params, PidGains((0.7, 0.7, 500.0), (8.75,) * 3, (0.002,) * 3),
                                                0.005, 0.005)
    # Gains within MAX_GAINS keep the loop matrix finite; a matrix that is not is still named, not raised.
    monkeypatch.setattr(gain_design, 'wheel_loop_matrix', lambda *args: np.full((9, 9), np.nan))
    assert 'analysis fails' in gain_problem(params, PidGains((0.7,) * 3, (8.75,) * 3, (0.002,) * 3), 0.005, 0.005)
