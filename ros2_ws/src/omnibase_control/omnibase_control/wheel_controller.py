r"""The controller of one base without ROS: command -> limits -> Omega_r* -> PID torques, and V.

One :meth:`WheelController.step` does what the controller node does per control period:

1. takes the latest command valid at ``now`` (zero once it is older than ``command_timeout``, so the
   PID brakes the base),
2. clips its velocity and limits its acceleration, in the frame it was given in,
3. turns it into the wheel-rate reference :math:`\Omega_r^* = G(q)^T \dot q^*` (3) (for a
   chassis-frame command :math:`E\eta^*`), scaled as a whole to the wheel-speed limit,
4. runs the sampled PID law of Sec. IV (:class:`omnibase_model.pid.ScalarWheelVelocityPid`),
5. evaluates the Lyapunov function V of Sec. IV with the momentum of the measured motion.

Speed: a step is the control loop's hot path, so it runs on plain floats (a few microseconds):
inputs are checked once where they enter (:meth:`~WheelController.submit`, the ``set_*`` methods,
the bound checks at the top of :meth:`~WheelController.step`), nothing is validated or rebuilt per
step, and V uses the diagonal of the constant M.

Bits: every operation of a step is a +, -, *, / or square root of Python floats in the order
written, and the pose enters as its :class:`~omnibase_model.trigonometry.Heading` (cos, sin), taken
from the odometry quaternion without an arctangent: no BLAS, no numpy reduction, no C library sine.
A recorded run therefore replays to the same bits on any CPU. :class:`ReferenceWheelController` is
the readable numpy form (the model's functions composed as written); the tests hold the two
within a stated tolerance.

State that cannot be poisoned (each rule applies to both forms):

- measured rates beyond ``max_joint_rate`` (or NaN, or not 3 numbers), and a ``dt`` that is not
  > 0, are refused: zero torque for that step, the PID state kept (its difference quotient
  restarts), and :attr:`ControlStep.fault` says why;
- a ``dt`` above ``max_dt`` (a stall: the node or the clock stopped) is taken as ``max_dt`` for the
  integral, the D filter and the acceleration limits, and the difference quotient restarts, so a
  resume costs no more torque than the tracking error calls for;
- the integral is bounded, :math:`|K_I\tilde\theta_r| \le` the torque limit (see
  :class:`~omnibase_model.pid.WheelVelocityPid`);
- if a step still produces a non-finite value (absurd but finite commands with every limit off),
  the controller resets its state and outputs zero torque for that step, with a fault.

Emergency stop (:meth:`~WheelController.emergency_stop`): the reference goes to zero within the
acceleration limits whatever the commands say; once the limited command is zero and every wheel
turns slower than :data:`REST_RATE`, the torque is zero (the PID reset) until released. Releasing
takes both: the stop ended, then a command stamped after that.

:meth:`~WheelController.step` never raises on data.
"""
from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from omnibase_model.derived_constants import DerivedConstants
from omnibase_model.trigonometry import Heading
from omnibase_model.kinematics import chassis_to_world, wheel_rates_to_chassis, world_to_chassis
from omnibase_model.exceptions import ParameterError
from omnibase_model.newton import momentum_from_twist
from omnibase_model.base_parameters import BaseParameters
from omnibase_model.pid import (PidGains, PidOutput, ScalarWheelVelocityPid, WheelVelocityPid, lyapunov,
                                reference_from_chassis, reference_from_world)
from omnibase_ros.contract import CHASSIS_FRAME, FIXED_FRAME

from .command_limits import (AccelerationLimiter, CommandLimits, clip_velocity, clipped_velocity, limited_step,
                             scale_to_wheel_speed, scaled_to_wheel_speed)
from .velocity_commands import CommandBuffer, Refusal, VelocityCommand, command_problem, velocity_problem

Array = NDArray[np.float64]
Triple = tuple[float, float, float]

__all__ = ['MAX_DT', 'MAX_JOINT_RATE', 'REST_RATE', 'CommandStatus', 'ControlStep', 'ReferenceWheelController',
           'WheelController']

MAX_JOINT_RATE = 1.0e4
"""Default largest wheel rate believed (rad/s): about 100,000 rpm, beyond any wheel motor."""

MAX_DT = 0.1
"""Default longest step (s) integrated as it is; a longer one is a stall (see the module docstring)."""

REST_RATE = 0.05
"""Wheel rate (rad/s) below which, on every wheel, an emergency stop has brought the base to rest."""

_ZERO: Triple = (0.0, 0.0, 0.0)
_NORTH = Heading(1.0, 0.0)


class _Stop(NamedTuple):
    """The emergency stop: engaged, at rest (zero torque), and when it was released (None: it holds)."""

    engaged: bool
    at_rest: bool
    released_ns: int | None


_NO_STOP = _Stop(False, False, None)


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
    EMERGENCY_STOP = 'emergency stop'
    """Stopped by :meth:`WheelController.emergency_stop`: braking to rest, then zero torque."""


class ControlStep(NamedTuple):
    """Result of one :meth:`WheelController.step`: 3 entries each, tuples of floats
    (:class:`ReferenceWheelController`: numpy arrays)."""

    command: Triple
    """Chassis-frame command after every limit, eta* = E^-1 Omega_r* (m/s, m/s, rad/s)."""
    reference: Triple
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
    fault: str | None = None
    """Why this step output zero torque (refused input, or a non-finite value and a reset), or None."""


def _positive_finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 < value < math.inf):
        raise ParameterError(name, value, 'must be a finite number > 0')
    return float(value)


def _usable(heading: object) -> bool:
    """Whether ``heading`` is two finite floats (cos, sin)."""
    try:
        c, s = heading  # type: ignore[misc]
        return math.isfinite(c) and math.isfinite(s)
    except (TypeError, ValueError):
        return False


def _to_chassis(heading: Heading, qdot: Triple) -> Triple:
    """eta = R(q) qdot (1) for the heading (cos phi, sin phi)."""
    c, s = heading
    return c * qdot[0] + s * qdot[1], c * qdot[1] - s * qdot[0], qdot[2]


def _to_world(heading: Heading, eta: Triple) -> Triple:
    """qdot = R(q)^T eta (1) for the heading (cos phi, sin phi)."""
    c, s = heading
    return c * eta[0] - s * eta[1], s * eta[0] + c * eta[1], eta[2]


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
        Passed to :class:`omnibase_model.pid.ScalarWheelVelocityPid`.
    command_timeout : float
        A command older than this (s) is replaced by zero.
    reject_linear_velocity, reject_angular_velocity : float
        Commands faster than this (m/s, rad/s) are refused by :meth:`submit`.
    max_joint_rate : float
        Measured wheel rates beyond this (rad/s) are refused by :meth:`step`; finite, > 0.
    max_dt : float
        A longer step (s) is a stall: taken as ``max_dt``, the D term's difference quotient restarts.
        Finite, > 0; the node passes a few control periods.
    """

    _pid_class: type = ScalarWheelVelocityPid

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
        max_joint_rate: float = MAX_JOINT_RATE,
        max_dt: float = MAX_DT,
    ) -> None:
        if not isinstance(params, BaseParameters):
            raise ParameterError('params', params, 'must be a BaseParameters')
        self.params = params
        self.limits = limits
        self.command_timeout = command_timeout
        self.reject_linear_velocity = reject_linear_velocity
        self.reject_angular_velocity = reject_angular_velocity
        self._max_joint_rate = _positive_finite('max_joint_rate', max_joint_rate)
        self._max_dt = _positive_finite('max_dt', max_dt)
        self._pid = self._pid_class(gains, torque_limit=torque_limit, anti_windup=anti_windup,
                                    derivative_time_constant=derivative_time_constant)
        self.constants = DerivedConstants.of(params)
        """E, E^-1 and the diagonal of the constant M (8) the float form reads."""
        self._buffer = CommandBuffer()
        self._limited: Triple = _ZERO
        self._limiter_frame = CHASSIS_FRAME
        self._previous_v: float | None = None
        self._redo: tuple[object, ArrayLike, float] | None = None  # state before the latest step, its rates and dt
        self._stop = _NO_STOP

    @property
    def gains(self) -> PidGains:
        """The PID gains in use."""
        return self._pid.gains

    @property
    def torque_limit(self) -> float:
        """Torque saturation (N m)."""
        return float(self._pid.torque_limit[0])

    @property
    def max_joint_rate(self) -> float:
        """Largest measured wheel rate believed (rad/s)."""
        return self._max_joint_rate

    @property
    def max_dt(self) -> float:
        """Longest step integrated as it is (s)."""
        return self._max_dt

    @property
    def newest_command_stamp(self) -> int | None:
        """Stamp of the newest command held (ns), or None."""
        return self._buffer.newest_stamp

    def set_gains(self, gains: PidGains) -> None:
        """Change the gains bumplessly (the PID rescales its integral, see ``WheelVelocityPid.set_gains``)."""
        self._pid.set_gains(gains)
        self._previous_v = None  # V changes with K_I, K_D: no rate across the change
        self._redo = None

    def set_torque_limit(self, torque_limit: float) -> None:
        """Change the torque saturation (N m); the PID state is kept (the integral within the new bound)."""
        self._pid.set_torque_limit(torque_limit)
        self._redo = None

    def set_max_joint_rate(self, max_joint_rate: float) -> None:
        """Change the largest measured wheel rate believed (rad/s, finite, > 0)."""
        self._max_joint_rate = _positive_finite('max_joint_rate', max_joint_rate)

    def set_max_dt(self, max_dt: float) -> None:
        """Change the longest step integrated as it is (s, finite, > 0)."""
        self._max_dt = _positive_finite('max_dt', max_dt)

    def reset(self) -> None:
        """Forget the PID state, the limited command and the previous V (a restart from rest)."""
        self._pid.reset()
        self._limited = _ZERO
        self._limiter_frame = CHASSIS_FRAME
        self._previous_v = None
        self._redo = None

    def clear_commands(self) -> None:
        """Forget every command received."""
        self._buffer.clear()

    @property
    def stopped(self) -> bool:
        """Whether an emergency stop holds (braking, at rest, or waiting for a command after its release)."""
        return self._stop.engaged

    def emergency_stop(self, active: bool, now_ns: int) -> None:
        """Engage the emergency stop (``active``) or release it: the first command stamped after ``now_ns``
        then ends it (see the module docstring)."""
        if active:
            self._stop = _Stop(True, self._stop.engaged and self._stop.at_rest, None)
        elif self._stop.engaged and self._stop.released_ns is None:
            self._stop = self._stop._replace(released_ns=now_ns)

    def submit(self, command: VelocityCommand, now_ns: int) -> Refusal | None:
        """Keep ``command`` for later steps; return why it is refused instead, if it is.

        Refused: anything but an integer stamp, a frame name and 3 numbers; NaN/Inf or absurd
        velocities; an unknown frame; and stale commands (stamped more than ``command_timeout``
        before ``now_ns``).
        """
        problem = command_problem(command)
        if problem:
            return problem
        if command.frame not in (CHASSIS_FRAME, FIXED_FRAME):
            return Refusal('frame', f"frame '{command.frame}' is neither {CHASSIS_FRAME} nor {FIXED_FRAME}")
        stamp, velocity = command.stamp_ns, command.velocity
        problem = velocity_problem(velocity, self.reject_linear_velocity, self.reject_angular_velocity)
        if problem:
            return problem
        age = (now_ns - stamp) * 1e-9
        if age > self.command_timeout:
            return Refusal('stale', f'stale: stamped {age:.3f} s ago, more than cmd_vel_timeout = '
                                    f'{self.command_timeout:g} s')
        vx, vy, wz = velocity
        if not (type(stamp) is int and type(velocity) is tuple and type(vx) is float and type(vy) is float
                and type(wz) is float):  # plain ints and floats for the steps
            command = VelocityCommand(int(stamp), command.frame, (float(vx), float(vy), float(wz)))
        self._buffer.add(command)
        return None

    def _target(self, now_ns: int, heading: Heading | None) -> tuple[str, Triple, CommandStatus]:
        """Frame, velocity target (before the limits) and status of the command holding at ``now_ns``."""
        command = self._buffer.latest_at(now_ns)
        stop = self._stop
        if stop.engaged:
            if stop.released_ns is None or command is None or command.stamp_ns <= stop.released_ns:
                return self._limiter_frame, _ZERO, CommandStatus.EMERGENCY_STOP
            self._stop = _NO_STOP  # released, and a command came after that
        if command is None:
            return self._limiter_frame, _ZERO, CommandStatus.NONE
        if (now_ns - command.stamp_ns) * 1e-9 > self.command_timeout:
            return self._limiter_frame, _ZERO, CommandStatus.TIMED_OUT
        if command.frame == FIXED_FRAME and heading is None:
            return self._limiter_frame, _ZERO, CommandStatus.NO_POSE
        return command.frame, command.velocity, CommandStatus.ACTIVE

    def _inputs(self, measured_rates: ArrayLike, dt: float) -> tuple[Triple, float, str | None]:
        """The measured rates as 3 floats and dt as a float, and why they are not believed (or None)."""
        try:
            values = measured_rates.tolist() if isinstance(measured_rates, np.ndarray) else measured_rates
            w1, w2, w3 = values
            measured, dt = (float(w1), float(w2), float(w3)), float(dt)
        except (TypeError, ValueError):
            return _ZERO, 0.0, f'measured_rates {measured_rates!r} or dt {dt!r}: not 3 numbers and a number'
        bound = self._max_joint_rate
        if not (abs(measured[0]) <= bound and abs(measured[1]) <= bound and abs(measured[2]) <= bound):
            return measured, dt, f'measured_rates {list(measured)}: beyond max_joint_rate = {bound:g} rad/s, or NaN'
        if not dt > 0.0:
            return measured, dt, f'dt = {dt!r} s: must be > 0'
        return measured, dt, None

    def step(self, measured_rates: ArrayLike, now_ns: int, heading: Heading | None, dt: float) -> ControlStep:
        """One control period of ``dt`` s at time ``now_ns`` with the measured Omega_r and the ``heading``.

        ``heading`` (cos phi, sin phi of the yaw) is needed for fixed-frame commands; None (or a
        non-finite value) when no pose is known. Bad data gives a step with zero torque and a
        ``fault``, never an exception.
        """
        if heading is not None and not _usable(heading):
            heading = None
        self._redo = (self._saved_state(), measured_rates, dt)
        measured, dt, fault = self._inputs(measured_rates, dt)
        if fault is not None:
            self._pid.forget_previous_sample()
            return self._zero_step(now_ns, heading, fault)
        used_dt = dt
        if dt > self._max_dt:  # a stall
            used_dt = self._max_dt
            self._pid.forget_previous_sample()
        frame, target, status = self._target(now_ns, heading)
        command, reference, factor = self._reference(frame, target, heading, used_dt)
        if status is CommandStatus.EMERGENCY_STOP and self._at_rest(measured):
            return self._zero_step(now_ns, heading, None)
        output = self._pid.update(measured, reference, used_dt)
        v = self._lyapunov(output, measured, heading)
        t1, t2, t3 = output.torque
        d1, d2, d3 = output.derivative
        if not math.isfinite(v + t1 + t2 + t3 + d1 + d2 + d3):
            self.reset()
            return self._zero_step(now_ns, heading, f'non-finite or overflowing control state (measured '
                                   f'{list(measured)}, reference {list(reference)}): controller reset')
        rate = 0.0 if self._previous_v is None else (v - self._previous_v) / dt
        self._previous_v = v
        return ControlStep(command, reference, output, v, rate, status, factor)

    def restep(self, now_ns: int, heading: Heading | None) -> ControlStep | None:
        """The latest step again, from the state before it and with the commands held at ``now_ns``.

        A command that arrived after a step acts at once (on that step's measurement and dt) instead
        of one period later. None when there is no step to redo: none yet, or a reset, a gain or a
        torque-limit change since.
        """
        if self._redo is None:
            return None
        state, measured_rates, dt = self._redo
        self._restore(state)
        return self.step(measured_rates, now_ns, heading, dt)

    def _at_rest(self, measured: Triple) -> bool:
        """Emergency stop: whether the base is (or has come) to rest: the limited command zero and every
        wheel slower than REST_RATE; the PID is reset when it comes to rest."""
        if not self._stop.at_rest:
            w1, w2, w3 = measured
            if not (self._limited == _ZERO and abs(w1) < REST_RATE and abs(w2) < REST_RATE and abs(w3) < REST_RATE):
                return False
            self._stop = self._stop._replace(at_rest=True)
            self._pid.reset()
        return True

    def _saved_state(self) -> tuple:
        """What a step changes: the PID state, the limited command and its frame, the previous V, the stop."""
        return self._pid.state, self._limited, self._limiter_frame, self._previous_v, self._stop

    def _restore(self, state: tuple) -> None:
        pid, self._limited, self._limiter_frame, self._previous_v, self._stop = state
        self._pid.restore(pid)

    def _zero_step(self, now_ns: int, heading: Heading | None, fault: str | None) -> ControlStep:
        """Zero torque and no reference for this step, with the reason (None: an emergency stop at rest)."""
        status = self._target(now_ns, heading)[2]
        output = PidOutput(_ZERO, _ZERO, _ZERO, _ZERO, (False, False, False))
        v = 0.0 if self._previous_v is None else self._previous_v
        return ControlStep(_ZERO, _ZERO, output, v, 0.0, status, 1.0, fault)

    def _reference(self, frame: str, target: Triple, heading: Heading | None,
                   dt: float) -> tuple[Triple, Triple, float]:
        """(eta*, Omega_r*, wheel-speed factor) of this step; the limiter's state follows frame changes."""
        limits = self.limits
        if frame != self._limiter_frame and heading is not None:
            convert = _to_world if frame == FIXED_FRAME else _to_chassis
            self._limited = convert(heading, self._limited)  # (1)
            self._limiter_frame = frame
        limited = self._limited = limited_step(self._limited, clipped_velocity(target, limits), dt, limits)
        if self._limiter_frame == FIXED_FRAME:  # only reached once a pose is known
            limited = _to_chassis(heading or _NORTH, limited)  # (3): G^T qdot = E R qdot
        vx, vy, wz = limited
        (a, b, c), (d, e, f), (g, h, i) = self.constants.wheel_rows
        omega = ((vx * a + vy * b) + wz * c, (vx * d + vy * e) + wz * f, (vx * g + vy * h) + wz * i)  # E eta (1)
        (w1, w2, w3), factor = scaled_to_wheel_speed(omega, limits.max_wheel_speed)
        (a, b, c), (d, e, f), (g, h, i) = self.constants.inverse_rows
        command = ((w1 * a + w2 * b) + w3 * c, (w1 * d + w2 * e) + w3 * f, (w1 * g + w2 * h) + w3 * i)  # E^-1 (1)
        return command, (w1, w2, w3), factor

    def _lyapunov(self, output: PidOutput, measured: Triple, heading: Heading | None) -> float:
        r"""V of Sec. IV in closed form, the kinetic term for the diagonal M (8), (19):
        :math:`p^T M^{-1} p = \dot q^T M \dot q = m_{11}(v_x^2 + v_y^2) + m_{33}\omega^2` with the
        chassis twist :math:`E^{-1}\Omega_r` (R drops out)."""
        w1, w2, w3 = measured
        (a, b, c), (d, e, f), (g, h, i) = self.constants.inverse_rows
        vx, vy, w = (w1 * a + w2 * b) + w3 * c, (w1 * d + w2 * e) + w3 * f, (w1 * g + w2 * h) + w3 * i  # (1)
        gains, m11, m33 = self._pid.gains, self.constants.m11, self.constants.m33
        k1, k2, k3 = gains.ki
        c1, c2, c3 = gains.kd
        i1, i2, i3 = output.integral
        e1, e2, e3 = output.error
        return 0.5 * (k1 * i1 * i1 + k2 * i2 * i2 + k3 * i3 * i3 + c1 * e1 * e1 + c2 * e2 * e2 + c3 * e3 * e3
                      + m11 * (vx * vx + vy * vy) + m33 * w * w)  # Sec. IV, (19)


class ReferenceWheelController(WheelController):
    """:class:`WheelController` written with the model's numpy functions as they read: the reference
    the tests and ``benchmarks/control_step.py`` hold the float form against.

    Same checks and rules, but the model functions raise InputError on a non-finite intermediate
    value where the float form resets; :class:`ControlStep` fields are numpy arrays.
    """

    _pid_class = WheelVelocityPid

    def __init__(self, params: BaseParameters, gains: PidGains, **settings: object) -> None:
        super().__init__(params, gains, **settings)  # type: ignore[arg-type]
        self._limiter = AccelerationLimiter()

    def reset(self) -> None:
        """Forget the PID state, the limited command and the previous V."""
        super().reset()
        self._limiter.reset()

    def _saved_state(self) -> tuple:
        return super()._saved_state(), self._limiter.output

    def _restore(self, state: tuple) -> None:
        base, limited = state
        super()._restore(base)
        self._limiter.reset(limited)

    def _reference(self, frame: str, target: Triple, heading: Heading | None,
                   dt: float) -> tuple[Array, Array, float]:
        phi = math.atan2(heading.sin, heading.cos) if heading is not None else 0.0
        if frame != self._limiter_frame and heading is not None:
            convert = chassis_to_world if frame == FIXED_FRAME else world_to_chassis
            self._limiter.reset(convert(phi, self._limiter.output))  # (1)
            self._limiter_frame = frame
        limited = self._limiter.update(clip_velocity(np.array(target), self.limits), dt, self.limits)
        if self._limiter_frame == FIXED_FRAME:
            reference = reference_from_world(self.params, phi, limited)  # (3)
        else:
            reference = reference_from_chassis(self.params, limited)  # (3) with G^T qdot = E eta
        reference, factor = scale_to_wheel_speed(reference, self.limits.max_wheel_speed)
        return wheel_rates_to_chassis(self.params, reference), reference, factor

    def _lyapunov(self, output: PidOutput, measured: Triple, heading: Heading | None) -> float:
        phi = math.atan2(heading.sin, heading.cos) if heading is not None else 0.0
        eta = wheel_rates_to_chassis(self.params, measured)  # (1)
        momentum = momentum_from_twist(self.params, phi, eta)  # (19)
        return lyapunov(self.params, self.gains, output.integral, output.error, momentum)
