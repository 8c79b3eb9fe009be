"""Shared random draws and independent references for the model tests.

Draws are seeded; no numbers are copied from the code. The references are written from the
geometry of the base (Fig. 1 of the paper), not from the package's E or M.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest

from omnibase_model import BaseParameters


def wheel_angles(params: BaseParameters) -> np.ndarray:
    """alpha_i = alpha_1 + (i - 1) 120 degrees from the chassis x axis (the paper: -30, 90, 210); wheel i
    drives along the counter-clockwise tangent times its axis sign."""
    return params.first_wheel_angle + np.radians([0.0, 120.0, 240.0])


def random_parameters(rng: np.random.Generator, friction: bool, layout: bool = False) -> BaseParameters:
    """A plausible small-to-large base, drawn log-uniformly; ``layout``: any angle of wheel 1 and axis signs."""

    def draw(lo: float, hi: float) -> float:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))

    return BaseParameters(
        wheel_radius=draw(0.02, 0.12),
        base_radius=draw(0.08, 0.5),
        base_mass=draw(1.0, 80.0),
        base_inertia=draw(0.01, 5.0),
        wheel_inertia=draw(1e-5, 1e-2),
        wheel_friction=draw(1e-3, 0.2) if friction else 0.0,
        **({'first_wheel_angle': float(rng.uniform(-np.pi, np.pi)),
            'wheel_axis_directions': tuple(int(s) for s in rng.choice([-1, 1], 3))} if layout else {}),
    )


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """q, qdot, tau, h_e with angles over several turns and spins of several rad/s."""
    q = np.array([*rng.normal(0.0, 3.0, 2), rng.uniform(-20.0, 20.0)])
    qdot = np.array([*rng.normal(0.0, 1.5, 2), rng.normal(0.0, 4.0)])
    return q, qdot, rng.normal(0.0, 2.0, 3), rng.normal(0.0, 10.0, 3)


@pytest.fixture
def draw_parameters() -> Callable[..., BaseParameters]:
    """The function :func:`random_parameters` (test modules are imported by path)."""
    return random_parameters


@pytest.fixture
def draw_case() -> Callable[..., tuple[np.ndarray, ...]]:
    """The function :func:`random_case`."""
    return random_case


def random_cases(seed: int, count: int, friction: bool,
                 layout: bool = False) -> Iterator[tuple[BaseParameters, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """``count`` draws of (params, q, qdot, tau, h_e) from a generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        params = random_parameters(rng, friction, layout)
        yield (params, *random_case(rng))


@pytest.fixture
def draw_cases() -> Callable[..., Iterator[tuple]]:
    """The function :func:`random_cases`."""
    return random_cases


def wheel_rates_from_geometry(params: BaseParameters, phi: np.ndarray | float, qdot: np.ndarray) -> np.ndarray:
    """Omega_i = s_i (d_i . v + L phidot) / r from the geometry, not from E: (1)-(3) by another route.

    v is the chassis velocity in the chassis frame (the fixed-frame [xdot, ydot] turned by -phi),
    d_i = (-sin alpha_i, cos alpha_i) the rolling direction of wheel i, s_i its axis sign. ``qdot`` has shape
    (3,) or (N, 3) (then ``phi`` has shape (N,)); the result has the same shape.
    """
    qdot = np.asarray(qdot, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    vx = c * qdot[..., 0] + s * qdot[..., 1]
    vy = -s * qdot[..., 0] + c * qdot[..., 1]
    rates = [sign * (-np.sin(a) * vx + np.cos(a) * vy + params.base_radius * qdot[..., 2]) / params.wheel_radius
             for a, sign in zip(wheel_angles(params), params.wheel_axis_directions)]
    return np.stack(rates, axis=-1)


def mass_diagonal_closed_form(params: BaseParameters) -> np.ndarray:
    """diag M = (m_b + 3 J_r / (2 r^2), same, I_b + 3 J_r L^2 / r^2): the kinetic energy of the
    chassis plus three wheels spinning at the rates of :func:`wheel_rates_from_geometry`."""
    r, L, J = params.wheel_radius, params.base_radius, params.wheel_inertia
    planar = params.base_mass + 1.5 * J / r**2
    return np.array([planar, planar, params.base_inertia + 3.0 * J * L**2 / r**2])


@pytest.fixture
def geometric_wheel_rates() -> Callable[..., np.ndarray]:
    """The function :func:`wheel_rates_from_geometry`."""
    return wheel_rates_from_geometry


@pytest.fixture
def closed_form_mass() -> Callable[[BaseParameters], np.ndarray]:
    """The function :func:`mass_diagonal_closed_form`."""
    return mass_diagonal_closed_form
