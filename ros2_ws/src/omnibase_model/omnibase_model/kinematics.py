"""Differential kinematics of the base, equations (1)-(3) of the paper.

Conventions: ``q = [x, y, phi]`` in the fixed frame (``odom``), ``eta`` the chassis
velocity in the chassis frame (``base_link``), ``Omega_r`` the wheel spin rates in the
joint order of E. Wheel i drives along d_i = (1/2, sqrt3/2), (-1, 0), (1/2, -sqrt3/2) and
sits at -30, 90, 210 degrees from the chassis x axis; a positive spin pushes the chassis
counter-clockwise. ros2_controllers' ``omni_wheel_drive_controller`` uses the opposite spin
sign and other wheel angles: map explicitly at that boundary.

Functions taking ``phi`` accept a scalar or an array of angles (matrices get a leading
axis); functions taking vectors accept shape ``(3,)`` or ``(N, 3)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .base_parameters import BaseParameters

__all__ = [
    'chassis_to_wheel_rates',
    'chassis_to_world',
    'input_matrix',
    'input_matrix_rate',
    'rotation',
    'rotation_derivative',
    'wheel_matrix',
    'wheel_matrix_inverse',
    'wheel_rates_to_chassis',
    'world_to_chassis',
    'world_to_wheel_rates',
]

SQRT3 = math.sqrt(3.0)

Array = NDArray[np.float64]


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
    r"""Wheel matrix E, V_r = r E eta (1), Omega_r = E eta.

    .. math:: E = \begin{bmatrix} 1/2r & \sqrt3/2r & L/r \\ -1/r & 0 & L/r \\
              1/2r & -\sqrt3/2r & L/r \end{bmatrix}

    Returns
    -------
    ndarray, shape (3, 3), units 1/m in the first two columns and 1 in the third.
    """
    r, L = params.wheel_radius, params.base_radius
    return np.array(
        [
            [0.5 / r, 0.5 * SQRT3 / r, L / r],
            [-1.0 / r, 0.0, L / r],
            [0.5 / r, -0.5 * SQRT3 / r, L / r],
        ]
    )  # (1)


def wheel_matrix_inverse(params: BaseParameters) -> Array:
    r"""Closed-form inverse of E of (1) (det E = 3 sqrt3 L / (2 r^3)), for forward kinematics.

    With the drive directions d_i (rows of the first two columns of r E),
    :math:`\sum_i d_i = 0` and :math:`\sum_i d_i d_i^T = \tfrac32 I_2` give

    .. math:: E^{-1} = r \begin{bmatrix} \tfrac23 d_{1x} & \tfrac23 d_{2x} & \tfrac23 d_{3x} \\
              \tfrac23 d_{1y} & \tfrac23 d_{2y} & \tfrac23 d_{3y} \\
              \tfrac1{3L} & \tfrac1{3L} & \tfrac1{3L} \end{bmatrix}
    """
    r, L = params.wheel_radius, params.base_radius
    return r * np.array(
        [
            [1.0 / 3.0, -2.0 / 3.0, 1.0 / 3.0],
            [SQRT3 / 3.0, 0.0, -SQRT3 / 3.0],
            [1.0 / (3.0 * L), 1.0 / (3.0 * L), 1.0 / (3.0 * L)],
        ]
    )  # E^-1 of (1)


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
