"""Differential kinematics of the base, equations (1)-(3) of the paper.

Conventions: ``q = [x, y, phi]`` in the fixed frame (``odom``), ``eta`` the chassis
velocity in the chassis frame (``base_link``), ``Omega_r`` the wheel spin rates in the
joint order of E. Wheel i sits at the angle alpha_i = alpha_1 + (i - 1) 120 degrees from the
chassis x axis, at distance L, and drives along d_i = (-sin alpha_i, cos alpha_i) times its axis
sign s_i; row i of E is s_i (d_i / r, L / r). The paper's layout (alpha_1 = -30 degrees, every
s_i = +1: d_i = (1/2, sqrt3/2), (-1, 0), (1/2, -sqrt3/2), a positive spin pushes the chassis
counter-clockwise) is the default and gives the paper's E exactly. Any such layout keeps
E^T E = diag(3/2, 3/2, 3 L^2) / r^2, so M, C and the closed forms of the paper hold unchanged.
ros2_controllers' ``omni_wheel_drive_controller`` uses the opposite spin sign: its layout is
alpha_1 = its ``wheel_offset`` with every s_i = -1 (see the README).

Functions taking ``phi`` accept a scalar or an array of angles (matrices get a leading
axis); functions taking vectors accept shape ``(3,)`` or ``(N, 3)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .base_parameters import BaseParameters
from .trigonometry import sin_cos

__all__ = [
    'WheelMount',
    'chassis_to_wheel_rates',
    'chassis_to_world',
    'input_matrix',
    'input_matrix_rate',
    'rotation',
    'rotation_derivative',
    'inverse_wheel_rows',
    'wheel_matrix',
    'wheel_matrix_inverse',
    'wheel_mounts',
    'wheel_rows',
    'wheel_rates_to_chassis',
    'world_to_chassis',
    'world_to_wheel_rates',
]

SQRT3 = math.sqrt(3.0)

Array = NDArray[np.float64]
Triple = tuple[float, float, float]
Rows = tuple[Triple, Triple, Triple]

_HALF_SQRT3 = 0.5 * SQRT3
_THIRTY_DEGREES = math.pi / 6.0
_WHEEL_SPACING = 2.0 * math.pi / 3.0
_EXACT_DIRECTIONS = (  # (cos, sin) of k * 30 degrees, k = 0 .. 11
    (1.0, 0.0), (_HALF_SQRT3, 0.5), (0.5, _HALF_SQRT3), (0.0, 1.0), (-0.5, _HALF_SQRT3), (-_HALF_SQRT3, 0.5),
    (-1.0, 0.0), (-_HALF_SQRT3, -0.5), (-0.5, -_HALF_SQRT3), (0.0, -1.0), (0.5, -_HALF_SQRT3), (_HALF_SQRT3, -0.5))


class WheelMount(NamedTuple):
    """Where wheel i sits on the chassis and which way its joint turns it."""

    angle: float
    """alpha_i, from the chassis x axis (rad)."""
    cos: float
    sin: float
    axis_sign: int
    """s_i: +1 if a positive joint rate drives the chassis counter-clockwise."""


def _direction(angle: float) -> tuple[float, float]:
    """(cos, sin) of ``angle``; exact within 1e-9 rad of a multiple of 30 degrees."""
    steps = angle / _THIRTY_DEGREES
    k = round(steps)
    if abs(steps - k) < 1e-9:
        return _EXACT_DIRECTIONS[k % 12]
    s, c = sin_cos(angle)
    return c, s


def wheel_mounts(params: BaseParameters) -> tuple[WheelMount, WheelMount, WheelMount]:
    """The three wheels' angles alpha_i = alpha_1 + (i - 1) 120 degrees, with their cos, sin and axis sign."""
    mounts = []
    for i, sign in enumerate(params.wheel_axis_directions):
        angle = params.first_wheel_angle + i * _WHEEL_SPACING
        mounts.append(WheelMount(angle, *_direction(angle), sign))
    return mounts[0], mounts[1], mounts[2]


def wheel_rows(params: BaseParameters) -> Rows:
    """The rows of E (1) as floats: row i = s_i (-sin alpha_i / r, cos alpha_i / r, L / r)."""
    r, L = params.wheel_radius, params.base_radius
    rows = [(m.axis_sign * (-m.sin / r), m.axis_sign * (m.cos / r), m.axis_sign * (L / r))
            for m in wheel_mounts(params)]
    return rows[0], rows[1], rows[2]


def inverse_wheel_rows(params: BaseParameters) -> Rows:
    r"""The rows of E^-1 as floats: :math:`E^{-1} = (E^T E)^{-1} E^T` with the diagonal
    :math:`E^T E = \mathrm{diag}(3/2, 3/2, 3L^2)/r^2` of every 120-degree layout."""
    r, L = params.wheel_radius, params.base_radius
    rows = wheel_rows(params)
    scales = ((2.0 * (r * r)) / 3.0, (2.0 * (r * r)) / 3.0, (r * r) / (3.0 * (L * L)))
    inverse = [(rows[0][j] * k, rows[1][j] * k, rows[2][j] * k) for j, k in enumerate(scales)]
    return inverse[0], inverse[1], inverse[2]


def _planar_matrix(phi: ArrayLike, entries: tuple[Array, Array, Array, Array], corner: float) -> Array:
    """Stack of 3x3 matrices with the given upper-left 2x2 ``entries`` and ``corner`` at (2, 2)."""
    phi = np.asarray(phi, dtype=float)
    out = np.zeros(phi.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = entries
    out[..., 2, 2] = corner
    return out


def rotation(phi: ArrayLike) -> Array:
    r"""Rotation R(q) from the fixed frame to the chassis frame, eta = R qdot.

    .. math:: R(q) = \begin{bmatrix} c_\varphi & s_\varphi & 0 \\ -s_\varphi & c_\varphi & 0 \\
              0 & 0 & 1 \end{bmatrix}

    Parameters
    ----------
    phi : float or array_like
        Yaw angle (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    c, s = np.cos(phi), np.sin(phi)
    return _planar_matrix(phi, (c, s, -s, c), 1.0)  # (1)


def rotation_derivative(phi: ArrayLike) -> Array:
    r"""dR/dphi of (1), so that :math:`\dot R = \dot\varphi\, \partial R / \partial \varphi` (for Gdot in (6)); shape (..., 3, 3)."""
    c, s = np.cos(phi), np.sin(phi)
    return _planar_matrix(phi, (-s, c, -c, -s), 0.0)


def wheel_matrix(params: BaseParameters) -> Array:
    r"""Wheel matrix E, V_r = r E eta (1), Omega_r = E eta (:func:`wheel_rows`).

    .. math:: E = \begin{bmatrix} s_1 d_1^T / r & s_1 L / r \\ s_2 d_2^T / r & s_2 L / r \\
              s_3 d_3^T / r & s_3 L / r \end{bmatrix}, \quad \text{the paper's: }
              \begin{bmatrix} 1/2r & \sqrt3/2r & L/r \\ -1/r & 0 & L/r \\
              1/2r & -\sqrt3/2r & L/r \end{bmatrix}

    Returns
    -------
    ndarray, shape (3, 3), units 1/m in the first two columns and 1 in the third.
    """
    return np.array(wheel_rows(params))  # (1)


def wheel_matrix_inverse(params: BaseParameters) -> Array:
    r"""Closed-form inverse of E of (1), for forward kinematics (:func:`inverse_wheel_rows`).

    The drive directions of a 120-degree layout satisfy :math:`\sum_i d_i = 0` and
    :math:`\sum_i d_i d_i^T = \tfrac32 I_2`, so that :math:`E^T E` is diagonal and

    .. math:: E^{-1} = \mathrm{diag}\big(\tfrac{2r^2}{3}, \tfrac{2r^2}{3}, \tfrac{r^2}{3L^2}\big) E^T
              \quad (\det E = \pm 3\sqrt3 L / (2 r^3))
    """
    return np.array(inverse_wheel_rows(params))  # E^-1 of (1)


def input_matrix(params: BaseParameters, phi: ArrayLike) -> Array:
    r"""G(q) = R(q)^T E^T, mapping wheel efforts to fixed-frame chassis efforts (3), (4).

    .. math:: G(q) := R(q)^T E^T, \qquad \Omega_r = G(q)^T \dot q

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    return np.swapaxes(rotation(phi), -1, -2) @ wheel_matrix(params).T  # (3)


def input_matrix_rate(params: BaseParameters, phi: ArrayLike, phidot: ArrayLike) -> Array:
    r"""Time derivative of G(q), as it enters (6).

    .. math:: \dot G = \dot\varphi\, (\partial R/\partial\varphi)^T E^T

    Parameters
    ----------
    phi : float or array_like
        Yaw (rad).
    phidot : float or array_like
        Yaw rate (rad/s).
    """
    dR = np.swapaxes(rotation_derivative(phi), -1, -2)
    return np.asarray(phidot, dtype=float)[..., None, None] * (dR @ wheel_matrix(params).T)  # (6)


def chassis_to_wheel_rates(params: BaseParameters, eta: ArrayLike) -> Array:
    r"""Inverse kinematics from a chassis-frame twist: :math:`\Omega_r = E \eta` (rad/s).

    Parameters
    ----------
    eta : array_like, shape (3,) or (N, 3)
        [vx (m/s), vy (m/s), phidot (rad/s)] in ``base_link``.
    """
    return np.asarray(eta, dtype=float) @ wheel_matrix(params).T  # (1), (2)


def wheel_rates_to_chassis(params: BaseParameters, omega: ArrayLike) -> Array:
    r"""Forward kinematics, (1) and (2) inverted: :math:`\eta = E^{-1} \Omega_r`.

    Parameters
    ----------
    omega : array_like, shape (3,) or (N, 3)
        Wheel spin rates (rad/s).
    """
    return np.asarray(omega, dtype=float) @ wheel_matrix_inverse(params).T  # (1), (2)


def world_to_chassis(phi: ArrayLike, qdot: ArrayLike) -> Array:
    r"""Fixed-frame velocity to chassis twist: :math:`\eta = R(q) \dot q` ((1) with :math:`R R^T = I`).

    Parameters
    ----------
    phi : float or array_like, shape () or (N,)
    qdot : array_like, shape (3,) or (N, 3)
    """
    return np.einsum('...ij,...j->...i', rotation(phi), np.asarray(qdot, dtype=float))  # (1)


def chassis_to_world(phi: ArrayLike, eta: ArrayLike) -> Array:
    r"""Chassis twist to fixed-frame velocity: :math:`\dot q = R(q)^T \eta` (1)."""
    return np.einsum('...ji,...j->...i', rotation(phi), np.asarray(eta, dtype=float))  # (1)


def world_to_wheel_rates(params: BaseParameters, phi: ArrayLike, qdot: ArrayLike) -> Array:
    r"""Inverse kinematics from a fixed-frame velocity: :math:`\Omega_r = G(q)^T \dot q` (3)."""
    return chassis_to_wheel_rates(params, world_to_chassis(phi, qdot))  # (3)
