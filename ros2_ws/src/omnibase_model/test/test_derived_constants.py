"""The derived constants against the numpy reference, and their single use by the fast paths."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import (BaseParameters, BatchMidpointIntegrator, DerivedConstants, MidpointIntegrator,
                            StateReadout, chassis_to_world, coriolis_matrix, friction_matrix, mass_matrix,
                            momentum_from_twist)
from omnibase_model.integrators import _Constants

CASES = 50
RTOL = 1e-12


@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_values_equal_the_numpy_reference(friction: bool, draw_cases, geometric_wheel_rates) -> None:
    for params, q, qdot, _, _ in draw_cases(4100 + friction, CASES, friction, True):
        d = DerivedConstants.of(params)
        # E from the wheel geometry (the rates of unit twists), E^-1 its inverse
        E = geometric_wheel_rates(params, 0.0, np.eye(3)).T
        assert_allclose(np.array(d.wheel_rows), E, rtol=1e-12, atol=1e-12 * np.abs(E).max())
        assert_allclose(np.array(d.inverse_rows), np.linalg.inv(E), rtol=1e-12, atol=1e-12 * params.wheel_radius)
        assert_allclose(np.array(d.wheel_rows) @ np.array(d.inverse_rows), np.eye(3), atol=1e-12)
        # M from its definition G I_r G^T + M_b (7), C and b G G^T from G and Gdot
        M = mass_matrix(params, q[2])
        assert_allclose(np.diag(M), [d.m11, d.m11, d.m33], rtol=RTOL)
        assert_allclose(M - np.diag(np.diag(M)), 0.0, atol=RTOL * d.m11)
        assert_allclose([d.inv_m11, d.inv_m33, d.two_m11, d.half_inv_m33],
                        [1.0 / M[0, 0], 1.0 / M[2, 2], 2.0 * M[0, 0], 0.5 / M[2, 2]], rtol=RTOL)
        C = coriolis_matrix(params, qdot[2], q[2])
        assert_allclose(C, d.coriolis * qdot[2] * np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
                        rtol=RTOL, atol=RTOL * d.coriolis * abs(qdot[2]))
        B = friction_matrix(params, q[2])
        assert_allclose(np.diag(B), [d.damping_xy, d.damping_xy, d.damping_phi], rtol=RTOL, atol=1e-300)
        assert d.inv_r == 1.0 / params.wheel_radius
        assert (d.wheel_radius, d.base_radius, d.wheel_inertia, d.wheel_friction) == (
            params.wheel_radius, params.base_radius, params.wheel_inertia, params.wheel_friction)
        assert_allclose(momentum_from_twist(params, q[2], qdot), M @ chassis_to_world(q[2], qdot), rtol=RTOL)


def test_the_object_is_frozen() -> None:
    d = DerivedConstants.of(BaseParameters())
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.m11 = 1.0  # type: ignore[misc]


def test_integrators_and_readout_hold_the_object_values() -> None:
    params = BaseParameters(wheel_friction=0.01)
    d = DerivedConstants.of(params)
    single, batch = MidpointIntegrator(params, 1e-3), BatchMidpointIntegrator(params, 1e-3, np.zeros((20, 9)))
    readout = StateReadout(params)
    assert single.constants == batch.constants == readout.constants == d
    assert list(vars(readout)) == ['constants']  # no private copies
    shared = {'half_inv_m33', 'inv_m11', 'two_m11'}
    assert shared <= set(_Constants._fields)
    for step_constants in (single._c, batch._c):
        for name in shared:
            assert getattr(step_constants, name) == getattr(d, name), name
        wheel = [getattr(step_constants, f'e{i}{j}') for i in (1, 2, 3) for j in (1, 2, 3)]
        assert wheel == [entry for row in d.wheel_rows for entry in row]
    assert _Constants.build(d, 1e-3) == single._c
