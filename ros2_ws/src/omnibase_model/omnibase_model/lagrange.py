r"""Euler-Lagrange with multipliers (9)-(12) and its reduced form (13)-(15).

Configuration :math:`\psi = [q; \theta_r]`, Lagrangian :math:`\tfrac12 \dot\psi^T B \dot\psi`
with :math:`B = \mathrm{diag}(M_b, I_r)` (9); the equations (10) with :math:`S = I_6`,
:math:`u = [h_e; \tau]` and :math:`A = [G(q); -I_3]` (11) give (12), whose nonholonomic rolling
constraint is :math:`A^T \dot\psi = G^T \dot q - \Omega_r = 0`. Wheel friction (not in the paper)
enters as the generalized force :math:`-D\dot\psi`, :math:`D = \mathrm{diag}(0_3, b I_3)`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import input_matrix, input_matrix_rate
from .base_parameters import BaseParameters
from .validation import as_vector

__all__ = [
    'LagrangeResult',
    'ReducedDynamics',
    'augmented_inertia',
    'constraint_matrix',
    'lagrange_kkt',
    'null_space_basis',
    'reduced_dynamics',
]

Array = NDArray[np.float64]


class LagrangeResult(NamedTuple):
    """Result of :func:`lagrange_kkt`."""

    psiddot: Array
    """[qddot; Omegadot_r], shape (6,)."""
    multipliers: Array
    """lambda = r F_r (N m), the rolling-constraint efforts, shape (3,)."""

    @property
    def qddot(self) -> Array:
        """Posture acceleration, shape (3,)."""
        return self.psiddot[:3]


class ReducedDynamics(NamedTuple):
    """Result of :func:`reduced_dynamics`."""

    qddot: Array
    """Posture acceleration, shape (3,)."""
    mass_matrix: Array
    """M = J^T B J (15), shape (3, 3)."""
    coriolis_matrix: Array
    """C = J^T B Jdot (15), shape (3, 3)."""


def augmented_inertia(params: BaseParameters) -> Array:
    """B = diag(m_b, m_b, I_b, J_r, J_r, J_r) (9), shape (6, 6)."""
    p = params
    return np.diag([p.base_mass, p.base_mass, p.base_inertia] + [p.wheel_inertia] * 3)  # (9)


def constraint_matrix(params: BaseParameters, phi: float) -> Array:
    r"""A(psi) = [G(q); -I_3] (11), shape (6, 3)."""
    return np.vstack([input_matrix(params, phi), -np.eye(3)])  # (11)


def null_space_basis(params: BaseParameters, phi: float) -> Array:
    r"""J(psi) = [I_3; G(q)^T] (13), with :math:`A^T J = 0`, shape (6, 3)."""
    return np.vstack([np.eye(3), input_matrix(params, phi).T])  # (13)


def _inputs(params: BaseParameters, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike) -> tuple[Array, Array, Array]:
    """Validate; return q, psidot (consistent with rolling) and the generalized force S u - D psidot."""
    q = as_vector(q, 'q', 3)
    qdot = as_vector(qdot, 'qdot', 3)
    tau = as_vector(tau, 'tau', 3)
    h_e = as_vector(h_e, 'h_e', 3)
    psidot = null_space_basis(params, q[2]) @ qdot  # (13)
    force = np.concatenate([h_e, tau - params.wheel_friction * psidot[3:]])  # S u - D psidot, S = I6 (11)
    return q, psidot, force


def lagrange_kkt(
    params: BaseParameters, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike
) -> LagrangeResult:
    r"""Solve (10)-(12) for the accelerations and the multipliers as one linear (KKT) system.

    :math:`B\ddot\psi = Su - D\dot\psi + A\lambda` and the differentiated constraint
    :math:`A^T\ddot\psi = -\dot A^T \dot\psi` (with :math:`\dot A = [\dot G; 0]`) give

    .. math::
        \begin{bmatrix} B & -A \\ A^T & 0 \end{bmatrix}
        \begin{bmatrix} \ddot\psi \\ \lambda \end{bmatrix} =
        \begin{bmatrix} S u - D\dot\psi \\ -\dot A^T \dot\psi \end{bmatrix}

    Parameters are as in :func:`omnibase_model.newton.newton_dynamics`; the wheel rates
    are taken on the constraint, :math:`\Omega_r = G^T \dot q`.
    """
    q, psidot, force = _inputs(params, q, qdot, tau, h_e)
    A = constraint_matrix(params, q[2])  # (11)
    A_dot = np.vstack([input_matrix_rate(params, q[2], psidot[2]), np.zeros((3, 3))])
    kkt = np.block([[augmented_inertia(params), -A], [A.T, np.zeros((3, 3))]])  # (12)
    rhs = np.concatenate([force, -A_dot.T @ psidot])  # (12), constraint differentiated
    solution = np.linalg.solve(kkt, rhs)
    return LagrangeResult(solution[:6], solution[6:])


def reduced_dynamics(
    params: BaseParameters, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike
) -> ReducedDynamics:
    r"""Reduced model (13)-(15): project (12) on the null space J of :math:`A^T`.

    .. math::
        J^T B J \ddot q + J^T B \dot J \dot q = J^T (S u - D J \dot q), \qquad
        M = J^T B J, \quad C = J^T B \dot J, \quad \dot J = [0_3; \dot G^T]
    """
    q, psidot, force = _inputs(params, q, qdot, tau, h_e)
    J = null_space_basis(params, q[2])  # (13)
    J_dot = np.vstack([np.zeros((3, 3)), input_matrix_rate(params, q[2], psidot[2]).T])  # d/dt of (13)
    B = augmented_inertia(params)
    M = J.T @ B @ J  # (15)
    C = J.T @ B @ J_dot  # (15)
    qddot = np.linalg.solve(M, J.T @ force - C @ psidot[:3])  # (14)
    return ReducedDynamics(qddot, M, C)
