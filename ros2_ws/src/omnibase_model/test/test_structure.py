"""Structural properties of M, C, J(x), R(x), the erratum of the printed M33, the package exports."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import (
    chassis_to_wheel_rates,
    coriolis_matrix,
    dissipated_power,
    dissipation_matrix,
    hamiltonian,
    input_matrix,
    input_matrix_ph,
    interconnection_matrix,
    mass_matrix,
    output,
    state_derivative,
    supplied_power,
)


def test_erratum(draw_parameters) -> None:
    """M33 from M_b + G I_r G^T (7) is I_b + 3 J_r L^2 / r^2, not the printed I_b + 3 J_r L^2 / (2 r^2) of (8)."""
    rng = np.random.default_rng(10)
    for _ in range(50):
        p = draw_parameters(rng, False)
        r, L, J = p.wheel_radius, p.base_radius, p.wheel_inertia
        m33 = mass_matrix(p, rng.uniform(-7, 7))[2, 2]
        printed = p.base_inertia + 3 * J * L**2 / (2 * r**2)
        assert_allclose(m33, p.base_inertia + 3 * J * L**2 / r**2, rtol=1e-13)
        assert_allclose(m33 - printed, 3 * J * L**2 / (2 * r**2), rtol=1e-10)
        assert abs(m33 - printed) > 1e-6 * m33
        # pure rotation: each wheel spins at L phidot / r, so the wheels store 3 J (L phidot / r)^2 / 2
        phidot = rng.normal(0, 5)
        omega = chassis_to_wheel_rates(p, [0.0, 0.0, phidot])
        assert_allclose(omega, np.full(3, L * phidot / r), rtol=1e-13)
        kinetic = 0.5 * p.base_inertia * phidot**2 + 0.5 * J * omega @ omega
        assert_allclose(kinetic, 0.5 * m33 * phidot**2, rtol=1e-12)


def test_mass_matrix_constant_and_positive_definite(draw_parameters) -> None:
    """M (7) does not depend on phi (Remark 2), is symmetric positive definite, G G^T is diagonal."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        p = draw_parameters(rng, True)
        reference = mass_matrix(p, 0.0)
        for phi in rng.uniform(-30, 30, 5):
            assert_allclose(mass_matrix(p, phi), reference, rtol=1e-12, atol=1e-12 * reference.max())
        assert_allclose(reference, reference.T, atol=0)
        assert np.all(np.linalg.eigvalsh(reference) > 0)
        assert_allclose(np.diag(reference), p.mass_matrix_diagonal, rtol=1e-12)
        G = input_matrix(p, rng.uniform(-9, 9))
        r, L = p.wheel_radius, p.base_radius
        assert_allclose(G @ G.T, np.diag([1.5 / r**2, 1.5 / r**2, 3 * L**2 / r**2]), rtol=1e-12, atol=1e-10 / r**2)


def test_coriolis_skew_and_closed_form(draw_parameters) -> None:
    """C = G I_r Gdot^T (7) is skew and equals the closed form of (8)."""
    rng = np.random.default_rng(12)
    for _ in range(50):
        p = draw_parameters(rng, False)
        phidot, phi = rng.normal(0, 5), rng.uniform(-9, 9)
        C = coriolis_matrix(p, phidot, phi)
        assert_allclose(C, -C.T, atol=1e-12 * np.abs(C).max())
        k = 3 * p.wheel_inertia / (2 * p.wheel_radius**2)
        assert_allclose(C, k * phidot * np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 0]]), rtol=1e-12, atol=1e-12 * abs(k * phidot))


@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_port_hamiltonian_structure(friction: bool, draw_cases, geometric_wheel_rates, closed_form_mass) -> None:
    """(21): J skew, R symmetric PSD (zero without friction), y = [qdot; Omega], dH/dt = u^T y - d (Sec. III-D).

    The momentum, the wheel rates, the energy and G come from the geometry and the closed-form
    M, not from the package's kinematics.
    """
    for p, q, qdot, tau, h_e in draw_cases(13 + friction, 100, friction):
        M = np.diag(closed_form_mass(p))
        x = np.concatenate([q, M @ qdot])
        u = np.concatenate([h_e, tau])
        J, R = interconnection_matrix(p, x), dissipation_matrix(p, x)
        assert_allclose(J, -J.T, atol=1e-12 * np.abs(J).max())
        assert_allclose(R, R.T, atol=0)
        eigen = np.linalg.eigvalsh(R)
        assert eigen.min() >= -1e-12 * max(eigen.max(), 1.0)
        assert (np.abs(R).max() == 0.0) == (not friction)
        omega = geometric_wheel_rates(p, q[2], qdot)
        assert_allclose(output(p, x), np.concatenate([qdot, omega]), rtol=1e-10, atol=1e-12 * np.abs(omega).max())
        assert_allclose(dissipated_power(p, x), p.wheel_friction * omega @ omega, rtol=1e-10, atol=1e-300)
        # dH/dt along the flow, by the chain rule on H = 1/2 p^T M^-1 p
        xdot = state_derivative(p, x, u)
        dH = xdot[3:] @ np.linalg.solve(M, x[3:])
        power = supplied_power(p, x, u) - dissipated_power(p, x)
        assert_allclose(dH, power, rtol=1e-9, atol=1e-11 * (abs(supplied_power(p, x, u)) + 1))
        assert_allclose(hamiltonian(p, x), 0.5 * qdot @ M @ qdot, rtol=1e-12)
        # H is the kinetic energy of the chassis and of the three spinning wheels
        kinetic = 0.5 * (p.base_mass * qdot[:2] @ qdot[:2] + p.base_inertia * qdot[2] ** 2 + p.wheel_inertia * omega @ omega)
        assert_allclose(hamiltonian(p, x), kinetic, rtol=1e-12)
        g = input_matrix_ph(p, x)
        G_geometric = geometric_wheel_rates(p, q[2], np.eye(3))  # row j: Omega for qdot = e_j, i.e. G
        assert_allclose(g[3:, 3:], G_geometric, rtol=1e-12, atol=1e-12 * np.abs(G_geometric).max())
        assert_allclose(g[3:, :3], np.eye(3), atol=0)
        assert np.all(g[:3] == 0)


MODULES = ['base_parameters', 'bond_graph', 'derived_constants', 'exceptions', 'integrators', 'kinematics', 'lagrange',
           'newton', 'observables', 'pid', 'port_hamiltonian', 'trigonometry', 'validation']


@pytest.mark.parametrize('module_name', MODULES)
def test_package_exports_every_public_name(module_name: str) -> None:
    """``omnibase_model`` re-exports each module's ``__all__``, and its docstring names the file."""
    package = importlib.import_module('omnibase_model')
    module = importlib.import_module(f'omnibase_model.{module_name}')
    assert module.__all__, module_name
    for name in module.__all__:
        assert name in package.__all__, name
        assert getattr(package, name) is getattr(module, name), name
    assert module_name in package.__doc__


def test_package_all_is_exactly_the_modules_names() -> None:
    package = importlib.import_module('omnibase_model')
    names = [name for m in MODULES for name in importlib.import_module(f'omnibase_model.{m}').__all__]
    assert sorted(package.__all__) == sorted(names)
    assert len(set(package.__all__)) == len(package.__all__)
