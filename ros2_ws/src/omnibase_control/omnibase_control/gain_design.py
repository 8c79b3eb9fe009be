r"""Closed-loop poles of the wheel PID of Sec. IV, mode by mode, for choosing gains.

In wheel coordinates the base is :math:`J_w \dot\Omega_r = \tau - b\,\Omega_r` with the wheel-space
inertia :math:`J_w = (E M^{-1} E^T)^{-1}` (from :math:`M\ddot q = G\tau`, :math:`\Omega_r = G^T\dot q`,
(3)-(7); Coriolis dropped, it vanishes at rest). With the drive directions :math:`d_i`,
:math:`\sum_i d_i = 0` and :math:`\sum_i d_i d_i^T = \tfrac32 I_2`, :math:`E M^{-1} E^T` has the
eigenvalues :math:`3/(2 r^2 M_{11})` (twice, translation) and :math:`3 L^2/(r^2 M_{33})` (rotation,
all wheels alike), so each mode behaves as one wheel of effective inertia

.. math:: J_t = \tfrac23 r^2 M_{11}, \qquad J_\varphi = \frac{r^2 M_{33}}{3 L^2}.

With equal gains on the three wheels, the PID law on a mode of inertia J gives, for
:math:`\tilde\theta` (:math:`\dot{\tilde\theta} = \tilde\Omega`), the characteristic polynomial

.. math:: (J + K_D)\,s^2 + (K_P + b)\,s + K_I = 0, \qquad
          \omega_n = \sqrt{K_I / (J + K_D)}, \quad \zeta = \frac{K_P + b}{2\sqrt{K_I (J + K_D)}}.

The sampled law of :class:`omnibase_model.pid.WheelVelocityPid` (period :math:`\Delta t`, torque
held over the period, D term on the filtered difference quotient) makes each mode the linear map
:func:`sampled_loop_matrix`; its spectral radius must be below 1, which bounds the control rate
from below for given gains.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from omnibase_model.kinematics import wheel_matrix
from omnibase_model.base_parameters import BaseParameters
from omnibase_model.pid import PidGains

__all__ = ['ModeResponse', 'gain_problem', 'loop_summary', 'mode_inertias', 'mode_response', 'sampled_loop_matrix',
           'sampled_spectral_radius', 'wheel_loop_matrix']


def mode_inertias(params: BaseParameters) -> tuple[float, float]:
    """Effective wheel inertias (kg m^2) of the translation and the rotation modes."""
    m11, _, m33 = params.mass_matrix_diagonal
    r, L = params.wheel_radius, params.base_radius
    return 2.0 * r**2 * m11 / 3.0, r**2 * m33 / (3.0 * L**2)


class ModeResponse(NamedTuple):
    """Continuous closed-loop figures of one mode."""

    inertia: float
    """Effective wheel inertia J (kg m^2)."""
    poles: tuple[complex, complex]
    """Roots of (J + K_D) s^2 + (K_P + b) s + K_I (1/s)."""
    natural_frequency: float
    """omega_n (rad/s)."""
    damping_ratio: float
    """zeta (1 = critically damped)."""


def mode_response(inertia: float, kp: float, ki: float, kd: float, friction: float = 0.0) -> ModeResponse:
    """Poles, natural frequency and damping of the PID loop on one mode of inertia ``inertia``."""
    total = inertia + kd
    roots = np.roots([total, kp + friction, ki])
    return ModeResponse(inertia, (complex(roots[0]), complex(roots[1])), float(np.sqrt(ki / total)),
                        float((kp + friction) / (2.0 * np.sqrt(ki * total))))


def sampled_loop_matrix(inertia: float, kp: float, ki: float, kd: float, dt: float,
                        time_constant: float = 0.0, friction: float = 0.0) -> np.ndarray:
    r"""One period of the sampled PID loop on a mode, at rest reference, as a 4x4 matrix.

    State :math:`x_k = [\Omega_k, \theta_{k-1}, d_{k-1}, \Omega_{k-1}]`; the PID step is
    :math:`\theta_k = \theta_{k-1} + \Delta t\,\Omega_k`,
    :math:`d_k = (1-a) d_{k-1} + \tfrac{a}{\Delta t}(\Omega_k - \Omega_{k-1})`,
    :math:`a = \Delta t/(T_f + \Delta t)`, :math:`\tau_k = -K_P\Omega_k - K_I\theta_k - K_D d_k`,
    and the mode :math:`J\dot\Omega = \tau - b\Omega` under the held torque gives
    :math:`\Omega_{k+1} = e^{-b\Delta t/J}\Omega_k + g\,\tau_k` with :math:`g = (1 - e^{-b\Delta t/J})/b`
    (:math:`\Delta t / J` for b = 0).
    """
    a = dt / (time_constant + dt)
    decay = float(np.exp(-friction * dt / inertia))
    gain = (1.0 - decay) / friction if friction > 0.0 else dt / inertia
    omega = np.array([1.0, 0.0, 0.0, 0.0])
    theta = np.array([dt, 1.0, 0.0, 0.0])
    derivative = np.array([a / dt, 0.0, 1.0 - a, -a / dt])
    torque = -kp * omega - ki * theta - kd * derivative
    return np.array([decay * omega + gain * torque, theta, derivative, omega])


def sampled_spectral_radius(inertia: float, kp: float, ki: float, kd: float, dt: float,
                            time_constant: float = 0.0, friction: float = 0.0) -> float:
    """Largest eigenvalue modulus of :func:`sampled_loop_matrix` (< 1: the sampled loop is stable)."""
    matrix = sampled_loop_matrix(inertia, kp, ki, kd, dt, time_constant, friction)
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


def loop_summary(params: BaseParameters, gains: PidGains, dt: float, time_constant: float) -> tuple[str, bool] | None:
    """One line on both modes (damping, omega_n, sampled spectral radius) and whether both are stable.

    None when the wheels have different gains (the modes then couple and this analysis does not apply).
    """
    if any(len(set(values)) > 1 for values in (gains.kp, gains.ki, gains.kd)):
        return None
    kp, ki, kd, b = gains.kp[0], gains.ki[0], gains.kd[0], params.wheel_friction
    parts, stable = [], True
    for name, inertia in zip(('translation', 'rotation'), mode_inertias(params)):
        mode = mode_response(inertia, kp, ki, kd, b)
        radius = sampled_spectral_radius(inertia, kp, ki, kd, dt, time_constant, b)
        stable = stable and radius < 1.0
        parts.append(f'{name} mode J = {inertia:.4g} kg m^2: zeta {mode.damping_ratio:.2f}, '
                     f'omega_n {mode.natural_frequency:.1f} rad/s, sampled spectral radius {radius:.3f}')
    return '; '.join(parts), stable


def wheel_loop_matrix(params: BaseParameters, gains: PidGains, dt: float, time_constant: float = 0.0) -> np.ndarray:
    r"""One period of the sampled PID loop on the three coupled wheels, as a 12x12 matrix.

    The loop of :func:`sampled_loop_matrix` with 3x3 blocks, for any gains per wheel: state
    :math:`[\Omega_k, \theta_{k-1}, d_{k-1}, \Omega_{k-1}]`, diagonal gain matrices, and the wheels
    :math:`\dot\Omega_r = A(\tau - b\,\Omega_r)` with :math:`A = J_w^{-1} = E M^{-1} E^T` ((3)-(7)),
    so :math:`\Omega_{k+1} = D\,\Omega_k + B\,\tau_k` with :math:`D = e^{-bA\Delta t}` and
    :math:`B = (I - D)/b` (:math:`A\Delta t` for b = 0), from the eigendecomposition of A.
    """
    e = wheel_matrix(params)
    inverse_inertia = e @ np.diag(1.0 / np.asarray(params.mass_matrix_diagonal)) @ e.T
    b = params.wheel_friction
    eye, zero = np.eye(3), np.zeros((3, 3))
    if b > 0.0:
        lam, vectors = np.linalg.eigh(inverse_inertia)
        decay_diag = np.exp(-b * dt * lam)
        decay = vectors @ np.diag(decay_diag) @ vectors.T
        gain = vectors @ np.diag((1.0 - decay_diag) / b) @ vectors.T
    else:
        decay, gain = eye, dt * inverse_inertia
    a = dt / (time_constant + dt)
    omega = np.hstack([eye, zero, zero, zero])
    theta = np.hstack([dt * eye, eye, zero, zero])
    derivative = np.hstack([a / dt * eye, zero, (1.0 - a) * eye, -a / dt * eye])
    kp, ki, kd = (np.diag(values) for values in (gains.kp, gains.ki, gains.kd))
    torque = -kp @ omega - ki @ theta - kd @ derivative
    return np.vstack([decay @ omega + gain @ torque, theta, derivative, omega])


def gain_problem(params: BaseParameters, gains: PidGains, dt: float, time_constant: float) -> str | None:
    """Why ``gains`` must not be used at the period ``dt`` (s), or None when the sampled loop is stable.

    Unstable (spectral radius of :func:`wheel_loop_matrix` >= 1) or not analysable (the matrix or
    its eigenvalues not finite); never raises for finite positive gains.
    """
    with np.errstate(all='ignore'):
        matrix = wheel_loop_matrix(params, gains, dt, time_constant)
        if not np.all(np.isfinite(matrix)):
            return 'the closed-loop analysis fails: the sampled loop matrix is not finite'
        try:
            radius = float(np.max(np.abs(np.linalg.eigvals(matrix))))
        except np.linalg.LinAlgError as error:
            return f'the closed-loop analysis fails: {error}'
    if not radius < 1.0:
        return (f'the sampled closed loop would be unstable at {1.0 / dt:g} Hz '
                f'(spectral radius {radius:.3g} >= 1)')
    return None
