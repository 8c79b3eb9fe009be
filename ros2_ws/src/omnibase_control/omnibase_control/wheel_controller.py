r"""The controller of one base without ROS: command -> limits -> Omega_r* -> PID torques, and V.

One :meth:`WheelController.step` does what the controller node does per control period:

1. takes the latest command valid at ``now`` (zero once it is older than ``command_timeout``, so the
   PID brakes the base),
2. clips its velocity and limits its acceleration, in the frame it was given in,
3. turns it into the wheel-rate reference :math:`\Omega_r^* = G(q)^T \dot q^*` (3) (for a
   chassis-frame command :math:`E\eta^*`), scaled as a whole to the wheel-speed limit,
4. runs the sampled PID law of Sec. IV (:class:`omnibase_model.pid.WheelVelocityPid`),
5. evaluates the Lyapunov function V of Sec. IV with the momentum of the measured motion.

The math comes from :mod:`omnibase_model`; this module only sequences it.
"""
from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from omnibase_model.kinematics import chassis_to_world, wheel_rates_to_chassis, world_to_chassis
from omnibase_model.newton import mass_matrix
from omnibase_model.parameters import BaseParameters
from omnibase_model.pid import PidGains, PidOutput, WheelVelocityPid, lyapunov, reference_from_chassis, reference_from_world

from .command_limits import AccelerationLimiter, CommandLimits, clip_velocity, scale_to_wheel_speed
from .commands import CHASSIS_FRAME, FIXED_FRAME, CommandBuffer, Refusal, VelocityCommand, velocity_problem

Array = NDArray[np.float64]

__all__ = ['CommandStatus', 'ControlStep', 'WheelController']


class CommandStatus(enum.Enum):
    """Where the reference of a step came from."""

    ACTIVE = 'active'
    """A command younger than the timeout."""
    NONE = 'none'
    """No command yet: zero reference."""
    TIMED_OUT = 'timed out'
    """The latest command is older than ``command_timeout``: zero reference (braking)."""
    NO_POSE = 'no pose'
    """A fixed-frame command but no pose to turn it into wheel rates: zero reference."""


class ControlStep(NamedTuple):
    """Result of one :meth:`WheelController.step`; arrays of shape (3,)."""

    command: Array
    """Chassis-frame command after every limit, eta* = E^-1 Omega_r* (m/s, m/s, rad/s)."""
    reference: Array
    """Wheel-rate reference Omega_r* (rad/s)."""
    pid: PidOutput
    """Torques, errors, integrals, filtered rates and saturation flags of the PID."""
    lyapunov: float
    """V of Sec. IV (J)."""
    lyapunov_rate: float
    """(V - V_previous) / dt (W); 0 at the first step after a reset."""
    status: CommandStatus
    wheel_speed_factor: float
    """Common factor the wheel-speed limit applied to Omega_r*, in (0, 1]."""


class WheelController:
    """Command handling, limits and the wheel PID of one base (plain floats, ``dt`` in seconds).

    Parameters
    ----------
    params : BaseParameters
        The base (r, L for the kinematics, the masses for V).
    gains : PidGains
    limits : CommandLimits
    torque_limit : float
        Saturation of each wheel torque (N m), > 0, may be inf.
    anti_windup, derivative_time_constant
        Passed to :class:`omnibase_model.pid.WheelVelocityPid`.
    command_timeout : float
        A command older than this (s) is replaced by zero.
    reject_linear_velocity, reject_angular_velocity : float
        Commands faster than this (m/s, rad/s) are refused by :meth:`submit`.
    """

    def __init__(
        self,
        params: BaseParameters,
        gains: PidGains,
        *,
        limits: CommandLimits = CommandLimits(),
        torque_limit: float = math.inf,
        anti_windup: bool = True,
        derivative_time_constant: float = 0.0,
        command_timeout: float = 0.5,
        reject_linear_velocity: float = math.inf,
        reject_angular_velocity: float = math.inf,
    ) -> None:
        self.params = params
        self.limits = limits
        self.command_timeout = command_timeout
        self.reject_linear_velocity = reject_linear_velocity
        self.reject_angular_velocity = reject_angular_velocity
        self._pid = WheelVelocityPid(gains, torque_limit=torque_limit, anti_windup=anti_windup,
                                     derivative_time_constant=derivative_time_constant)
        self._mass = mass_matrix(params)
        self._buffer = CommandBuffer()
        self._limiter = AccelerationLimiter()
        self._limiter_frame = CHASSIS_FRAME
        self._previous_v: float | None = None

    @property
    def gains(self) -> PidGains:
        """The PID gains in use."""
        return self._pid.gains

    @property
    def torque_limit(self) -> float:
        """Torque saturation (N m)."""
        return float(self._pid.torque_limit[0])

    @property
    def newest_command_stamp(self) -> int | None:
        """Stamp of the newest command held (ns), or None."""
        return self._buffer.newest_stamp

    def set_gains(self, gains: PidGains) -> None:
        """Change the gains bumplessly (the PID rescales its integral, see ``WheelVelocityPid.set_gains``)."""
        self._pid.set_gains(gains)
        self._previous_v = None  # V changes with K_I, K_D: no rate across the change

    def set_torque_limit(self, torque_limit: float) -> None:
        """Change the torque saturation (N m); the PID state (integral, filter) is kept."""
        self._pid.set_torque_limit(torque_limit)

    def reset(self) -> None:
        """Forget the PID state, the limited command and the previous V (a restart from rest)."""
        self._pid.reset()
        self._limiter.reset()
        self._limiter_frame = CHASSIS_FRAME
        self._previous_v = None

    def clear_commands(self) -> None:
        """Forget every command received."""
        self._buffer.clear()

    def submit(self, command: VelocityCommand, now_ns: int) -> Refusal | None:
        """Keep ``command`` for later steps; return why it is refused instead, if it is.

        Refused: NaN/Inf or absurd velocities, an unknown frame, and stale commands (stamped more
        than ``command_timeout`` before ``now_ns``).
        """
        if command.frame not in (CHASSIS_FRAME, FIXED_FRAME):
            return Refusal('frame', f"frame '{command.frame}' is neither {CHASSIS_FRAME} nor {FIXED_FRAME}")
        problem = velocity_problem(command.velocity, self.reject_linear_velocity, self.reject_angular_velocity)
        if problem:
            return problem
        age = (now_ns - command.stamp_ns) * 1e-9
        if age > self.command_timeout:
            return Refusal('stale', f'stale: stamped {age:.3f} s ago, more than cmd_vel_timeout = '
                                    f'{self.command_timeout:g} s')
        self._buffer.add(command)
        return None

    def _target(self, now_ns: int, phi: float | None) -> tuple[str, Array, CommandStatus]:
        """Frame, clipped velocity target and status of the command holding at ``now_ns``."""
        command = self._buffer.latest_at(now_ns)
        if command is None:
            return self._limiter_frame, np.zeros(3), CommandStatus.NONE
        if (now_ns - command.stamp_ns) * 1e-9 > self.command_timeout:
            return self._limiter_frame, np.zeros(3), CommandStatus.TIMED_OUT
        if command.frame == FIXED_FRAME and phi is None:
            return self._limiter_frame, np.zeros(3), CommandStatus.NO_POSE
        return command.frame, clip_velocity(np.array(command.velocity), self.limits), CommandStatus.ACTIVE

    def _limited(self, frame: str, target: Array, phi: float | None, dt: float) -> Array:
        """Acceleration-limited command in ``frame``; the limiter's state follows frame changes."""
        if frame != self._limiter_frame and phi is not None:
            convert = chassis_to_world if frame == FIXED_FRAME else world_to_chassis
            self._limiter.reset(convert(phi, self._limiter.output))  # (1)
            self._limiter_frame = frame
        return self._limiter.update(target, dt, self.limits)

    def step(self, measured_rates: ArrayLike, now_ns: int, phi: float | None, dt: float) -> ControlStep:
        """One control period of ``dt`` s at time ``now_ns`` with the measured Omega_r and yaw ``phi``.

        ``phi`` (rad) is needed for fixed-frame commands; None when no pose is known.
        """
        measured = np.asarray(measured_rates, dtype=float)
        frame, target, status = self._target(now_ns, phi)
        limited = self._limited(frame, target, phi, dt)
        if self._limiter_frame == FIXED_FRAME:  # only reached once a pose is known
            reference = reference_from_world(self.params, phi if phi is not None else 0.0, limited)  # (3)
        else:
            reference = reference_from_chassis(self.params, limited)  # (3) with G^T qdot = E eta
        reference, factor = scale_to_wheel_speed(reference, self.limits.max_wheel_speed)
        output = self._pid.update(measured, reference, dt)
        # p~ = M qdot with qdot = R^T E^-1 Omega_r (1); H does not depend on phi (M_xy is scalar).
        momentum = self._mass @ chassis_to_world(phi or 0.0, wheel_rates_to_chassis(self.params, measured))
        v = lyapunov(self.params, self.gains, output.integral, output.error, momentum)
        rate = 0.0 if self._previous_v is None else (v - self._previous_v) / dt
        self._previous_v = v
        command = wheel_rates_to_chassis(self.params, reference)
        return ControlStep(command, reference, output, v, rate, status, factor)
