"""The scalar fast path of :mod:`omnibase_model.observables` against the matrix formulations."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import lagrange_kkt, newton_dynamics
from omnibase_model import StateReadout
from omnibase_model.port_hamiltonian import dissipated_power, hamiltonian, output, supplied_power

CASES = 300
RTOL = 1e-10


def close(actual, desired) -> None:
    desired = np.atleast_1d(np.asarray(desired, dtype=float))
    assert_allclose(np.atleast_1d(actual), desired, rtol=RTOL, atol=RTOL * max(np.max(np.abs(desired)), 1e-300))


@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_observation_equals_the_matrix_formulations(friction: bool, draw_cases, geometric_wheel_rates) -> None:
    for params, q, qdot, tau, h_e in draw_cases(7300 + friction, CASES, friction):
        x = np.concatenate([q, np.asarray(params.mass_matrix_diagonal) * qdot])
        u = np.concatenate([h_e, tau])
        seen = StateReadout(params).observe([*x.tolist(), 0.1, 0.2, 0.3], u.tolist())
        c, s = np.cos(q[2]), np.sin(q[2])
        close(seen.twist, [c * qdot[0] + s * qdot[1], -s * qdot[0] + c * qdot[1], qdot[2]])  # turned by -phi
        close(seen.wheel_rates, geometric_wheel_rates(params, q[2], qdot))  # from the wheel geometry
        close(seen.wheel_rates, output(params, x)[3:])
        close(seen.hamiltonian, hamiltonian(params, x))
        close(seen.supplied_power, supplied_power(params, x, u))
        close(seen.dissipated_power, dissipated_power(params, x))
        kkt = lagrange_kkt(params, q, qdot, tau, h_e)  # the multipliers of (10)-(12)
        newton = newton_dynamics(params, q, qdot, tau, h_e)
        close(seen.multipliers, kkt.multipliers)
        close(seen.traction_forces, newton.traction_forces)
        close(seen.chassis_wrench, newton.chassis_force)

