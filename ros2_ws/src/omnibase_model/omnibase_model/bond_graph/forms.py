r"""The two index-zero forms of Fig. 2: inertias regrouped (Fig. 3) and residual sinks (Fig. 4)."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import OmnibaseError
from ..kinematics import input_matrix
from ..base_parameters import BaseParameters
from ..validation import as_vector
from .causality import assign_causality
from .elements import Matrix
from .equations import Equations, derive_equations
from .figure_graphs import CHASSIS_JUNCTIONS, figure2_graph, figure4_graph

__all__ = ['RegroupedForm', 'ResidualSinkForm', 'ResidualSinkResult']


def _inputs(tau: ArrayLike, h_e: ArrayLike | None) -> Matrix:
    tau = as_vector(tau, 'tau', 3)
    h_e = np.zeros(3) if h_e is None else as_vector(h_e, 'h_e', 3)
    return np.concatenate([h_e, tau])


class RegroupedForm:
    r"""Fig. 3: the equations of Fig. 2 with the derivative-causality wheel inertias regrouped.

    .. math:: M \ddot q = -C(q, \dot q)\,\dot q - R\,\dot q + G(q)\,\tau + h_e

    with :math:`M = M_b + G I_r G^T`, :math:`C = G I_r \dot G^T` (the modulated gyrator) and
    :math:`R = b\,G G^T`, all read off the causal graph by :func:`derive_equations`.
    """

    def __init__(self, params: BaseParameters) -> None:
        self.params = params
        self.causal = assign_causality(figure2_graph(params))
        chassis = {self.causal.graph.bonds_of(name)[0].other_end(name) for name in self.causal.integral}
        if chassis != set(CHASSIS_JUNCTIONS):
            raise OmnibaseError('regrouped form: the chassis storages must be the integral-causality ones')

    def equations(self, q: ArrayLike, qdot: ArrayLike) -> Equations:
        """The equations of the causal graph at (q, qdot); v = qdot."""
        return derive_equations(self.causal, q, qdot)

    def inertia(self, q: ArrayLike) -> Matrix:
        """M (3x3): chassis inertias plus the wheel inertias seen through the MTF."""
        return self.equations(q, np.zeros(3)).acceleration

    def gyrator(self, q: ArrayLike, qdot: ArrayLike) -> Matrix:
        """C(q, qdot) (3x3, skew): what the rate of the modulus makes of the wheel inertias."""
        return -self.equations(q, qdot).gyroscopic

    def gyrator_modulus(self, q: ArrayLike, qdot: ArrayLike) -> float:
        r"""Modulus of the MGY between ``1:x`` and ``1:y``: :math:`C_{12} = 3 J_r \dot\varphi / (2 r^2)`."""
        return float(self.gyrator(q, qdot)[0, 1])

    def resistance(self, q: ArrayLike) -> Matrix:
        """R = b G G^T (3x3): the wheel friction seen by the chassis."""
        return -self.equations(q, np.zeros(3)).resistive

    def acceleration(self, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike | None = None) -> Matrix:
        """qddot (3,) for posture q, rate qdot (fixed frame), wheel torques tau (N m), wrench h_e."""
        u = _inputs(tau, h_e)
        eq = self.equations(q, qdot)
        qdot = np.asarray(qdot, dtype=float)
        rhs = (eq.gyroscopic + eq.resistive) @ qdot + eq.input @ u
        return np.linalg.solve(eq.acceleration, rhs)


@dataclasses.dataclass(frozen=True)
class ResidualSinkResult:
    """Result of :meth:`ResidualSinkForm.solve`.

    Attributes
    ----------
    qddot : ndarray, shape (3,)
        Posture acceleration (m/s^2, m/s^2, rad/s^2).
    wheel_accelerations : ndarray, shape (3,)
        Omegadot_r (rad/s^2).
    multipliers : ndarray, shape (3,)
        Residual-sink efforts, the Lagrange multipliers lambda = r F_r (N m).
    residual_flows : ndarray, shape (3,)
        f_vir = G^T qdot - Omega_r at the given state (rad/s); zero for a rolling state.
    """

    qddot: Matrix
    wheel_accelerations: Matrix
    multipliers: Matrix
    residual_flows: Matrix


class ResidualSinkForm:
    r"""Fig. 4: all storages in integral causality, residual sinks at the 0-junctions.

    The storages give :math:`B\dot\psi\,` = inputs + sink efforts; the sink efforts
    :math:`\lambda` are those that keep the residual flows at zero,
    :math:`\dot f_{vir} = \Phi\ddot\psi + \dot\Phi\dot\psi = 0`, solved together:

    .. math::

        \begin{bmatrix} W_{\dot v} & W_\lambda \\ \Phi & 0 \end{bmatrix}
        \begin{bmatrix} \dot v \\ \lambda \end{bmatrix}
        = \begin{bmatrix} (G_y + R_s) v + B u \\ -\dot\Phi v \end{bmatrix}
    """

    def __init__(self, params: BaseParameters) -> None:
        self.params = params
        self.causal = assign_causality(figure4_graph(params))
        if self.causal.derivative:
            raise OmnibaseError(f'residual-sink form: storages in derivative causality {self.causal.derivative}')

    def solve(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        tau: ArrayLike,
        h_e: ArrayLike | None = None,
        wheel_rates: ArrayLike | None = None,
    ) -> ResidualSinkResult:
        """Accelerations and multipliers; ``wheel_rates`` defaults to the rolling G^T qdot."""
        u = _inputs(tau, h_e)
        eq = derive_equations(self.causal, q, qdot)
        qdot = np.asarray(qdot, dtype=float)
        if wheel_rates is None:
            wheel_rates = input_matrix(self.params, float(np.asarray(q)[2])).T @ qdot
        v = np.concatenate([qdot, as_vector(wheel_rates, 'wheel_rates', 3)])
        n_v, n_s = len(eq.states), len(eq.sinks)
        kkt = np.zeros((n_v + n_s, n_v + n_s))
        kkt[:n_v] = eq.acceleration
        kkt[n_v:, :n_v] = eq.constraint
        rhs = np.concatenate([(eq.gyroscopic + eq.resistive) @ v + eq.input @ u, -eq.constraint_rate @ v])
        solution = np.linalg.solve(kkt, rhs)
        return ResidualSinkResult(
            qddot=solution[:3],
            wheel_accelerations=solution[3:n_v],
            multipliers=solution[n_v:],
            residual_flows=eq.constraint @ v,
        )
