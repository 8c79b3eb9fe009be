r"""Port-Hamiltonian model (16)-(21), with viscous wheel friction as a dissipation matrix.

State :math:`x = [q; \tilde p]`, :math:`q = [x, y, \varphi]`, momentum
:math:`\tilde p = M \dot q` in the fixed frame; input
:math:`u = [F_{ex}, F_{ey}, \tau_e, \tau_1, \tau_2, \tau_3]`:

.. math::
    \dot x = (J(x) - R(x)) \nabla H(x) + g(x) u, \qquad y = g(x)^T \nabla H(x)
           = [\dot q; \Omega_r] \quad (21)

so that :math:`\dot H = u^T y - \nabla H^T R \nabla H` (passivity, Sec. III-D). The
dissipation matrix R(x) (viscous wheel friction) is not in the paper; with b = 0 it vanishes
and (21) is recovered.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import input_matrix, input_matrix_rate
from .newton import coriolis_matrix, friction_matrix, mass_matrix
from .base_parameters import BaseParameters
from .validation import as_vector

__all__ = [
    'RollingForces',
    'dissipated_power',
    'dissipation_matrix',
    'hamiltonian',
    'hamiltonian_gradient',
    'input_matrix_ph',
    'interconnection_matrix',
    'output',
    'rolling_forces',
    'state_derivative',
    'supplied_power',
]

Array = NDArray[np.float64]


class RollingForces(NamedTuple):
    """Constraint forces that keep perfect rolling (Remark 4), from :func:`rolling_forces`."""

    multipliers: Array
    """lambda = r F_r per wheel (N m), shape (3,)."""
    traction_forces: Array
    """F_r = lambda / r, rim force of the ground on each wheel (N), shape (3,)."""
    chassis_wrench: Array
    """F = G lambda, their wrench on the chassis in the fixed frame (N, N, N m), shape (3,)."""


def _velocity(params: BaseParameters, x: Array) -> Array:
    """qdot = M^-1 p for a validated state (20)."""
    return x[3:] / np.asarray(params.mass_matrix_diagonal)  # (20)


def hamiltonian(params: BaseParameters, x: ArrayLike) -> float:
    r"""Kinetic energy (J) :math:`H = \tfrac12 \tilde p^T M^{-1} \tilde p` (19); x shape (6,)."""
    x = as_vector(x, 'x', 6)
    return 0.5 * float(x[3:] @ np.linalg.solve(mass_matrix(params), x[3:]))  # (19)


def hamiltonian_gradient(params: BaseParameters, x: ArrayLike) -> Array:
    r""":math:`\nabla H = [\partial H/\partial q; M^{-1}\tilde p] = [0; \dot q]` (20), shape (6,)."""
    x = as_vector(x, 'x', 6)
    return np.concatenate([np.zeros(3), np.linalg.solve(mass_matrix(params), x[3:])])  # (20)


def interconnection_matrix(params: BaseParameters, x: ArrayLike) -> Array:
    r"""Skew-symmetric :math:`J(x) = [[0, I_3], [-I_3, -C(q, \dot q)]]` (21), shape (6, 6)."""
    x = as_vector(x, 'x', 6)
    C = coriolis_matrix(params, _velocity(params, x)[2], x[2])
    return np.block([[np.zeros((3, 3)), np.eye(3)], [-np.eye(3), -C]])  # (21)


def dissipation_matrix(params: BaseParameters, x: ArrayLike) -> Array:
    r"""PSD :math:`R(x) = \mathrm{diag}(0_3, b\,G G^T)` (not in the paper); zero without friction, shape (6, 6)."""
    x = as_vector(x, 'x', 6)
    R = np.zeros((6, 6))
    R[3:, 3:] = friction_matrix(params, x[2])
    return R


def input_matrix_ph(params: BaseParameters, x: ArrayLike) -> Array:
    r""":math:`g(x) = [[0_3, 0_3], [I_3, G(q)]]` (21), shape (6, 6)."""
    x = as_vector(x, 'x', 6)
    g = np.zeros((6, 6))
    g[3:, :3] = np.eye(3)
    g[3:, 3:] = input_matrix(params, x[2])
    return g  # (21)


def output(params: BaseParameters, x: ArrayLike) -> Array:
    r"""Collocated output :math:`y = g^T \nabla H = [\dot q; \Omega_r]` (21), shape (6,)."""
    return input_matrix_ph(params, x).T @ hamiltonian_gradient(params, x)  # (21)


def state_derivative(params: BaseParameters, x: ArrayLike, u: ArrayLike) -> Array:
    r"""Right-hand side :math:`\dot x = (J - R)\nabla H + g u` (21), shape (6,).

    Parameters
    ----------
    x : array_like, shape (6,)
        [x (m), y (m), phi (rad), p1 (kg m/s), p2 (kg m/s), p3 (kg m^2/s)].
    u : array_like, shape (6,)
        [F_ex (N), F_ey (N), tau_e (N m), tau1, tau2, tau3 (N m)].
    """
    u = as_vector(u, 'u', 6)
    grad = hamiltonian_gradient(params, x)
    JR = interconnection_matrix(params, x) - dissipation_matrix(params, x)
    return JR @ grad + input_matrix_ph(params, x) @ u  # (21)


def dissipated_power(params: BaseParameters, x: ArrayLike) -> float:
    r"""Power lost in wheel friction (W): :math:`\nabla H^T R \nabla H = b |\Omega_r|^2` (Sec. III-D with R)."""
    grad = hamiltonian_gradient(params, x)
    return float(grad @ dissipation_matrix(params, x) @ grad)  # Sec. III-D


def supplied_power(params: BaseParameters, x: ArrayLike, u: ArrayLike) -> float:
    r"""Power supplied through the ports (W): :math:`u^T y` (Sec. III-D)."""
    return float(as_vector(u, 'u', 6) @ output(params, x))  # Sec. III-D


def rolling_forces(params: BaseParameters, x: ArrayLike, u: ArrayLike) -> RollingForces:
    r"""Rolling-constraint forces in closed form (Remark 4).

    .. math::
        \lambda = \tau - b\,\Omega_r - J_r \dot\Omega_r, \quad
        \dot\Omega_r = G^T \ddot q + \dot G^T \dot q, \quad \ddot q = M^{-1}\dot{\tilde p},
        \quad F_r = \lambda / r, \quad F = G \lambda

    Cheap: M is diagonal and constant, no linear system is solved.
    """
    x = as_vector(x, 'x', 6)
    u = as_vector(u, 'u', 6)
    qdot = _velocity(params, x)
    G = input_matrix(params, x[2])
    pdot = -coriolis_matrix(params, qdot[2], x[2]) @ qdot - friction_matrix(params, x[2]) @ qdot  # (21)
    qddot = (pdot + u[:3] + G @ u[3:]) / np.asarray(params.mass_matrix_diagonal)  # (21)
    omegadot = G.T @ qddot + input_matrix_rate(params, x[2], qdot[2]).T @ qdot  # (6)
    lam = u[3:] - params.wheel_friction * (G.T @ qdot) - params.wheel_inertia * omegadot  # (5)
    return RollingForces(lam, lam / params.wheel_radius, G @ lam)  # (4)
