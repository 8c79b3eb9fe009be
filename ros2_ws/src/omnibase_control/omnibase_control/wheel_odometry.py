r"""Odometry from the wheels: the pose and twist of the base from joint feedback, without ROS.

The chassis twist is :math:`\eta = E^{-1}\Omega_r` ((1)-(2)). From wheel *positions* (encoder
angles) the increments :math:`\Delta\theta_r` of an interval give the chassis displacement in the
chassis frame, :math:`\delta = E^{-1}\Delta\theta_r` (exactly the interval's twist times dt when
the twist is constant over it), and the pose moves along the SE(2) exponential of that
displacement:

.. math::
    \varphi_{k+1} = \varphi_k + \delta_\varphi, \qquad
    \begin{bmatrix} x \\ y \end{bmatrix}_{k+1} = \begin{bmatrix} x \\ y \end{bmatrix}_k
        + R(\varphi_k)^T V(\delta_\varphi) \begin{bmatrix} \delta_x \\ \delta_y \end{bmatrix}, \qquad
    V(a) = \begin{bmatrix} \sin a / a & -(1 - \cos a)/a \\ (1 - \cos a)/a & \sin a / a \end{bmatrix}

(the series of V below 0.01 rad). From wheel *velocities* the interval's displacement is the
trapezoid :math:`\delta = \tfrac{\Delta t}{2} E^{-1}(\Omega_{r,k} + \Omega_{r,k+1})`, moved along
the same exponential.

Error order: exact (to round-off) when the chassis twist is constant over each interval, e.g.
piecewise-constant wheel rates; otherwise the exponential of the interval's mean twist is a
second-order method, local error O(dt^3) and O(dt^2) over a run, from positions as from
velocities (whose samples' own noise and delay add to it). Every operation is an IEEE basic
operation and the sines come from :func:`omnibase_model.trigonometry.sin_cos`, so the odometry of
a recorded run replays to the same bits anywhere.

An interval is skipped (the pose kept, the sample taken as the new start) when its stamps do
not increase or when a wheel would have turned faster than ``max_rate``: a jump of an encoder, not
a motion; a sample with non-finite angles is not taken at all. :meth:`WheelOdometry.update` says why.
"""
from __future__ import annotations

from typing import NamedTuple

from omnibase_model.base_parameters import BaseParameters
from omnibase_model.derived_constants import DerivedConstants
from omnibase_model.trigonometry import Heading, heading, sin_cos

__all__ = ['OdometryPose', 'WheelOdometry']

Triple = tuple[float, float, float]
_SERIES = 0.01  # rad: below this |delta phi|, V from its series (1 - cos a loses digits there)
_ZERO: Triple = (0.0, 0.0, 0.0)


class OdometryPose(NamedTuple):
    """The odometry at one stamp: pose in the fixed frame (yaw unwrapped), twist in the chassis frame."""

    stamp_ns: int
    x: float
    y: float
    yaw: float
    heading: Heading
    """(cos yaw, sin yaw)."""
    twist: Triple
    """eta (m/s, m/s, rad/s): the interval's mean from positions, the sample's own from velocities."""


class WheelOdometry:
    """Dead reckoning of the base from its wheels (see the module docstring).

    Parameters
    ----------
    params : BaseParameters
        r, L and the wheel layout (E^-1).
    from_positions : bool
        Integrate the wheel-angle increments (True) or the wheel rates (False).
    max_rate : float
        Largest believable wheel rate (rad/s): a larger increment over an interval is a jump.
    """

    def __init__(self, params: BaseParameters, from_positions: bool, max_rate: float) -> None:
        self.from_positions = from_positions
        self.max_rate = max_rate
        self._inverse = DerivedConstants.of(params).inverse_rows
        self._last: tuple[int, Triple, Triple] | None = None  # stamp, positions, rates of the last sample
        self.reset()

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        """Put the base at (x, y, yaw) in the fixed frame; the next interval starts from the last sample."""
        self._x, self._y, self._yaw, self._heading = x, y, yaw, heading(yaw)
        self._twist = _ZERO
        self._stamp = self._last[0] if self._last is not None else 0

    @property
    def pose(self) -> OdometryPose:
        """The odometry after the last sample taken."""
        return OdometryPose(self._stamp, self._x, self._y, self._yaw, self._heading, self._twist)

    def _chassis(self, w1: float, w2: float, w3: float) -> Triple:
        """E^-1 [w1, w2, w3] (1)."""
        (a, b, c), (d, e, f), (g, h, i) = self._inverse
        return (w1 * a + w2 * b) + w3 * c, (w1 * d + w2 * e) + w3 * f, (w1 * g + w2 * h) + w3 * i

    def update(self, stamp_ns: int, positions: Triple, rates: Triple) -> str | None:
        """Take the sample at ``stamp_ns`` (wheel angles in rad, rates in rad/s, finite); None when the
        pose moved (or this is the first sample), else why the interval was skipped."""
        p1, p2, p3 = positions
        if not (p1 - p1 == 0.0 and p2 - p2 == 0.0 and p3 - p3 == 0.0):  # NaN or Inf: not a sample to start from
            return f'joint state stamped {stamp_ns * 1e-9:.6f} s: wheel angles {list(positions)} are not finite'
        last, self._last = self._last, (stamp_ns, positions, rates)
        if last is None:
            self._stamp, self._twist = stamp_ns, (self._chassis(*rates) if not self.from_positions else _ZERO)
            return None
        stamp0, positions0, rates0 = last
        dt = (stamp_ns - stamp0) * 1e-9
        if not dt > 0.0:
            self._last = last
            return f'joint state stamped {stamp_ns * 1e-9:.6f} s, not after the last one ({stamp0 * 1e-9:.6f} s)'
        if self.from_positions:
            d1, d2, d3 = positions[0] - positions0[0], positions[1] - positions0[1], positions[2] - positions0[2]
        else:
            half = 0.5 * dt
            d1, d2, d3 = (rates0[0] + rates[0]) * half, (rates0[1] + rates[1]) * half, (rates0[2] + rates[2]) * half
        bound = self.max_rate * dt
        if not (-bound <= d1 <= bound and -bound <= d2 <= bound and -bound <= d3 <= bound):
            self._stamp, self._twist = stamp_ns, _ZERO
            return (f'wheel angles moved ({d1:.4g}, {d2:.4g}, {d3:.4g}) rad in {dt:.4g} s, faster than '
                    f'max_joint_rate = {self.max_rate:g} rad/s: interval skipped')
        dx, dy, da = self._chassis(d1, d2, d3)  # E^-1 delta theta (1)
        self._move(dx, dy, da)
        self._stamp = stamp_ns
        inverse_dt = 1.0 / dt
        self._twist = ((dx * inverse_dt, dy * inverse_dt, da * inverse_dt) if self.from_positions
                       else self._chassis(*rates))
        return None

    def _move(self, dx: float, dy: float, da: float) -> None:
        """The pose after the chassis-frame displacement (dx, dy, da) along the SE(2) exponential."""
        if -_SERIES < da < _SERIES:
            z = da * da
            along = 1.0 - z * (1.0 / 6.0 - z * (1.0 / 120.0 - z * (1.0 / 5040.0)))  # sin a / a
            across = da * (0.5 - z * (1.0 / 24.0 - z * (1.0 / 720.0 - z * (1.0 / 40320.0))))  # (1 - cos a) / a
        else:
            s, c = sin_cos(da)
            along, across = s / da, (1.0 - c) / da
        bx, by = along * dx - across * dy, across * dx + along * dy  # V(a) [dx, dy]
        c0, s0 = self._heading
        self._x += c0 * bx - s0 * by  # R(phi_k)^T (1)
        self._y += s0 * bx + c0 * by
        self._yaw += da
        self._heading = heading(self._yaw)
