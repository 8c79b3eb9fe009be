"""Kinematics (1)-(3): R, E, G and the rate maps, checked against independent constructions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import (
    BaseParameters,
    chassis_to_wheel_rates,
    chassis_to_world,
    input_matrix,
    input_matrix_rate,
    newton_dynamics,
    rotation,
    wheel_matrix,
    wheel_matrix_inverse,
    wheel_rates_to_chassis,
    world_to_chassis,
    world_to_wheel_rates,
)
from omnibase_model.kinematics import wheel_mounts


def test_rotation_is_orthonormal() -> None:
    phi = np.random.default_rng(1).uniform(-50.0, 50.0, 200)
    R = rotation(phi)
    assert R.shape == (200, 3, 3)
    assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-15)
    assert_allclose(np.linalg.det(R), 1.0, rtol=1e-14)


def test_wheel_matrix_from_geometry(draw_parameters, geometric_wheel_rates) -> None:
    """Rim speed of wheel i = (d_i . v + L phidot) with d_i the tangent at alpha_i; Omega = V / r.

    Column j of E is the wheel-rate response to the unit chassis twist e_j (at phi = 0).
    """
    rng = np.random.default_rng(2)
    for _ in range(40):
        params = draw_parameters(rng, False, layout=True)
        rows = geometric_wheel_rates(params, 0.0, np.eye(3)).T
        assert_allclose(wheel_matrix(params), rows, atol=1e-12 / params.wheel_radius)


def test_det_and_inverse(draw_parameters) -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        params = draw_parameters(rng, False, layout=True)
        r, L = params.wheel_radius, params.base_radius
        E = wheel_matrix(params)
        sign = np.prod(params.wheel_axis_directions)
        assert_allclose(np.linalg.det(E), sign * 3.0 * math.sqrt(3.0) * L / (2.0 * r**3), rtol=1e-12)
        assert_allclose(E.T @ E, np.diag([1.5 / r**2, 1.5 / r**2, 3.0 * L**2 / r**2]), rtol=1e-12,
                        atol=1e-12 / r**2)  # every 120-degree layout: M and C do not change
        assert_allclose(wheel_matrix_inverse(params), np.linalg.inv(E), rtol=1e-12, atol=1e-14)
        eta = rng.normal(size=(10, 3))
        assert_allclose(wheel_rates_to_chassis(params, chassis_to_wheel_rates(params, eta)), eta, rtol=1e-12, atol=1e-12)
        omega = rng.normal(size=3) * 20.0
        assert_allclose(chassis_to_wheel_rates(params, wheel_rates_to_chassis(params, omega)), omega, rtol=1e-12, atol=1e-12)


def test_frame_maps_are_inverse_and_match_g(draw_parameters, geometric_wheel_rates) -> None:
    rng = np.random.default_rng(4)
    params = draw_parameters(rng, False, layout=True)
    phi = rng.uniform(-10.0, 10.0, 30)
    qdot = rng.normal(size=(30, 3))
    assert_allclose(chassis_to_world(phi, world_to_chassis(phi, qdot)), qdot, atol=1e-13)
    # eta = R(q) qdot written out: the fixed-frame velocity seen from axes turned by phi
    c, s = np.cos(phi), np.sin(phi)
    eta = np.stack([c * qdot[:, 0] + s * qdot[:, 1], -s * qdot[:, 0] + c * qdot[:, 1], qdot[:, 2]], axis=-1)
    assert_allclose(world_to_chassis(phi, qdot), eta, rtol=1e-12, atol=1e-14)
    G = input_matrix(params, phi)
    assert_allclose(world_to_wheel_rates(params, phi, qdot), np.einsum('nji,nj->ni', G, qdot), rtol=1e-12, atol=1e-12)
    # Omega = G^T qdot = E eta, both against the wheel rates of the geometry:
    # no pose needed for a chassis-frame command
    omega = geometric_wheel_rates(params, phi, qdot)
    scale = 1e-12 * np.abs(omega).max()
    assert_allclose(chassis_to_wheel_rates(params, eta), omega, rtol=1e-12, atol=scale)
    assert_allclose(world_to_wheel_rates(params, phi, qdot), omega, rtol=1e-12, atol=scale)
    assert_allclose(np.einsum('nji,nj->ni', G, qdot), omega, rtol=1e-12, atol=scale)


def test_input_matrix_rate_is_the_derivative(draw_parameters) -> None:
    """Gdot against a central difference of G along phi(t) = phi + phidot t."""
    rng = np.random.default_rng(5)
    params = draw_parameters(rng, False)
    for _ in range(20):
        phi, phidot, h = rng.uniform(-7, 7), rng.normal(0, 3), 1e-6
        numeric = (input_matrix(params, phi + phidot * h) - input_matrix(params, phi - phidot * h)) / (2 * h)
        assert_allclose(input_matrix_rate(params, phi, phidot), numeric, rtol=1e-7, atol=1e-7 * np.abs(numeric).max())


@pytest.mark.parametrize('friction', [False, True], ids=['frictionless', 'friction'])
def test_power_through_the_wheels(friction: bool, draw_cases, geometric_wheel_rates) -> None:
    """F^T qdot = F_r^T V_r with V_r = r E eta (the MTF of (4) conserves power).

    Also from independent sides: F from the chassis balance (5), F = M_b qddot - h_e, and
    V_r = r Omega_r (2) with the wheel rates of the geometry.
    """
    for params, q, qdot, tau, h_e in draw_cases(6 + friction, 200, friction):
        result = newton_dynamics(params, q, qdot, tau, h_e)
        V_r = params.wheel_radius * chassis_to_wheel_rates(params, world_to_chassis(q[2], qdot))
        chassis_power = result.chassis_force @ qdot
        assert_allclose(chassis_power, result.traction_forces @ V_r, rtol=1e-10, atol=1e-12 * np.abs(result.traction_forces * V_r).sum())
        M_b = np.diag([params.base_mass, params.base_mass, params.base_inertia])
        F = M_b @ result.qddot - h_e
        V_geometric = params.wheel_radius * geometric_wheel_rates(params, q[2], qdot)
        power = result.traction_forces @ V_geometric
        scale = np.abs(result.traction_forces * V_geometric).sum() + np.abs(F * qdot).sum()
        assert_allclose(F @ qdot, power, rtol=1e-10, atol=1e-12 * scale)


def test_the_paper_layout_gives_the_printed_matrix_exactly() -> None:
    """The default layout is the paper's: wheels at -30, 90, 210 degrees, E of (1) as printed, to the bit."""
    rng = np.random.default_rng(8)
    for _ in range(20):
        r, L = float(rng.uniform(0.02, 0.12)), float(rng.uniform(0.08, 0.5))
        params = BaseParameters(wheel_radius=r, base_radius=L)
        printed = np.array([[1 / (2 * r), math.sqrt(3) / (2 * r), L / r], [-1 / r, 0.0, L / r],
                            [1 / (2 * r), -math.sqrt(3) / (2 * r), L / r]])
        assert np.array_equal(wheel_matrix(params), printed)
        assert_allclose([m.angle for m in wheel_mounts(params)], np.radians([-30.0, 90.0, 210.0]), rtol=1e-15)


def test_default_parameters_are_a_small_base() -> None:
    p = BaseParameters()
    assert 0.02 < p.wheel_radius < p.base_radius < 0.5
    assert p.wheel_friction == 0.0


def _omni_wheel_drive_rates(twist: np.ndarray, wheel_offset: float, robot_radius: float,
                            wheel_radius: float) -> np.ndarray:
    """ros2_controllers' omni_wheel_drive_controller, as documented (doc/mobile_robot_kinematics.rst) and
    implemented (compute_and_set_wheel_velocities): wheel i (0-based) at wheel_offset + i 2 pi / n,
    omega_i = (sin(theta_i) v_x - cos(theta_i) v_y - R omega_z) / r."""
    vx, vy, wz = twist
    angles = wheel_offset + 2.0 * np.pi * np.arange(3) / 3
    return (np.sin(angles) * vx - np.cos(angles) * vy - robot_radius * wz) / wheel_radius


def test_omni_wheel_drive_controller_parameters_give_the_same_wheel_rates() -> None:
    """Its wheel_offset, robot_radius and wheel_radius are first_wheel_angle, base_radius and wheel_radius with
    every wheel_axis_direction -1 (its positive wheel rate turns the base clockwise): the README's mapping."""
    rng = np.random.default_rng(9)
    for _ in range(200):
        offset, R, r = float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(0.05, 0.5)), float(rng.uniform(0.02, 0.1))
        params = BaseParameters(wheel_radius=r, base_radius=R, first_wheel_angle=offset,
                                wheel_axis_directions=(-1, -1, -1))
        twist = rng.normal(size=3)
        assert_allclose(chassis_to_wheel_rates(params, twist), _omni_wheel_drive_rates(twist, offset, R, r),
                        rtol=1e-12, atol=1e-12)
    paper = BaseParameters()  # the paper's layout is not theirs with any offset: the spin has the other sign
    assert chassis_to_wheel_rates(paper, [0.0, 0.0, 1.0])[0] > 0 > _omni_wheel_drive_rates(
        np.array([0.0, 0.0, 1.0]), paper.first_wheel_angle, paper.base_radius, paper.wheel_radius)[0]
