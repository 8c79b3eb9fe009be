r"""Newton force balance, equations (4)-(8) of the paper, with viscous wheel friction.

.. math::
    M_b \ddot q = F + h_e, \qquad I_r \dot\Omega_r = \tau - b\,\Omega_r - r F_r \quad (5),
    \qquad F = G(q)\, r F_r \quad (4)

Solving (5) for :math:`r F_r`, substituting it in (4) and :math:`\dot\Omega_r` from (6) gives (7)
plus the friction term:

.. math:: M \ddot q + C(q, \dot q)\dot q + b\,G G^T \dot q = G(q)\tau + h_e \quad (7)

with :math:`M = M_b + G I_r G^T` computed from its definition (the paper's printed M33 is
wrong, see :func:`mass_matrix`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import chassis_to_world, input_matrix, input_matrix_rate
from .base_parameters import BaseParameters
from .validation import as_vector

__all__ = [
    'NewtonResult', 'coriolis_matrix', 'friction_matrix', 'mass_matrix', 'momentum_from_twist', 'newton_dynamics',
]

Array = NDArray[np.float64]


class NewtonResult(NamedTuple):
    """Result of :func:`newton_dynamics`."""

    qddot: Array
    """Posture acceleration [xddot, yddot, phiddot] in the fixed frame, shape (3,)."""
    traction_forces: Array
    """F_r, rim forces the ground exerts through each wheel (N), shape (3,)."""
    chassis_force: Array
    """F = G r F_r, wrench of the wheels on the chassis in the fixed frame (N, N, N m)."""


def mass_matrix(params: BaseParameters, phi: float = 0.0) -> Array:
    r"""Inertia matrix from its definition below (7), closed form (8); constant, ``phi`` only shows it.

    .. math:: M = M_b + G(q) I_r G(q)^T
              = \mathrm{diag}(m_b + \tfrac{3J_r}{2r^2},\; m_b + \tfrac{3J_r}{2r^2},\;
                I_b + \tfrac{3 J_r L^2}{r^2})

    Erratum: the paper prints M33 = I_b + 3 J_r L^2 / (2 r^2); the definition gives twice
    the wheel term.

    Returns
    -------
    ndarray, shape (3, 3), units kg, kg, kg m^2 on the diagonal.
    """
    G = input_matrix(params, phi)
    M_b = np.diag([params.base_mass, params.base_mass, params.base_inertia])
    return M_b + params.wheel_inertia * (G @ G.T)  # (7)


def momentum_from_twist(params: BaseParameters, phi: float, eta: ArrayLike) -> Array:
    r"""Fixed-frame momentum of a chassis twist, :math:`\tilde p = M \dot q = M R(q)^T \eta` (19), (1); shape (3,)."""
    return mass_matrix(params) @ chassis_to_world(phi, eta)  # (19), (1)


def friction_matrix(params: BaseParameters, phi: float = 0.0) -> Array:
    r"""Friction matrix of the wheels seen on the chassis, :math:`b\,G G^T` (constant; not in the paper)."""
    G = input_matrix(params, phi)
    return params.wheel_friction * (G @ G.T)


def coriolis_matrix(params: BaseParameters, phidot: float, phi: float = 0.0) -> Array:
    r"""Coriolis matrix C with :math:`C \dot q = G I_r \dot G^T \dot q` (7), (8).

    .. math:: C = J_r\, G \dot G^T = \frac{3 J_r}{2 r^2} \dot\varphi
              \begin{bmatrix} 0 & 1 & 0 \\ -1 & 0 & 0 \\ 0 & 0 & 0 \end{bmatrix}

    It depends on phidot only; ``phi`` is accepted to show it does not depend on q.
    """
    G = input_matrix(params, phi)
    Gdot = input_matrix_rate(params, phi, phidot)
    return params.wheel_inertia * (G @ Gdot.T)  # (7)


def newton_dynamics(
    params: BaseParameters, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike
) -> NewtonResult:
    r"""Solve the force balance (5)-(7) for the acceleration and the traction forces.

    .. math::
        \ddot q = M^{-1}(G\tau + h_e - C\dot q - b G G^T \dot q), \qquad
        r F_r = \tau - b\,\Omega_r - I_r(G^T \ddot q + \dot G^T \dot q)

    Parameters
    ----------
    q : array_like, shape (3,)
        Posture [x (m), y (m), phi (rad)].
    qdot : array_like, shape (3,)
        Posture rate (m/s, m/s, rad/s).
    tau : array_like, shape (3,)
        Wheel torques (N m).
    h_e : array_like, shape (3,)
        External wrench [F_ex (N), F_ey (N), tau_e (N m)] in the fixed frame.
    """
    q = as_vector(q, 'q', 3)
    qdot = as_vector(qdot, 'qdot', 3)
    tau = as_vector(tau, 'tau', 3)
    h_e = as_vector(h_e, 'h_e', 3)
    G = input_matrix(params, q[2])
    Gdot = input_matrix_rate(params, q[2], qdot[2])
    omega = G.T @ qdot  # (3)
    rhs = G @ tau + h_e - coriolis_matrix(params, qdot[2], q[2]) @ qdot  # (7)
    rhs -= params.wheel_friction * (G @ omega)  # b G G^T qdot
    qddot = np.linalg.solve(mass_matrix(params, q[2]), rhs)  # (7)
    omegadot = G.T @ qddot + Gdot.T @ qdot  # (6)
    r_F_r = tau - params.wheel_friction * omega - params.wheel_inertia * omegadot  # (5)
    return NewtonResult(qddot, r_F_r / params.wheel_radius, G @ r_F_r)  # (4)
