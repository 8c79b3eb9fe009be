r"""PID velocity control of the wheels and its Lyapunov function (Sec. IV of the paper).

.. math::

    \tau = -K_P \tilde\Omega_r - K_I \tilde\theta_r - K_D \dot{\tilde\Omega}_r, \qquad
    \tilde\Omega_r = \Omega_r - \Omega_r^*, \qquad \tilde\theta_r = \int \tilde\Omega_r\,dt

with the reference :math:`\Omega_r^* = G(q)^T \dot q^*` (fixed-frame command) or
:math:`\Omega_r^* = E\eta^*` (chassis-frame command), and the Lyapunov candidate

.. math::

    V = \tfrac12 \tilde\theta_r^T K_I \tilde\theta_r + \tfrac12 \tilde\Omega_r^T K_D \tilde\Omega_r
        + \tfrac12 \tilde p^T M^{-1} \tilde p .

With :math:`\Omega_r^* = 0` and :math:`h_e = 0` the closed loop gives
:math:`\dot V = -\tilde\Omega_r^T K_P \tilde\Omega_r - b\,\tilde\Omega_r^T\tilde\Omega_r`
(the paper has b = 0): the D term acts as added wheel inertia, see :func:`closed_loop_derivative`.

:class:`WheelVelocityPid` is the sampled law, with the practical options a controller node
needs: torque saturation, conditional-integration anti-windup, derivative on the measurement
through a first-order low-pass, bumpless gain changes. It takes plain arrays and ``dt`` in
seconds, never ROS time.

Source: the paper (title and equation map in ``docs/model.md``), Sec. IV, Fig. 5.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError, ParameterError
from .kinematics import chassis_to_wheel_rates, input_matrix, input_matrix_rate, world_to_wheel_rates
from .newton import coriolis_matrix, mass_matrix
from .base_parameters import BaseParameters
from .validation import as_vector

__all__ = [
    'MAX_GAINS',
    'PidGains',
    'PidOutput',
    'PidState',
    'ScalarWheelVelocityPid',
    'WheelVelocityPid',
    'closed_loop_derivative',
    'lyapunov',
    'lyapunov_rate',
    'reference_from_chassis',
    'reference_from_world',
]

Array = NDArray[np.float64]
Triple = tuple[float, float, float]
PidState = tuple[Triple, Triple, Triple | None]
"""The sampled PID's state: integral, filtered derivative, previous measurement (None before the first)."""


MAX_GAINS: dict[str, float] = {'kp': 1.0e3, 'ki': 1.0e5, 'kd': 10.0}
"""Largest accepted K_P (N m s/rad), K_I (N m/rad) and K_D (N m s^2/rad).

Far above any gain a sampled wheel loop of this size can use (the defaults are 0.7, 8.75, 0.002);
the bounds keep every product of the law finite for bounded rates.
"""


def _positive_triple(field: str, value: object, *, maximum: float = math.inf, allow_inf: bool = False) -> Triple:
    """``value`` as 3 positive floats up to ``maximum`` (a scalar is broadcast); ParameterError naming ``field``."""
    items = [value] * 3 if isinstance(value, numbers.Real) else value
    try:
        entries = list(items)  # type: ignore[call-overload]
    except TypeError:
        raise ParameterError(field, value, 'must be a real number or 3 real numbers') from None
    if len(entries) != 3 or any(isinstance(x, bool) or not isinstance(x, numbers.Real) for x in entries):
        raise ParameterError(field, value, 'must be a real number or 3 real numbers')
    floats = [float(x) for x in entries]
    if not all(x > 0.0 and (allow_inf or math.isfinite(x)) for x in floats):
        raise ParameterError(field, value, 'entries must be > 0' + ('' if allow_inf else ' and finite'))
    if any(x > maximum for x in floats):
        raise ParameterError(field, value, f'entries must be <= {maximum:g}')
    return (floats[0], floats[1], floats[2])


@dataclasses.dataclass(frozen=True)
class PidGains:
    """Diagonal gains of the wheel PID, one entry per wheel (joint order of E).

    Attributes
    ----------
    kp : tuple of 3 float
        K_P (N m s/rad), in (0, ``MAX_GAINS['kp']``].
    ki : tuple of 3 float
        K_I (N m/rad), in (0, ``MAX_GAINS['ki']``].
    kd : tuple of 3 float
        K_D (N m s^2/rad, an added wheel inertia), in (0, ``MAX_GAINS['kd']``].

    A scalar is broadcast to the three wheels; anything else raises
    :class:`~omnibase_model.exceptions.ParameterError` naming the field.
    """

    kp: Triple
    ki: Triple
    kd: Triple

    def __post_init__(self) -> None:
        for field in ('kp', 'ki', 'kd'):
            value = _positive_triple(field, getattr(self, field), maximum=MAX_GAINS[field])
            object.__setattr__(self, field, value)

    def matrices(self) -> tuple[Array, Array, Array]:
        """(K_P, K_I, K_D) as 3x3 diagonal matrices."""
        return np.diag(self.kp), np.diag(self.ki), np.diag(self.kd)


class PidOutput(NamedTuple):
    """Result of one PID update: 3 entries each, numpy arrays (:class:`WheelVelocityPid`) or
    tuples of floats (:class:`ScalarWheelVelocityPid`)."""

    torque: Array
    """Wheel torques to apply (N m), saturated."""
    error: Array
    """Omega~ = measured - reference (rad/s)."""
    integral: Array
    """theta~ after this update (rad)."""
    derivative: Array
    """Filtered rate of the measured wheel speeds used by the D term (rad/s^2)."""
    saturated: NDArray[np.bool_]
    """True where the law asked for more than the limit (before or after the anti-windup hold)."""


def reference_from_world(params: BaseParameters, phi: float, qdot_ref: ArrayLike) -> Array:
    r"""Wheel-rate reference for a fixed-frame command: :math:`\Omega_r^* = G(q)^T \dot q^*` (rad/s), (3)."""
    return world_to_wheel_rates(params, float(phi), as_vector(qdot_ref, 'qdot_ref', 3))  # (3), Sec. IV


def reference_from_chassis(params: BaseParameters, eta_ref: ArrayLike) -> Array:
    r"""Wheel-rate reference for a chassis-frame command (``cmd_vel``): :math:`\Omega_r^* = E\eta^*` (rad/s), (1)-(2)."""
    return chassis_to_wheel_rates(params, as_vector(eta_ref, 'eta_ref', 3))  # (1), (2), Sec. IV


class _SampledPid:
    r"""Settings and state of the sampled wheel PID, shared by its numpy and its float form.

    The state is kept as tuples of 3 floats: :math:`\theta` (``integral``), :math:`d`
    (``derivative``) and the previous measurement (None before the first update). With
    ``anti_windup`` the integral is bounded by construction, :math:`|K_{I,i}\theta_i| \le`
    ``torque_limit``:sub:`i` (what the saturated torque can use; no bound while the limit is inf).
    """

    def __init__(
        self,
        gains: PidGains,
        *,
        torque_limit: float | ArrayLike = math.inf,
        anti_windup: bool = True,
        derivative_time_constant: float = 0.0,
    ) -> None:
        if not isinstance(gains, PidGains):
            raise ParameterError('gains', gains, 'must be a PidGains')
        tf = derivative_time_constant
        if isinstance(tf, bool) or not isinstance(tf, numbers.Real) or not (math.isfinite(tf) and tf >= 0.0):
            raise ParameterError('derivative_time_constant', tf, 'must be a finite number >= 0 (s)')
        self._gains = gains
        self._anti_windup = bool(anti_windup)
        self._time_constant = float(tf)
        self.reset()
        self.set_torque_limit(torque_limit)

    @property
    def gains(self) -> PidGains:
        """The current gains."""
        return self._gains

    @property
    def torque_limit(self) -> Array:
        """Torque limit per wheel (N m), shape (3,)."""
        return np.array(self._limit)

    @property
    def integral(self) -> Array:
        """theta~, the integral of the velocity error (rad), shape (3,)."""
        return np.array(self._integral)

    def set_torque_limit(self, torque_limit: float | ArrayLike) -> None:
        """Change the torque limit per wheel (N m, scalar or 3 values, > 0, inf for none); the integral
        is clipped to the new bound |K_I theta~| <= limit."""
        limit_value = torque_limit.tolist() if isinstance(torque_limit, np.ndarray) else torque_limit
        self._limit = _positive_triple('torque_limit', limit_value, allow_inf=True)
        self._derive_constants()

    def set_gains(self, gains: PidGains) -> None:
        """Switch gains without a jump of the integral term: theta~ *= K_I,old / K_I,new."""
        if not isinstance(gains, PidGains):
            raise ParameterError('gains', gains, 'must be a PidGains')
        old, new = self._gains.ki, gains.ki
        self._integral = tuple(theta * k_old / k_new for theta, k_old, k_new in zip(self._integral, old, new))
        self._gains = gains
        self._derive_constants()

    def reset(self) -> None:
        """Forget the integral, the derivative filter and the previous measurement."""
        self._integral: Triple = (0.0, 0.0, 0.0)
        self._derivative: Triple = (0.0, 0.0, 0.0)
        self._previous: Triple | None = None

    @property
    def state(self) -> PidState:
        """(integral, derivative, previous measurement): what :meth:`restore` puts back."""
        return self._integral, self._derivative, self._previous

    def restore(self, state: PidState) -> None:
        """Put back a :attr:`state` taken under the current gains and limit (an update to redo)."""
        self._integral, self._derivative, self._previous = state

    def forget_previous_sample(self) -> None:
        """Drop the previous measurement: the next update's difference quotient is 0 (as at the first
        sample), for a gap after which it would mean nothing (a stall)."""
        self._previous = None

    def _derive_constants(self) -> None:
        """What the law takes from the gains and the limit (the integral bound limit / K_I with
        anti-windup, and -K_P, K_I, K_D, limit, bound, -limit, -bound in one tuple for the float form), and
        the held integral clipped to that bound."""
        g = self._gains
        self._bound = tuple(limit / ki if self._anti_windup else math.inf for limit, ki in zip(self._limit, g.ki))
        self._integral = tuple(min(max(theta, -b), b) for theta, b in zip(self._integral, self._bound))
        self._constants = (*(-k for k in g.kp), *g.ki, *g.kd, *self._limit, *self._bound,
                           *(-limit for limit in self._limit), *(-b for b in self._bound))


class WheelVelocityPid(_SampledPid):
    r"""Sampled wheel-velocity PID of Sec. IV with saturation, anti-windup and a filtered D term.

    One :meth:`update` with measured rates :math:`\Omega_k`, reference :math:`\Omega^*_k`
    and step :math:`\Delta t` computes

    .. math::

        e_k &= \Omega_k - \Omega^*_k, \qquad
        \theta_k = \mathrm{clip}\big(\theta_{k-1} + e_k \Delta t,\; \pm\tau_{max} / K_I\big)
        \text{ (anti-windup)} \\
        d_k &= d_{k-1} + \frac{\Delta t}{T_f + \Delta t}\Big(\frac{\Omega_k - \Omega_{k-1}}{\Delta t}
               - d_{k-1}\Big), \qquad d_0 = 0 \\
        \tau_k &= \mathrm{sat}\big(-K_P e_k - K_I \theta_k - K_D d_k\big)

    - Derivative on the measurement: :math:`d` estimates :math:`\dot\Omega_r`, which equals
      :math:`\dot{\tilde\Omega}_r` for a constant reference and gives no kick on reference
      steps. :math:`T_f` (``derivative_time_constant``, s) is a backward-Euler first-order
      low-pass; 0 leaves the difference quotient unfiltered. The first update (and the first after
      :meth:`forget_previous_sample`) has no previous sample and uses a difference quotient of 0.
    - Saturation: each torque is clipped to :math:`\pm` ``torque_limit`` (N m, scalar or 3).
    - Anti-windup (``anti_windup=True``, conditional integration): for a wheel whose
      unsaturated torque is beyond the limit, the step's integration is skipped when it would
      push that torque further out (:math:`e_k` and the torque of opposite signs); it
      proceeds when it brings the torque back; and :math:`|K_I\theta|` never exceeds the torque
      limit (a larger integral term could not act). Without the option :math:`\theta` is not
      bounded (it is finite for bounded rates and steps).
    - Bumpless gain change: :meth:`set_gains` rescales :math:`\theta` so that
      :math:`K_I\theta` is unchanged; the P and D terms change by the gain change times the
      current error and rate (nothing at a steady state).

    This is the readable numpy form; :class:`ScalarWheelVelocityPid` is the same law in float
    arithmetic, bit for bit, for the control loop.
    """

    def _law(self, error: Array, integral: Array, derivative: Array) -> Array:
        g = self._gains
        return -np.asarray(g.kp) * error - np.asarray(g.ki) * integral - np.asarray(g.kd) * derivative  # Sec. IV

    def update(self, measured_rates: ArrayLike, reference_rates: ArrayLike, dt: float) -> PidOutput:
        """Advance one sample of ``dt`` seconds; rates in rad/s, shape (3,)."""
        measured = as_vector(measured_rates, 'measured_rates', 3)
        reference = as_vector(reference_rates, 'reference_rates', 3)
        if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not (math.isfinite(dt) and dt > 0.0):
            raise InputError('dt', f'{dt!r} must be a finite number > 0 (s)')
        limit, bound = np.array(self._limit), np.array(self._bound)
        held, filtered = np.array(self._integral), np.array(self._derivative)
        error = measured - reference
        raw = np.zeros(3) if self._previous is None else (measured - np.array(self._previous)) / dt
        derivative = filtered + dt / (self._time_constant + dt) * (raw - filtered)
        integral = np.clip(held + error * dt, -bound, bound)
        unsaturated = self._law(error, integral, derivative)
        saturated = np.abs(unsaturated) > limit
        if self._anti_windup:
            integral = np.where(saturated & (unsaturated * error < 0.0), held, integral)
            unsaturated = self._law(error, integral, derivative)
            saturated |= np.abs(unsaturated) > limit
        torque = np.clip(unsaturated, -limit, limit)
        self._integral, self._derivative = tuple(integral.tolist()), tuple(derivative.tolist())
        self._previous = tuple(measured.tolist())
        return PidOutput(torque, error, integral, derivative, saturated)


class ScalarWheelVelocityPid(_SampledPid):
    r"""The law of :class:`WheelVelocityPid` in float arithmetic: the same floats, bit for bit.

    Each operation is the one numpy does elementwise, in the same order, so the torques equal the
    numpy form's exactly (the tests check it over random states, saturation and anti-windup). No
    validation: :meth:`update` is the hot path of the control loop and takes 3 finite floats per
    argument, as its caller (``WheelController.step``) ensures once at its boundary.
    """

    def update(self, measured: Triple, reference: Triple, dt: float) -> PidOutput:
        """Advance one sample of ``dt`` (s, > 0) with the measured rates and the reference (rad/s)."""
        m1, m2, m3 = measured
        r1, r2, r3 = reference
        e1, e2, e3 = m1 - r1, m2 - r2, m3 - r3
        d1, d2, d3 = self._derivative
        gain = dt / (self._time_constant + dt)
        previous = self._previous
        if previous is None:  # difference quotient 0
            d1, d2, d3 = d1 + gain * (0.0 - d1), d2 + gain * (0.0 - d2), d3 + gain * (0.0 - d3)
        else:
            p1, p2, p3 = previous
            d1 = d1 + gain * ((m1 - p1) / dt - d1)
            d2 = d2 + gain * ((m2 - p2) / dt - d2)
            d3 = d3 + gain * ((m3 - p3) / dt - d3)
        h1, h2, h3 = self._integral
        (n1, n2, n3, k1, k2, k3, c1, c2, c3, l1, l2, l3, b1, b2, b3,
         nl1, nl2, nl3, nb1, nb2, nb3) = self._constants
        # clip(x, -b, b) as comparisons (cheaper than min and max calls here; NaN stays NaN, as in np.clip)
        i1, i2, i3 = h1 + e1 * dt, h2 + e2 * dt, h3 + e3 * dt  # the integral bound |K_I theta~| <= limit
        i1 = b1 if i1 > b1 else nb1 if i1 < nb1 else i1
        i2 = b2 if i2 > b2 else nb2 if i2 < nb2 else i2
        i3 = b3 if i3 > b3 else nb3 if i3 < nb3 else i3
        u1, u2, u3 = n1 * e1 - k1 * i1 - c1 * d1, n2 * e2 - k2 * i2 - c2 * d2, n3 * e3 - k3 * i3 - c3 * d3  # Sec. IV
        s1, s2, s3 = u1 > l1 or u1 < nl1, u2 > l2 or u2 < nl2, u3 > l3 or u3 < nl3
        if self._anti_windup:  # hold where the integration deepens the saturation (stays saturated)
            if s1 and u1 * e1 < 0.0:
                i1 = h1
                u1 = n1 * e1 - k1 * i1 - c1 * d1
            if s2 and u2 * e2 < 0.0:
                i2 = h2
                u2 = n2 * e2 - k2 * i2 - c2 * d2
            if s3 and u3 * e3 < 0.0:
                i3 = h3
                u3 = n3 * e3 - k3 * i3 - c3 * d3
        integral, derivative = (i1, i2, i3), (d1, d2, d3)
        self._integral, self._derivative, self._previous = integral, derivative, measured
        torque = (l1 if u1 > l1 else nl1 if u1 < nl1 else u1, l2 if u2 > l2 else nl2 if u2 < nl2 else u2,
                  l3 if u3 > l3 else nl3 if u3 < nl3 else u3)
        return PidOutput(torque, (e1, e2, e3), integral, derivative, (s1, s2, s3))


def lyapunov(params: BaseParameters, gains: PidGains, theta_err: ArrayLike, omega_err: ArrayLike, p: ArrayLike) -> float:
    r"""Lyapunov candidate of Sec. IV (J).

    .. math:: V = \tfrac12 \tilde\theta_r^T K_I \tilde\theta_r + \tfrac12 \tilde\Omega_r^T K_D \tilde\Omega_r
              + \tfrac12 \tilde p^T M^{-1} \tilde p

    Parameters
    ----------
    theta_err : array_like, shape (3,)
        theta~, integral of the wheel-rate error (rad).
    omega_err : array_like, shape (3,)
        Omega~, wheel-rate error (rad/s).
    p : array_like, shape (3,)
        ptilde = M qdot, generalized momentum (kg m/s, kg m/s, kg m^2/s).
    """
    theta = as_vector(theta_err, 'theta_err', 3)
    omega = as_vector(omega_err, 'omega_err', 3)
    p = as_vector(p, 'p', 3)
    kinetic = p @ np.linalg.solve(mass_matrix(params), p)
    return 0.5 * float(theta @ (np.asarray(gains.ki) * theta) + omega @ (np.asarray(gains.kd) * omega) + kinetic)  # Sec. IV


def lyapunov_rate(params: BaseParameters, gains: PidGains, omega_err: ArrayLike) -> float:
    r"""dV/dt of the continuous closed loop with :math:`\Omega_r^* = 0`, :math:`h_e = 0` (W).

    .. math:: \dot V = -\tilde\Omega_r^T K_P \tilde\Omega_r - b\,\tilde\Omega_r^T \tilde\Omega_r \le 0
    """
    omega = as_vector(omega_err, 'omega_err', 3)
    return -float(omega @ ((np.asarray(gains.kp) + params.wheel_friction) * omega))  # Sec. IV, plus friction


def closed_loop_derivative(
    params: BaseParameters, gains: PidGains, state: ArrayLike, h_e: ArrayLike | None = None
) -> Array:
    r"""Right-hand side of the continuous, unsaturated closed loop with :math:`\Omega_r^* = 0`.

    The D term needs :math:`\dot\Omega_r = G^T\ddot q + \dot G^T \dot q`, so the loop is
    implicit in :math:`\ddot q`; moving :math:`K_D G^T \ddot q` to the left adds :math:`K_D`
    as wheel inertia:

    .. math::

        (M + G K_D G^T)\,\ddot q = -C\dot q
            + G\big(-K_P \Omega_r - K_I\tilde\theta_r - K_D \dot G^T \dot q - b\,\Omega_r\big) + h_e,
        \qquad \dot{\tilde\theta}_r = \Omega_r = G^T \dot q

    Parameters
    ----------
    state : array_like, shape (9,)
        [q (m, m, rad), qdot (m/s, m/s, rad/s), theta~ (rad)].
    h_e : array_like, shape (3,), optional
        External wrench in the fixed frame (N, N, N m); zero by default.

    Returns
    -------
    ndarray, shape (9,)
        [qdot, qddot, Omega_r]. For ``scipy.integrate.solve_ivp`` wrap it as
        ``lambda t, x: closed_loop_derivative(params, gains, x)``.
    """
    state = as_vector(state, 'state', 9)
    h_e = np.zeros(3) if h_e is None else as_vector(h_e, 'h_e', 3)
    phi, qdot, theta = state[2], state[3:6], state[6:9]
    G = input_matrix(params, phi)
    G_dot = input_matrix_rate(params, phi, qdot[2])
    K_P, K_I, K_D = gains.matrices()
    omega = G.T @ qdot  # (3)
    lhs = mass_matrix(params) + G @ K_D @ G.T  # (7) with the D term of Sec. IV, Omegadot from (6)
    wheel_torque = -K_P @ omega - K_I @ theta - K_D @ (G_dot.T @ qdot) - params.wheel_friction * omega  # Sec. IV
    rhs = -coriolis_matrix(params, qdot[2]) @ qdot + G @ wheel_torque + h_e  # (7)
    return np.concatenate([qdot, np.linalg.solve(lhs, rhs), omega])
