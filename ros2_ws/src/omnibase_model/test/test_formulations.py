"""Newton (4)-(8), Lagrange KKT (12), reduced Lagrange (13)-(15) and port-Hamiltonian (21)
must give the same acceleration, and the same rolling forces lambda = r F_r."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import (
    coriolis_matrix,
    input_matrix,
    input_matrix_rate,
    lagrange_kkt,
    mass_matrix,
    newton_dynamics,
    reduced_dynamics,
    rolling_forces,
    state_derivative,
)

CASES = 1000
RTOL = 1e-10


def close(actual: np.ndarray, desired: np.ndarray) -> None:
    """1e-10 relative to the size of the vector (components may be near zero)."""
    assert_allclose(actual, desired, rtol=RTOL, atol=RTOL * np.max(np.abs(desired)))


@pytest.mark.parametrize('layout', [False, True], ids=['paper-layout', 'any-layout'])
@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_all_formulations_agree(friction: bool, layout: bool, draw_cases) -> None:
    for params, q, qdot, tau, h_e in draw_cases(20240501 + friction + 2 * layout, CASES, friction, layout):
        newton = newton_dynamics(params, q, qdot, tau, h_e)
        kkt = lagrange_kkt(params, q, qdot, tau, h_e)
        reduced = reduced_dynamics(params, q, qdot, tau, h_e)
        M = np.diag(params.mass_matrix_diagonal)
        x = np.concatenate([q, M @ qdot])
        u = np.concatenate([h_e, tau])
        ph_qddot = state_derivative(params, x, u)[3:] / params.mass_matrix_diagonal
        close(kkt.qddot, newton.qddot)
        close(reduced.qddot, newton.qddot)
        close(ph_qddot, newton.qddot)
        # lambda = r F_r from three routes
        close(kkt.multipliers, params.wheel_radius * newton.traction_forces)
        forces = rolling_forces(params, x, u)
        close(forces.multipliers, kkt.multipliers)
        close(forces.traction_forces, newton.traction_forces)
        close(forces.chassis_wrench, newton.chassis_force)
        # the reduced form's M and C equal the Newton ones
        close(reduced.mass_matrix, mass_matrix(params, q[2]))
        close(reduced.coriolis_matrix, coriolis_matrix(params, qdot[2], q[2]))


@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_kkt_wheel_accelerations_keep_rolling(friction: bool, draw_cases) -> None:
    """The KKT wheel accelerations equal d/dt (G^T qdot) = G^T qddot + Gdot^T qdot (6)."""
    for params, q, qdot, tau, h_e in draw_cases(7 + friction, 100, friction):
        kkt = lagrange_kkt(params, q, qdot, tau, h_e)
        G = input_matrix(params, q[2])
        Gdot = input_matrix_rate(params, q[2], qdot[2])
        close(kkt.psiddot[3:], G.T @ kkt.qddot + Gdot.T @ qdot)


def test_chassis_force_balance(draw_cases) -> None:
    """Newton's F and h_e accelerate the bare chassis: M_b qddot = F + h_e (5)."""
    for params, q, qdot, tau, h_e in draw_cases(11, 100, True):
        result = newton_dynamics(params, q, qdot, tau, h_e)
        M_b = np.diag([params.base_mass, params.base_mass, params.base_inertia])
        close(M_b @ result.qddot, result.chassis_force + h_e)
