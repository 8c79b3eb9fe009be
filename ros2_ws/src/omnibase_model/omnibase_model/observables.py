r"""What one state tells about the base, in scalar arithmetic: the simulator's fast path.

:func:`~omnibase_model.port_hamiltonian.output`, :func:`~omnibase_model.port_hamiltonian.hamiltonian`,
:func:`~omnibase_model.port_hamiltonian.rolling_forces` and their kin build 3x3 and 6x6 numpy
matrices: clear, and about 150 microseconds for a full set.  :class:`StateReadout` gets the same
quantities from the closed forms below in plain float arithmetic (a few microseconds), which a
simulator publishing them at 1 kHz needs.  With :math:`M = \mathrm{diag}(m_{11}, m_{11}, m_{33})`,
:math:`b G G^T = \mathrm{diag}(c_{xy}, c_{xy}, c_\varphi)` and
:math:`C \dot q = k\,\dot\varphi\,[\dot y, -\dot x, 0]^T`, :math:`k = 3 J_r / (2 r^2)`:

.. math::
    \dot q = M^{-1}\tilde p, \quad \eta = R\dot q, \quad \Omega_r = E\eta, \quad
    H = \tfrac12 \tilde p^T M^{-1} \tilde p, \quad
    \ddot q = M^{-1}\big(-C\dot q - b G G^T \dot q + h_e + G\tau\big),

    \dot\Omega_r = E\big(\dot R \dot q + R \ddot q\big), \quad
    \lambda = \tau - b\,\Omega_r - J_r \dot\Omega_r, \quad F = G\lambda = R^T E^T \lambda.

Inputs are not validated (hot path): the state and input the simulator holds were validated
when they arrived. Every operation is an IEEE basic operation in the order written, and the sine and
cosine come from :func:`~omnibase_model.trigonometry.sin_cos`: the same bits on every machine.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from .base_parameters import BaseParameters
from .derived_constants import DerivedConstants, Rows
from .trigonometry import sin_cos

__all__ = ['Observation', 'StateReadout']

Triple = tuple[float, float, float]


class Observation(NamedTuple):
    """The published quantities of one state and held input (SI units)."""

    twist: Triple
    """eta = R qdot in the chassis frame (m/s, m/s, rad/s) (1)."""
    wheel_rates: Triple
    """Omega_r = G^T qdot (rad/s) (3)."""
    hamiltonian: float
    """H (J) (19)."""
    supplied_power: float
    """u^T y (W) (21)."""
    dissipated_power: float
    """b |Omega_r|^2 (W)."""
    multipliers: Triple
    """lambda = r F_r per wheel (N m) (5)."""
    traction_forces: Triple
    """F_r = lambda / r (N) (4)."""
    chassis_wrench: Triple
    """F = G lambda in the fixed frame (N, N, N m) (4)."""


class StateReadout:
    """Evaluates :class:`Observation` for states ``[x, y, phi, p1, p2, p3, ...]`` of one base."""

    def __init__(self, params: BaseParameters) -> None:
        self.constants = DerivedConstants.of(params)
        """The parameter-only constants the closed forms read."""

    def observe(self, state: Sequence[float], u: Sequence[float]) -> Observation:
        """The quantities at ``state`` (6 or more floats) under the held ``u`` (6 floats)."""
        _, _, phi, p1, p2, p3 = state[:6]
        fex, fey, te, t1, t2, t3 = u
        d = self.constants
        rows, im11, im33, k = d.wheel_rows, d.inv_m11, d.inv_m33, d.coriolis
        s, c = sin_cos(phi)
        qx, qy, w = p1 * im11, p2 * im11, p3 * im33  # qdot = M^-1 p (20)
        ex, ey = c * qx + s * qy, c * qy - s * qx  # eta = R qdot (1)
        omega = _times_wheel_matrix(rows, ex, ey, w)  # Omega_r = E eta (3)
        gx_c, gy_c, gz = _times_transpose(rows, t1, t2, t3)  # G tau = R^T E^T tau (3), (4)
        ax = (-k * w * qy - d.damping_xy * qx + fex + c * gx_c - s * gy_c) * im11  # qddot (21)
        ay = (k * w * qx - d.damping_xy * qy + fey + s * gx_c + c * gy_c) * im11
        az = (-d.damping_phi * w + te + gz) * im33
        # Rdot qdot + R qddot, then Omegadot = E (...) (6)
        omega_dot = _times_wheel_matrix(rows, w * ey + c * ax + s * ay, -w * ex - s * ax + c * ay, az)
        b, j = d.wheel_friction, d.wheel_inertia
        lam = (t1 - b * omega[0] - j * omega_dot[0], t2 - b * omega[1] - j * omega_dot[1],
               t3 - b * omega[2] - j * omega_dot[2])  # (5)
        fx_c, fy_c, fz = _times_transpose(rows, *lam)  # E^T lambda
        ir = d.inv_r
        return Observation(
            twist=(ex, ey, w),
            wheel_rates=omega,
            hamiltonian=0.5 * (p1 * qx + p2 * qy + p3 * w),  # (19)
            supplied_power=fex * qx + fey * qy + te * w + t1 * omega[0] + t2 * omega[1] + t3 * omega[2],  # (21)
            dissipated_power=b * (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]),
            multipliers=lam,
            traction_forces=(lam[0] * ir, lam[1] * ir, lam[2] * ir),  # (4)
            chassis_wrench=(c * fx_c - s * fy_c, s * fx_c + c * fy_c, fz),  # (4)
        )

    def momentum(self, phi: float, twist: Sequence[float]) -> Triple:
        r"""The fixed-frame momentum of the chassis twist ``twist`` (eta) at yaw ``phi``:
        :math:`\tilde p = M R(q)^T \eta` (19), (1), the inverse of the readout's :math:`\eta = R M^{-1} \tilde p`."""
        vx, vy, w = twist
        s, c = sin_cos(phi)
        d = self.constants
        return (c * vx - s * vy) * d.m11, (s * vx + c * vy) * d.m11, w * d.m33  # (1), (19)


def _times_wheel_matrix(rows: Rows, vx: float, vy: float, w: float) -> Triple:
    """E [vx, vy, w] with the rows of E (1), each row in the order (x + y) + w."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return (vx * a + vy * b) + w * c, (vx * d + vy * e) + w * f, (vx * g + vy * h) + w * i


def _times_transpose(rows: Rows, t1: float, t2: float, t3: float) -> Triple:
    """E^T [t1, t2, t3] with the rows of E, each column in the order (1 + 2) + 3."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return (t1 * a + t2 * d) + t3 * g, (t1 * b + t2 * e) + t3 * h, (t1 * c + t2 * f) + t3 * i
