r"""Least-squares identification of m_b, I_b, J_r and b from recorded torques and velocities.

With the geometry (r, L) known, the equations of motion are linear in the inertial and friction
parameters: Newton's balance (5)-(7) with M and C of Sec. III (8) (erratum:
:math:`M_{33} = I_b + 3 J_r L^2/r^2`) and the simulator's wheel friction :math:`-b\,\Omega_r`
(``omnibase_model.newton``), :math:`b\,G G^T = b\,\mathrm{diag}(k', k', 3L^2/r^2)`,
:math:`k = k' J_r`, :math:`k' = 3/(2r^2)`:

.. math::
    (m_b + k)\,\ddot x + k\,\dot\varphi\,\dot y + k' b\,\dot x = (G\tau)_x, \qquad
    (m_b + k)\,\ddot y - k\,\dot\varphi\,\dot x + k' b\,\dot y = (G\tau)_y

    (I_b + 3 J_r L^2/r^2)\,\ddot\varphi + b\,\tfrac{L}{r}\textstyle\sum_i \Omega_{r,i}
        = \tfrac{L}{r}\textstyle\sum_i \tau_i

This module does not differentiate the recorded velocities: it uses the **momentum balance over
windows**, the rows integrated from a window's first sample time to its last:

.. math::
    m_b\,\Delta\dot x + J_r k'\Big(\Delta\dot x + \int\dot\varphi\,\dot y\Big) + b\,k'\,\Delta x
        = \int (G\tau)_x

    m_b\,\Delta\dot y + J_r k'\Big(\Delta\dot y - \int\dot\varphi\,\dot x\Big) + b\,k'\,\Delta y
        = \int (G\tau)_y

    I_b\,\Delta\dot\varphi + J_r \tfrac{3L^2}{r^2}\Delta\dot\varphi
        + b\,\tfrac{L}{r}\textstyle\sum_i \Delta\theta_{r,i} = \tfrac{L}{r}\int\textstyle\sum_i\tau_i

with :math:`\dot q = R^T\eta` (1) from the odometry twist, :math:`\Delta x, \Delta y` from the
odometry pose and :math:`\Delta\theta_r` from the wheel angles (the trapezoid rule on the wheel
rates without them); for another wheel layout (Sec. II with ``first_wheel_angle``,
``wheel_axis_directions``) the sums are :math:`(E^T\Delta\theta_r)_3` and :math:`(E^T\tau)_3`, and
:math:`E^T E` is the same.  The planar rows are taken in the fixed frame on purpose: there m_b multiplies
only a velocity change, and the one product integral, :math:`\int\dot\varphi\,\dot q` (trapezoid
rule), is weighted by the small k; in the chassis frame m_b would multiply
:math:`\int\omega\times v`, whose quadrature error at 100 Hz biased J_r by 0.1 %.  The torque
recorded at :math:`t_k` (``joint_states`` effort, the simulator's convention) is the torque held
over :math:`(t_{k-1}, t_k]`; :math:`\int G\tau` rotates it with :math:`\int R(\varphi)^T dt`,
:math:`\varphi` the cubic Hermite interpolant of the recorded yaw and yaw rate, by 3-point
Gauss-Legendre.  The rows are scaled to wheel-torque impulses (N m s: the planar rows by
:math:`r/\sqrt{3/2}`, the yaw row by :math:`r/(\sqrt3 L)`), so that equal torque noise on the
wheels weighs them equally, and the columns to unit norm before the solve; the condition number
is that of the scaled problem.

Encoders make the velocities coarse: a driver's rate is a difference of counts over one sample
interval.  With ``smoothing`` each window's equation is averaged over the windows shifted by up to
that long (both sides alike, so nothing is approximated): the velocities at a window's ends become
means over the shifts, and a mean of count differences is one difference over the whole span.  With
a 4096-count encoder, 0.01 rad/s of noise and 5 ms of delay, J_r came out 14 % off without and 0.4 %
off with 0.1 s (the identify scenario, hardware-like).

Only spinning while translating separates m_b from k (the Coriolis term :math:`k\dot\varphi\dot q`);
only changes of the yaw rate give I_b.  :func:`identify` refuses a record that cannot identify a
parameter with one :class:`IdentificationError` naming the motion that is missing.

:func:`resimulate` integrates the recorded torques open loop with
:class:`omnibase_model.MidpointIntegrator` from the first recorded state, for the fit quality.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from omnibase_model import BaseParameters, MidpointIntegrator, momentum_from_twist, world_to_chassis
from omnibase_model.kinematics import wheel_matrix

from .errors import BagError

__all__ = ['PARAMETER_NAMES', 'Estimate', 'IdentificationError', 'MotionRecord', 'Resimulation', 'identify',
           'regression', 'resimulate']

Array = NDArray[np.float64]

PARAMETER_NAMES = ('base_mass', 'base_inertia', 'wheel_inertia', 'wheel_friction')
"""The identified fields of :class:`omnibase_model.BaseParameters`, in the order of the unknowns."""

MIN_WINDOWS = 10
"""Fewest windows (of three equations each) for four unknowns and a meaningful standard error."""
GAP_FACTOR = 1.5
"""A sample interval longer than this many median intervals is a gap."""
MIN_SPEED = 0.02
"""m/s: below this planar speed the base is not translating."""
MIN_YAW_RATE = 0.1
"""rad/s: below this yaw rate the base is not spinning."""
MIN_SEPARATION = 1e-3
r"""Smallest sine of the angle between a scaled column and the span of the others (the parameter's
share of the data that no other parameter explains); below it the parameter is not identified."""
_MISSING_MOTION = {
    'base_mass': 'translation while spinning (the Coriolis term k phidot qdot separates m_b from k)',
    'base_inertia': 'changes of the yaw rate',
    'wheel_inertia': 'translation while spinning, and changes of the yaw rate',
    'wheel_friction': 'wheel motion at varying speeds',
}


class IdentificationError(BagError):
    """A recording that cannot identify a parameter; the message is one line naming what is missing."""


@dataclass(frozen=True)
class MotionRecord:
    """Synchronous samples of one run (SI units); row k of every array is stamped ``t[k]``.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s), increasing.
    pose : ndarray, shape (n, 3)
        [x, y, yaw] in the fixed frame (m, m, rad), yaw unwrapped (continuous).
    twist : ndarray, shape (n, 3)
        Chassis velocity eta = [vx, vy, wz] (m/s, m/s, rad/s).
    wheel_rates : ndarray, shape (n, 3)
        Omega_r (rad/s).
    wheel_angles : ndarray, shape (n, 3) or None
        theta_r (rad), unwrapped; None when not recorded.
    torque : ndarray, shape (n, 3)
        Wheel torques (N m); row k is the torque held over (t[k-1], t[k]] (row 0 is not used).
    """

    t: Array
    pose: Array
    twist: Array
    wheel_rates: Array
    wheel_angles: Array | None
    torque: Array

    @property
    def duration(self) -> float:
        """Recorded time span (s)."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0


class Estimate(NamedTuple):
    """Result of :func:`identify`; arrays in the order of :data:`PARAMETER_NAMES`."""

    values: Array
    """m_b (kg), I_b (kg m^2), J_r (kg m^2), b (N m s/rad)."""
    standard_errors: Array
    """Standard errors from the residuals, same units."""
    condition_number: float
    """Of the column-scaled regressor."""
    separation: Array
    """Per parameter, the sine of the angle between its scaled column and the others' span, in [0, 1]."""
    residual_rms: float
    """RMS of the scaled equation residuals (N m s)."""
    windows: int
    window: float
    """Window length (s)."""


class Resimulation(NamedTuple):
    """The model driven open loop by the recorded torques, at the sample times."""

    pose: Array
    """[x, y, yaw], shape (n, 3)."""
    twist: Array
    """eta, shape (n, 3)."""


def _check_samples(record: MotionRecord, window: float) -> int:
    """Check timing and excitation (IdentificationError); return the samples per window."""
    n = len(record.t)
    steps = np.diff(record.t)
    if n < 3 or not np.all(steps > 0.0):
        raise IdentificationError(f'too short or out of order: {n} samples; record at least '
                                  f'{MIN_WINDOWS * window:g} s of driving')
    median = float(np.median(steps))
    gap = int(np.argmax(steps))
    if steps[gap] > GAP_FACTOR * median:
        raise IdentificationError(f'gap of {steps[gap]:.3f} s after t = {record.t[gap]:.3f} s (samples every '
                                  f'{median:.4f} s otherwise); record without gaps or cut the bag there')
    per_window = max(1, round(window / median))
    windows = (n - 1) // per_window
    if windows < MIN_WINDOWS:
        raise IdentificationError(f'too short: {record.duration:.2f} s give {windows} windows of {window:g} s; '
                                  f'record at least {MIN_WINDOWS * window:g} s of driving')
    if not np.any(record.torque[1:]):
        raise IdentificationError('no torque: every recorded wheel torque is zero; record while the motors drive')
    speed = np.hypot(record.twist[:, 0], record.twist[:, 1])
    yaw_rate = np.abs(record.twist[:, 2])
    if speed.max() < MIN_SPEED:
        raise IdentificationError(f'no translation: the planar speed stays below {MIN_SPEED} m/s, so m_b and '
                                  'J_r cannot be identified; drive in vx and vy')
    if yaw_rate.max() < MIN_YAW_RATE:
        raise IdentificationError(f'no spin: the yaw rate stays below {MIN_YAW_RATE} rad/s, so m_b and the wheel '
                                  'inertia k = 3 J_r / (2 r^2) cannot be told apart and I_b is unseen; '
                                  'spin while translating')
    if not np.any((speed >= MIN_SPEED) & (yaw_rate >= MIN_YAW_RATE)):
        raise IdentificationError('no spin while translating: the base spins and translates only at different '
                                  'times, so m_b and k = 3 J_r / (2 r^2) cannot be told apart; spin while '
                                  'translating')
    return per_window


_GAUSS_NODES = (0.5 - 0.5 * math.sqrt(0.6), 0.5, 0.5 + 0.5 * math.sqrt(0.6))
_GAUSS_WEIGHTS = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)


def _rotation_integrals(t: Array, phi: Array, w: Array) -> tuple[Array, Array]:
    r"""Per sample interval, :math:`\int \cos\varphi\,dt` and :math:`\int \sin\varphi\,dt`.

    :math:`\varphi` is the cubic Hermite interpolant of the recorded yaw and yaw rate (exact for
    the quadratic yaw of a held torque without friction), integrated by 3-point Gauss-Legendre.
    """
    h = np.diff(t)
    cos_sum, sin_sum = np.zeros_like(h), np.zeros_like(h)
    for s, weight in zip(_GAUSS_NODES, _GAUSS_WEIGHTS):
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        angle = h00 * phi[:-1] + h10 * h * w[:-1] + h01 * phi[1:] + h11 * h * w[1:]
        cos_sum += weight * np.cos(angle)
        sin_sum += weight * np.sin(angle)
    return h * cos_sum, h * sin_sum


def regression(record: MotionRecord, geometry: BaseParameters, per_window: int,
               shifts: int = 1) -> tuple[Array, Array]:
    """The scaled momentum-balance equations (module docstring): regressor (3 w, 4) and right side (3 w,).

    With ``shifts`` K > 1 each equation is the mean of the balances over K windows shifted by one
    sample each (both sides box-filtered alike, so the equations stay exact): a velocity at a window's
    end becomes the mean of K consecutive ones, and velocities that are differences of encoder counts
    telescope to one difference over K intervals, K times finer than a count over one interval.
    """
    r, L = geometry.wheel_radius, geometry.base_radius
    E = wheel_matrix(geometry)  # E^T E = diag(3/(2 r^2), 3/(2 r^2), 3 L^2/r^2) for any layout of Sec. II
    t, (x, y, phi), (vx, vy, w) = record.t, record.pose.T, record.twist.T
    h = np.diff(t)
    windows = (len(t) - shifts) // per_window
    xdot, ydot = np.cos(phi) * vx - np.sin(phi) * vy, np.sin(phi) * vx + np.cos(phi) * vy  # qdot = R^T eta (1)
    force = record.torque[1:] @ E  # rows (E^T tau)^T, chassis frame, held over (t_{k-1}, t_k]
    cos_int, sin_int = _rotation_integrals(t, phi, w)
    k_unit, yaw_unit = 1.5 / r**2, 3.0 * L**2 / r**2  # k / J_r, (3 J_r L^2 / r^2) / J_r of (8)
    planar_scale, yaw_scale = r / math.sqrt(1.5), r / (math.sqrt(3.0) * L)
    sums = {name: np.concatenate([[0.0], np.cumsum(per_interval)]) for name, per_interval in (
        ('impulse_x', cos_int * force[:, 0] - sin_int * force[:, 1]),  # int G tau (4), (7)
        ('impulse_y', sin_int * force[:, 0] + cos_int * force[:, 1]),
        ('impulse_w', h * force[:, 2]),
        ('w_ydot', 0.5 * h * (w * ydot)[1:] + 0.5 * h * (w * ydot)[:-1]),  # trapezoid rule per sample interval
        ('w_xdot', 0.5 * h * (w * xdot)[1:] + 0.5 * h * (w * xdot)[:-1]),
        ('turned', 0.5 * h * ((record.wheel_rates[1:] + record.wheel_rates[:-1]) @ E[:, 2])))}
    if record.wheel_angles is not None:
        sums['turned'] = record.wheel_angles @ E[:, 2]  # (E^T Delta theta_r)_3 from the angles themselves
    values = {'xdot': xdot, 'ydot': ydot, 'w': w, 'x': x, 'y': y, **sums}

    def change(name: str) -> Array:  # over each window, box-filtered over the shifts
        edges = np.arange(windows + 1) * per_window
        return np.mean([np.diff(values[name][edges + shift]) for shift in range(shifts)], axis=0)

    dxdot, dydot, dw = change('xdot'), change('ydot'), change('w')
    zero = np.zeros_like(dw)
    rows_x = np.column_stack([dxdot, zero, k_unit * (dxdot + change('w_ydot')), k_unit * change('x')]) * planar_scale
    rows_y = np.column_stack([dydot, zero, k_unit * (dydot - change('w_xdot')), k_unit * change('y')]) * planar_scale
    rows_w = np.column_stack([zero, dw, yaw_unit * dw, change('turned')]) * yaw_scale
    matrix = np.vstack([rows_x, rows_y, rows_w])
    rhs = np.concatenate([change('impulse_x') * planar_scale, change('impulse_y') * planar_scale,
                          change('impulse_w') * yaw_scale])
    return matrix, rhs


def identify(record: MotionRecord, geometry: BaseParameters, window: float = 0.2,
             smoothing: float = 0.0) -> Estimate:
    """Estimate m_b, I_b, J_r and b by linear least squares on the windowed momentum balance.

    Parameters
    ----------
    record : MotionRecord
    geometry : BaseParameters
        r, L and the wheel layout (known); its inertias and friction are not used.
    window : float
        Window length (s), rounded to whole sample intervals.
    smoothing : float
        Box filter of the balances (s, rounded to whole samples, at most ``window``; 0 = none): see
        :func:`regression`.

    Raises
    ------
    IdentificationError
        The record is too short, has gaps, no torque, or lacks a motion a parameter needs.
    """
    per_window = _check_samples(record, window)
    shifts = min(per_window, max(1, round(smoothing / float(np.median(np.diff(record.t))))))
    matrix, rhs = regression(record, geometry, per_window, shifts)
    norms = np.linalg.norm(matrix, axis=0)
    scaled = matrix / np.where(norms > 0.0, norms, 1.0)
    singular = np.linalg.svd(scaled, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0.0 else math.inf
    inverse = np.linalg.pinv(scaled.T @ scaled)
    separation = 1.0 / np.sqrt(np.maximum(np.diag(inverse), 1.0))
    separation[norms == 0.0] = 0.0
    for name, share in zip(PARAMETER_NAMES, separation):
        if share < MIN_SEPARATION:
            raise IdentificationError(f'{name} is not identified: the motion does not tell it apart from the '
                                      f'others (condition number {condition:.3g}); record {_MISSING_MOTION[name]}')
    solution, *_ = np.linalg.lstsq(scaled, rhs, rcond=None)
    residual = rhs - scaled @ solution
    dof = max(len(rhs) - len(solution), 1)
    variance = float(residual @ residual) / dof
    return Estimate(
        values=solution / norms,
        standard_errors=np.sqrt(variance * np.diag(inverse)) / norms,
        condition_number=condition,
        separation=separation,
        residual_rms=float(np.sqrt(np.mean(residual**2))),
        windows=len(rhs) // 3,
        window=per_window * float(np.median(np.diff(record.t))),
    )


def resimulate(record: MotionRecord, params: BaseParameters, steps_per_interval: int) -> Resimulation:
    """Integrate the recorded torques open loop from the first recorded state (no external wrench).

    Each sample interval is split into ``steps_per_interval`` midpoint steps (the simulator's
    physics steps per state message reproduce it to round-off).
    """
    integrators: dict[int, MidpointIntegrator] = {}
    x0, y0, phi0 = record.pose[0]
    momentum = momentum_from_twist(params, phi0, record.twist[0])  # ptilde (19), (1)
    state = [x0, y0, phi0, *momentum.tolist(), 0.0, 0.0, 0.0]
    states = [state[:6]]
    stamps_ns = np.round(record.t * 1e9).astype(np.int64)
    for k in range(1, len(record.t)):
        interval = int(stamps_ns[k] - stamps_ns[k - 1])
        integrator = integrators.get(interval)
        if integrator is None:
            integrator = integrators[interval] = MidpointIntegrator(params, interval * 1e-9 / steps_per_interval)
        u = [0.0, 0.0, 0.0, *record.torque[k].tolist()]  # held over (t_{k-1}, t_k]
        for _ in range(steps_per_interval):
            integrator.step(state, u)
        states.append(state[:6])
    states = np.array(states)
    qdot = states[:, 3:] / np.array(params.mass_matrix_diagonal)  # qdot = M^-1 ptilde (20)
    return Resimulation(states[:, :3], world_to_chassis(states[:, 2], qdot))  # eta = R qdot (1)
