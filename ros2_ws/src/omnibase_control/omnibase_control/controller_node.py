"""The controller node: ``cmd_vel`` to wheel torques through G(q)^T (3) and the PID law of Sec. IV.

Subscribes ``cmd_vel`` (Twist or TwistStamped: ``cmd_vel_type``), ``joint_states`` (Omega_r) and
``odom`` (the pose, for fixed-frame commands); publishes ``wheel_torque_cmd`` stamped with the time
of the joint state it answers, and ``controller_state``. The work per period is
:class:`omnibase_control.wheel_controller.WheelController`; this class is the ROS shell.

Timing: on a timer at ``control_rate`` on the node clock (sim time under ``use_sim_time``), or with
``lockstep: true`` once per joint state (LOCKSTEP protocol): the answer to the state stamped t waits
until the odom of t and, when a stamped cmd_vel stream has publishers, a command stamped >= t have
arrived (or ``lockstep_timeout`` of wall time has passed, logged); the command used is the latest
stamped <= t. In lockstep every time the controller judges (command age, staleness) is the stamp of
the latest joint state, so the loop is deterministic whatever the node clock.

Frames: a TwistStamped whose frame_id is ``odom`` or ``base_link`` (with ``frame_prefix``) is taken
in that frame; a Twist, or an empty frame_id, in ``command_frame``.

Safety: a command older than ``cmd_vel_timeout`` gives a zero reference (the PID brakes, within the
acceleration limits); stamped commands already that old on arrival, NaN/Inf and absurd values are
dropped with a warning (at most one per kind every 2 s); without joint states for
``joint_state_timeout`` one zero torque command goes out and the output stops until they return;
shutdown sends one zero torque command.
"""
from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import JointState

from omnibase_msgs.msg import ControllerState, WheelTorqueCommand
from omnibase_ros.conversions import all_finite, quaternion_to_yaw, time_from_ns, time_to_ns
from omnibase_ros.entry_point import run_node
from omnibase_ros.parameters import declare_parameters
from omnibase_ros.qos import STREAM_DEPTH

from .commands import CHASSIS_FRAME, FIXED_FRAME, VelocityCommand
from .controller_parameters import (CONTROLLER_PARAMETERS, GAIN_NAMES, LIMIT_NAMES, base_parameters,
                                    command_limits, pid_gains)
from .gain_design import loop_summary
from .inputs import TWIST, TWIST_STAMPED, JointStateReader, choose_cmd_vel_type, planar_twist
from .throttle import Throttle
from .wheel_controller import CommandStatus, ControlStep, WheelController

__all__ = ['ControllerNode', 'main']

_THROTTLE = 2.0  # s between repeats of one warning
_GRAPH_POLL = 0.2  # s, wall: cmd_vel publisher types and counts
_LOCKSTEP_POLL = 0.02  # s, wall: checks of the lockstep timeout
_TYPES = {TWIST: Twist, TWIST_STAMPED: TwistStamped}
_FIXED_TYPES = {'twist': TWIST, 'twist_stamped': TWIST_STAMPED}


class _PendingState(NamedTuple):
    """A joint state waiting, in lockstep, for the command and odom of its time."""

    stamp_ns: int
    rates: np.ndarray
    since: float  # time.monotonic() of arrival


class ControllerNode(Node):
    """Wheel velocity controller of the omni base (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('controller', **kwargs)
        self._values = declare_parameters(self, CONTROLLER_PARAMETERS, self._on_parameters)
        self._warn = Throttle(self.get_logger().warning, _THROTTLE)
        v = self._values
        prefix = v['frame_prefix']
        self._frames = {prefix + CHASSIS_FRAME: CHASSIS_FRAME, prefix + FIXED_FRAME: FIXED_FRAME}
        self._base_frame = prefix + CHASSIS_FRAME
        self._core = WheelController(
            base_parameters(v), pid_gains(v), limits=command_limits(v), torque_limit=v['max_wheel_torque'],
            anti_windup=v['anti_windup'], derivative_time_constant=v['derivative_time_constant'],
            command_timeout=v['cmd_vel_timeout'], reject_linear_velocity=v['reject_linear_velocity'],
            reject_angular_velocity=v['reject_angular_velocity'])
        self._reader = JointStateReader([f'{prefix}wheel_{i}_joint' for i in (1, 2, 3)])
        self._lockstep = v['lockstep']
        self._period = 1.0 / v['control_rate']

        self._torque_pub = self.create_publisher(WheelTorqueCommand, 'wheel_torque_cmd', STREAM_DEPTH)
        self._state_pub = self.create_publisher(ControllerState, 'controller_state', STREAM_DEPTH)
        self._joint_sub = self.create_subscription(JointState, 'joint_states', self._on_joint_state, 10)
        self._odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self._cmd_topic = self.resolve_topic_name('cmd_vel')
        self._cmd_sub = None
        self._cmd_type: str | None = None

        self._phi: float | None = None  # yaw from odom (rad)
        self._odom_stamp: int | None = None
        self._state_stamp: int | None = None  # stamp of the latest joint state (ns)
        self._status = CommandStatus.NONE
        # timer mode
        self._measured: np.ndarray | None = None
        self._state_arrival: int | None = None  # node clock at the latest joint state (ns)
        self._last_tick: int | None = None
        self._output_on = False
        # lockstep
        self._pending: _PendingState | None = None
        self._answered_stamp: int | None = None
        self._last_torque = WheelTorqueCommand()
        self._gate_publishers = 0

        fixed_type = _FIXED_TYPES.get(v['cmd_vel_type'])
        if fixed_type is not None:
            self._subscribe_cmd_vel(fixed_type)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # also the tick that lets SIGINT through while no message arrives (a paused sim clock)
        self.create_timer(_GRAPH_POLL, self._poll_graph, clock=steady)
        if self._lockstep:
            self.create_timer(_LOCKSTEP_POLL, self._try_answer, clock=steady)
        else:
            self.create_timer(self._period, self._on_tick)
        self.get_logger().info(self._start_line())
        if fixed_type is None:
            self.get_logger().info(f'cmd_vel_type auto: the first publisher on {self._cmd_topic} decides '
                                   'between Twist and TwistStamped')
        self._report_loop()

    def _start_line(self) -> str:
        v, gains = self._values, self._core.gains
        timing = 'lockstep, one step per joint state' if self._lockstep else f"{v['control_rate']:g} Hz"
        return (f"controller running ({timing}); cmd_vel_type {v['cmd_vel_type']}, command_frame "
                f"{v['command_frame']}; K_P {gains.kp}, K_I {gains.ki}, K_D {gains.kd}; "
                f"max_wheel_torque {v['max_wheel_torque']:g} N m")

    def _report_loop(self) -> None:
        """Log the closed-loop modes of the gains; warn if the sampled loop is unstable at this rate."""
        summary = loop_summary(self._core.params, self._core.gains, self._period,
                               self._values['derivative_time_constant'])
        if summary is None:
            return
        text, stable = summary
        if stable:
            self.get_logger().info(f'closed loop at {1.0 / self._period:g} Hz: {text}')
        else:
            self.get_logger().warning(f'closed loop UNSTABLE at {1.0 / self._period:g} Hz with these gains '
                                      f'(raise control_rate or lower the gains): {text}')

    # ------------------------------------------------------------------ command input

    def _subscribe_cmd_vel(self, type_name: str) -> None:
        if self._cmd_sub is not None:
            self.destroy_subscription(self._cmd_sub)
        callback = self._on_twist_stamped if type_name == TWIST_STAMPED else self._on_twist
        self._cmd_sub = self.create_subscription(_TYPES[type_name], self._cmd_topic, callback, 10)
        self._cmd_type = type_name

    def _poll_graph(self) -> None:
        """auto: follow the type cmd_vel publishers use; lockstep: note stamped publishers."""
        if self._values['cmd_vel_type'] == 'auto':
            types = sorted({info.topic_type for info in self.get_publishers_info_by_topic(self._cmd_topic)})
            chosen = choose_cmd_vel_type(self._cmd_type, types)
            if chosen != self._cmd_type:
                self._subscribe_cmd_vel(chosen)
                self.get_logger().info(f'cmd_vel_type auto: subscribed to {self._cmd_topic} as {chosen} '
                                       f'(publishers use {", ".join(types)})')
            if len(types) > 1:
                self._warn('cmd_vel types', f'{self._cmd_topic} has publishers of several types '
                           f'({", ".join(types)}); listening to {self._cmd_type} only')
        if self._lockstep:
            self._stamped_publishers()

    def _stamped_publishers(self) -> int:
        """Publishers of the stamped cmd_vel this node listens to (0 unless subscribed as TwistStamped)."""
        count = self.count_publishers(self._cmd_topic) if self._cmd_type == TWIST_STAMPED else 0
        if count != self._gate_publishers:
            self._gate_publishers = count
            self.get_logger().info(
                f'lockstep: {count} stamped cmd_vel publisher(s): each joint state waits for the command of its time'
                if count else 'lockstep: no stamped cmd_vel publisher: joint states are answered at once')
        return count

    def _now_ns(self) -> int:
        """The controller's time: the latest joint state's stamp in lockstep, else the node clock."""
        if self._lockstep:
            return self._state_stamp if self._state_stamp is not None else 0
        return self.get_clock().now().nanoseconds

    def _frame_of(self, frame_id: str) -> str:
        frame = self._frames.get(frame_id)
        if frame is not None:
            return frame
        if frame_id:
            self._warn('frame_id', f"cmd_vel frame_id '{frame_id}' is neither {' nor '.join(self._frames)}: "
                       f"taken as command_frame {self._values['command_frame']}")
        return self._values['command_frame']

    def _on_twist(self, msg: Twist) -> None:
        self._submit(VelocityCommand(self._now_ns(), self._values['command_frame'], planar_twist(msg)))

    def _on_twist_stamped(self, msg: TwistStamped) -> None:
        stamp = time_to_ns(msg.header.stamp)
        if not self._lockstep:
            stamp = min(stamp, self._now_ns())  # a clock ahead of ours must not delay the command
        self._submit(VelocityCommand(stamp, self._frame_of(msg.header.frame_id), planar_twist(msg.twist)))

    def _submit(self, command: VelocityCommand) -> None:
        refusal = self._core.submit(command, self._now_ns())
        if refusal:
            self._warn(f'cmd_vel {refusal.kind}', f'cmd_vel ignored: {refusal.reason}')
        elif self._lockstep:
            self._try_answer()

    # ------------------------------------------------------------------ measured state

    def _on_odom(self, msg: Odometry) -> None:
        orientation = msg.pose.pose.orientation
        if not all_finite((orientation.x, orientation.y, orientation.z, orientation.w)):
            self._warn('odom', 'odom ignored: orientation contains NaN or Inf')
            return
        self._phi = quaternion_to_yaw(orientation)
        self._odom_stamp = time_to_ns(msg.header.stamp)
        if self._lockstep:
            self._try_answer()

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            rates = self._reader.wheel_rates(msg)
        except ValueError as error:
            self._warn('joint_states', f'joint_states ignored: {error}')
            return
        stamp = time_to_ns(msg.header.stamp)
        if not self._lockstep:
            self._measured, self._state_stamp = rates, stamp
            self._state_arrival = self.get_clock().now().nanoseconds
            return
        if stamp == self._answered_stamp:  # the same state again: the same answer
            self._torque_pub.publish(self._last_torque)
            return
        if self._pending is not None and stamp != self._pending.stamp_ns:
            self._warn('overtaken', 'lockstep: a newer joint state arrived before the command of '
                       f'{self._pending.stamp_ns * 1e-9:.3f} s; answering that one now')
            self._answer()
        if self._state_stamp is not None and stamp < self._state_stamp:
            self.get_logger().info(f'time went back to {stamp * 1e-9:.3f} s: controller reset')
            self._core.reset()
            self._core.clear_commands()
            self._answered_stamp = None
        self._state_stamp = stamp
        since = self._pending.since if self._pending is not None else time.monotonic()
        self._pending = _PendingState(stamp, rates, since)
        self._try_answer()

    # ------------------------------------------------------------------ lockstep

    def _missing_for(self, stamp: int) -> list[str]:
        """What the answer to the joint state at ``stamp`` still waits for."""
        missing = []
        newest = self._core.newest_command_stamp
        if self._stamped_publishers() and (newest is None or newest < stamp):
            missing.append('a cmd_vel stamped at or after it')
        odom_stamp = self._odom_stamp
        if self.count_publishers(self._odom_sub.topic_name) and (odom_stamp is None or odom_stamp < stamp):
            missing.append('its odom')
        return missing

    def _try_answer(self) -> None:
        if self._pending is None:
            return
        missing = self._missing_for(self._pending.stamp_ns)
        if missing:
            if time.monotonic() - self._pending.since < self._values['lockstep_timeout']:
                return
            self.get_logger().warning(
                f'lockstep: answering the joint state of {self._pending.stamp_ns * 1e-9:.3f} s without '
                f"{' and '.join(missing)} after lockstep_timeout = {self._values['lockstep_timeout']:g} s")
        self._answer()

    def _answer(self) -> None:
        pending, self._pending = self._pending, None
        previous = self._answered_stamp
        dt = (pending.stamp_ns - previous) * 1e-9 if previous is not None and pending.stamp_ns > previous else self._period
        self._answered_stamp = pending.stamp_ns
        self._control(pending.rates, pending.stamp_ns, pending.stamp_ns, dt)

    # ------------------------------------------------------------------ timer mode

    def _on_tick(self) -> None:
        now = self.get_clock().now().nanoseconds
        if self._measured is None or (now - self._state_arrival) * 1e-9 > self._values['joint_state_timeout']:
            self._stop_output(now)
            return
        dt = self._period if self._last_tick is None else (now - self._last_tick) * 1e-9
        if dt == 0.0:
            return
        if dt < 0.0:
            self.get_logger().info('clock went back: controller reset')
            self._core.reset()
            dt = self._period
        self._last_tick = now
        if not self._output_on:
            self._output_on = True
            self.get_logger().info('joint_states received: torque output on')
        self._control(self._measured, self._state_stamp, now, dt)

    def _stop_output(self, now: int) -> None:
        """Missing or stale joint states: one zero command, then silence until they return."""
        if self._output_on:
            self._output_on = False
            self._publish_torque(np.zeros(3), self._state_stamp)
            self._core.reset()
            self._last_tick = None
            self.get_logger().warning(f"no joint_states for more than joint_state_timeout = "
                                      f"{self._values['joint_state_timeout']:g} s: torque output stopped")
        else:
            self._warn('no joint_states', f'no joint_states on {self._joint_sub.topic_name}: no torque output')

    # ------------------------------------------------------------------ output

    def _control(self, rates: np.ndarray, stamp: int, now: int, dt: float) -> None:
        step = self._core.step(rates, now, self._phi, dt)
        self._publish_torque(step.pid.torque, stamp)
        self._publish_state(step, rates, stamp)
        self._report(step.status)

    def _report(self, status: CommandStatus) -> None:
        if status is CommandStatus.TIMED_OUT and self._status is not CommandStatus.TIMED_OUT:
            self.get_logger().info(f"cmd_vel timed out (older than cmd_vel_timeout = "
                                   f"{self._values['cmd_vel_timeout']:g} s): reference zero, braking")
        elif status is CommandStatus.NO_POSE:
            self._warn('no pose', 'fixed-frame command but no odom received yet: reference zero')
        self._status = status

    def _publish_torque(self, torque: np.ndarray, stamp: int | None) -> None:
        msg = WheelTorqueCommand()
        msg.header.stamp = time_from_ns(stamp if stamp is not None else self.get_clock().now().nanoseconds)
        msg.header.frame_id = self._base_frame
        msg.torque = list(torque)
        self._torque_pub.publish(msg)
        self._last_torque = msg

    def _publish_state(self, step: ControlStep, rates: np.ndarray, stamp: int) -> None:
        msg = ControllerState()
        msg.header.stamp = time_from_ns(stamp)
        msg.header.frame_id = self._base_frame
        msg.command.linear.x, msg.command.linear.y, msg.command.angular.z = step.command
        msg.reference = list(step.reference)
        msg.measured = rates.tolist()
        msg.error = list(step.pid.error)
        msg.error_integral = list(step.pid.integral)
        msg.error_derivative = list(step.pid.derivative)
        msg.torque = list(step.pid.torque)
        msg.saturated = [bool(s) for s in step.pid.saturated]
        msg.lyapunov = step.lyapunov
        msg.lyapunov_rate = step.lyapunov_rate
        self._state_pub.publish(msg)

    # ------------------------------------------------------------------ parameters, shutdown

    def _on_parameters(self, changes: Mapping[str, Any]) -> None:
        """Apply accepted run-time changes (validated by omnibase_ros.parameters)."""
        self._values.update(changes)
        if changes.keys() & set(GAIN_NAMES):
            self._core.set_gains(pid_gains(self._values))
            gains = self._core.gains
            self.get_logger().info(f'gains changed (bumpless): K_P {gains.kp}, K_I {gains.ki}, K_D {gains.kd}')
            self._report_loop()
        if 'max_wheel_torque' in changes:
            self._core.set_torque_limit(changes['max_wheel_torque'])
        if changes.keys() & set(LIMIT_NAMES):
            self._core.limits = command_limits(self._values)
        self._core.command_timeout = self._values['cmd_vel_timeout']
        self._core.reject_linear_velocity = self._values['reject_linear_velocity']
        self._core.reject_angular_velocity = self._values['reject_angular_velocity']

    def on_shutdown(self) -> None:
        """Last action before the node is destroyed: one zero-torque command."""
        self._publish_torque(np.zeros(3), self._state_stamp)
        delivered = self._torque_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('shutting down: zero torque sent' + ('' if delivered else ' (not acknowledged)'))


def main(args: list[str] | None = None) -> int:
    """``ros2 run omnibase_control controller``."""
    return run_node(ControllerNode, args)
