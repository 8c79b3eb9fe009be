"""The controller node: ``cmd_vel`` to wheel torques through G(q)^T (3) and the PID law of Sec. IV.

Subscribes ``cmd_vel`` (Twist or TwistStamped: ``cmd_vel_type``), ``joint_states`` (Omega_r, and the
wheel angles; every joint of the robot in any order, as joint_state_broadcaster sends them),
``odom`` (the pose, for fixed-frame commands) and ``emergency_stop`` (std_msgs/Bool); publishes
``wheel_torque_cmd`` stamped with the time of the joint state it answers (or, with ``torque_output:
float64_array``, a std_msgs/Float64MultiArray in joint order on ``effort_controller/commands``, as
ros2_control's JointGroupEffortController takes), ``controller_state`` and ``/diagnostics`` (the
emergency stop). With ``publish_odom`` it publishes ``odom`` itself from the wheels
(:class:`omnibase_control.wheel_odometry.WheelOdometry`; with ``publish_odom_tf`` also on /tf), takes
the pose of fixed-frame commands from it instead of subscribing to ``odom``, and offers the
``reset_odometry`` service (omnibase_msgs/ResetState, twist zero). The work per period is
:class:`omnibase_control.wheel_controller.WheelController`; when it steps, and with which dt, is
:class:`omnibase_control.control_timing.ControlTiming`: once per joint state, dt from the state
stamps; free running, a command that arrives between two states redoes the latest step with it
(once per state: the torque reflects it one transport later); with ``lockstep: true`` each answer
also waits for the odom and the stamped command of its time (LOCKSTEP protocol). Command ages
(and the stamp given to an unstamped command) are judged on the node clock, in lockstep on the
stamp of the latest joint state, so that the lockstep loop is deterministic whatever the node
clock. This class only wires them to topics.

joint_states, odom and cmd_vel are read, wheel_torque_cmd and controller_state written, as CDR
bytes (:mod:`omnibase_control.controller_messages`, :mod:`omnibase_control.twist_messages`). Free
running, the stale backlog of joint states after this process was stopped is skipped (see ControlTiming).

Frames: a TwistStamped whose frame_id is ``odom`` or ``base_link`` (with ``frame_prefix``) is taken
in that frame; a Twist, or an empty frame_id, in ``command_frame``.

Safety: a command older than ``cmd_vel_timeout`` gives a zero reference (the PID brakes, within the
acceleration limits); stamped commands already that old on arrival, NaN/Inf and absurd values are
dropped with a warning (at most one per kind every 2 s); free running, a TwistStamped stamped zero
is taken as stamped now (ros2_controllers' convention), with a warning. Joint states with missing,
repeated or surplus names, other lengths, rates beyond ``max_joint_rate`` or bytes that are not a
JointState, and odom whose orientation is not a unit quaternion, are refused with a warning naming
the field. Without joint states for ``joint_state_timeout`` one zero torque command goes out and
the output stops until they return; a step whose torque is not finite is not published (error,
controller reset); shutdown sends one zero torque command. Parameter changes are checked as a
whole: gains that make the sampled loop unstable at ``control_rate`` are refused with the reason.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray

from omnibase_model.trigonometry import Heading, sin_cos
from omnibase_msgs.msg import ControllerState, WheelTorqueCommand
from omnibase_msgs.srv import ResetState
from omnibase_ros.contract import (CHASSIS_FRAME, CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, DIAGNOSTICS_TOPIC,
                                   EMERGENCY_STOP_TOPIC, FIXED_FRAME, JOINT_STATES_TOPIC, ODOM_TOPIC, TF_TOPIC,
                                   torque_topic)
from omnibase_ros.conversions import all_finite
from omnibase_ros.entry_point import run_node
from omnibase_ros.odometry_message import OdometryWriter
from omnibase_ros.parameters import ParameterValueError, declare_parameters
from omnibase_ros.qos import STREAM_DEPTH
from omnibase_ros.realtime import prioritize_node_threads
from omnibase_ros.transforms import TransformMessage

from .control_timing import ControlTiming
from .controller_messages import (ArrayCommandWriter, ControllerStateWriter, JointStateBytes, OdometryBytes,
                                  TorqueCommandWriter)
from .controller_parameters import (CONTROLLER_PARAMETERS, GAIN_NAMES, LIMIT_NAMES, base_parameters,
                                    change_problem, command_limits, pid_gains, start_problem)
from .gain_design import loop_summary
from .inputs import TWIST, TWIST_STAMPED, JointStateReader, choose_cmd_vel_type, odometry_heading
from .throttle import Throttle
from .twist_messages import read_twist, read_twist_stamped
from .velocity_commands import VelocityCommand
from .wheel_controller import CommandStatus, ControlStep, WheelController
from .wheel_odometry import WheelOdometry

try:  # tf2_msgs is not among the PyPI wheels; stock installs have it
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

__all__ = ['ODOM_MATCHED', 'OUTPUTS_MATCHED', 'ControllerNode', 'main']

_THROTTLE = 2.0  # s between repeats of one warning
_GRAPH_POLL = 0.2  # s, wall: cmd_vel publisher types and counts
_LOCKSTEP_POLL = 0.02  # s, wall: checks of the lockstep timeout
_WATCHDOG_POLLS = 4  # free running: joint-state watchdog checks per joint_state_timeout (at most _GRAPH_POLL apart)
_TYPES = {TWIST: Twist, TWIST_STAMPED: TwistStamped}
_FIXED_TYPES = {'twist': TWIST, 'twist_stamped': TWIST_STAMPED}
_ZERO = (0.0, 0.0, 0.0)
_SHUTDOWN_GRACE = 0.2  # s, wall: the last zero torque's readers get to take it
_MAX_ODOMETRY_POSITION = 1e6  # m: the largest x and y reset_odometry takes
_STATE_DEPTH = 100  # joint_states and odom history: bunched states are each taken; a longer backlog is lost
ODOM_MATCHED = 'lockstep: {} odom publisher(s) matched'
"""The controller's log line (lockstep) when its count of matched odom publishers changes."""
OUTPUTS_MATCHED = 'lockstep: {} wheel_torque_cmd and {} controller_state subscriber(s) matched'
"""The controller's log line (lockstep) when the readers its outputs matched change: an orchestrator
that records or compares them resumes the simulator once its own readers are counted here."""


class ControllerNode(Node):
    """Wheel velocity controller of the omni base (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('controller', **kwargs)
        self._values = declare_parameters(self, CONTROLLER_PARAMETERS, self._on_parameters, change_problem)
        v = self._values
        problem = start_problem(v)
        if problem:
            raise ParameterValueError(problem)
        self._throttle = Throttle(self.get_logger().warning, _THROTTLE)
        prefix = v['frame_prefix']
        self._frames = {prefix + CHASSIS_FRAME: CHASSIS_FRAME, prefix + FIXED_FRAME: FIXED_FRAME}
        self._base_frame = prefix + CHASSIS_FRAME
        self._core = WheelController(
            base_parameters(v), pid_gains(v), limits=command_limits(v), torque_limit=v['max_wheel_torque'],
            anti_windup=v['anti_windup'], derivative_time_constant=v['derivative_time_constant'],
            command_timeout=v['cmd_vel_timeout'], reject_linear_velocity=v['reject_linear_velocity'],
            reject_angular_velocity=v['reject_angular_velocity'], max_joint_rate=v['max_joint_rate'])
        self._reader = JointStateReader([prefix + name for name in v['wheel_joints']], v['max_joint_rate'])
        self._joint_bytes, self._odom_bytes = JointStateBytes(), OdometryBytes()
        arrays = v['torque_output'] == 'float64_array'
        self._torque_bytes = ArrayCommandWriter() if arrays else TorqueCommandWriter(self._base_frame)
        self._state_bytes = ControllerStateWriter(self._base_frame)
        self._lockstep = v['lockstep']
        self._period = 1.0 / v['control_rate']
        self._timing = ControlTiming(
            lockstep=self._lockstep, period=self._period, state_timeout=v['joint_state_timeout'], backlog=_STATE_DEPTH,
            lockstep_timeout=v['lockstep_timeout'], monotonic=time.monotonic, control=self._control,
            redo=self._redo, stop=self._stop_output, reset=self._reset, repeat=self._repeat,
            missing=self._missing_for, warn=self._warn, info=self.get_logger().info)

        self._torque_pub = self.create_publisher(
            Float64MultiArray if arrays else WheelTorqueCommand,
            torque_topic(v['torque_output'], v['torque_topic']), STREAM_DEPTH)
        self._state_pub = self.create_publisher(ControllerState, CONTROLLER_STATE_TOPIC, STREAM_DEPTH)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._odometry = self._odom_sub = None
        if v['publish_odom']:
            self._start_odometry(prefix)
        else:
            # odom first: an executor takes the ready messages in this order, and the simulator's odom of
            # an instant goes out before its joint state, so the state's answer finds its pose in hand
            self._odom_sub = self.create_subscription(Odometry, ODOM_TOPIC, self._on_odom, _STATE_DEPTH, raw=True)
        self._joint_sub = self.create_subscription(JointState, JOINT_STATES_TOPIC, self._on_joint_state, _STATE_DEPTH,
                                                   raw=True)
        self.create_subscription(Bool, EMERGENCY_STOP_TOPIC, self._on_emergency_stop, 10)
        self._cmd_topic = self.resolve_topic_name(CMD_VEL_TOPIC)
        self._cmd_sub = None
        self._read_cmd_vel = read_twist_stamped  # of the type subscribed to
        self._cmd_type: str | None = None

        self._heading: Heading | None = None  # (cos, sin) of the yaw from odom
        self._odom_stamp: int | None = None
        self._status = CommandStatus.NONE
        self._last_torque = self._torque_bytes.pack(0, _ZERO)
        self._gate_publishers = 0
        self._odom_publishers = 0
        self._output_readers = (0, 0)

        fixed_type = _FIXED_TYPES.get(v['cmd_vel_type'])
        if fixed_type is not None:
            self._subscribe_cmd_vel(fixed_type)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # also the tick that lets SIGINT through while no message arrives (a paused sim clock)
        self.create_timer(_GRAPH_POLL, self._poll_graph, clock=steady)
        poll = _LOCKSTEP_POLL if self._lockstep else min(_GRAPH_POLL, v['joint_state_timeout'] / _WATCHDOG_POLLS)
        self.create_timer(poll, lambda: self._timing.poll(self.get_clock().now().nanoseconds), clock=steady)
        self.get_logger().info(self._start_line())
        if v['thread_priority'] > 0:
            refused = prioritize_node_threads(v['thread_priority'])
            if refused:
                self.get_logger().info(f"threads keep normal scheduling (SCHED_FIFO {v['thread_priority']} "
                                       f'refused: {refused})')
        if fixed_type is None:
            self.get_logger().info(f'cmd_vel_type auto: the first publisher on {self._cmd_topic} decides '
                                   'between Twist and TwistStamped')
        self._report_loop()
        self._report_stop()

    def _start_odometry(self, prefix: str) -> None:
        """publish_odom: the odometry from the wheels, its publisher (and /tf), the reset service."""
        v = self._values
        self._odometry = WheelOdometry(base_parameters(v), v['odom_source'] == 'position', v['max_joint_rate'])
        self._odom_writer = OdometryWriter(prefix + FIXED_FRAME, self._base_frame, v['pose_covariance_diagonal'],
                                           v['twist_covariance_diagonal'])
        self._odom_pub = self.create_publisher(Odometry, ODOM_TOPIC, STREAM_DEPTH)
        self._tf = None
        if v['publish_odom_tf'] and TFMessage is None:
            self.get_logger().warning('publish_odom_tf: tf2_msgs is not installed here, so no /tf')
        elif v['publish_odom_tf']:
            self._tf = (TransformMessage(prefix + FIXED_FRAME, self._base_frame),
                        self.create_publisher(TFMessage, TF_TOPIC, STREAM_DEPTH))
        self.create_service(ResetState, 'reset_odometry', self._on_reset_odometry)

    def _start_line(self) -> str:
        v, gains = self._values, self._core.gains
        timing = ('lockstep, one step per joint state' if self._lockstep
                  else f"one step per joint state, dt from their stamps ({v['control_rate']:g} Hz expected)")
        odometry = f"; odom from the wheel {v['odom_source']}s" if v['publish_odom'] else ''
        return (f"controller running ({timing}); cmd_vel_type {v['cmd_vel_type']}, command_frame "
                f"{v['command_frame']}; K_P {gains.kp}, K_I {gains.ki}, K_D {gains.kd}; "
                f"max_wheel_torque {v['max_wheel_torque']:g} N m; torques as {v['torque_output']} on "
                f"{self._torque_pub.topic_name}{odometry}")

    def _warn(self, key: str | None, message: str) -> None:
        """A warning, at most once per ``_THROTTLE`` s for ``key`` (None: every time)."""
        if key is None:
            self.get_logger().warning(message)
        else:
            self._throttle(key, message)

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
        self._read_cmd_vel = read_twist_stamped if type_name == TWIST_STAMPED else read_twist
        self._cmd_sub = self.create_subscription(_TYPES[type_name], self._cmd_topic, self._on_cmd_vel, 10, raw=True)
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
            count = self._odom_sub.get_publisher_count() if self._odom_sub is not None else 0
            if self._odom_sub is not None and count != self._odom_publishers:
                self._odom_publishers = count
                self.get_logger().info(ODOM_MATCHED.format(count)
                                       + (': each joint state waits for its odom' if count else ''))
            readers = (self._torque_pub.get_subscription_count(), self._state_pub.get_subscription_count())
            if readers != self._output_readers:
                self._output_readers = readers
                self.get_logger().info(OUTPUTS_MATCHED.format(*readers))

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
            stamp = self._timing.latest_stamp
            return stamp if stamp is not None else 0
        return self.get_clock().now().nanoseconds

    def _frame_of(self, frame_id: str) -> str:
        frame = self._frames.get(frame_id)
        if frame is not None:
            return frame
        if frame_id:
            self._warn('frame_id', f"cmd_vel frame_id '{frame_id}' is neither {' nor '.join(self._frames)}: "
                       f"taken as command_frame {self._values['command_frame']}")
        return self._values['command_frame']

    def _on_cmd_vel(self, data: bytes) -> None:
        try:
            msg = self._read_cmd_vel(data)
        except ValueError as error:
            self._warn('cmd_vel bytes', f'cmd_vel ignored: {error}')
            return
        stamp = msg.stamp_ns
        if stamp is None:  # a Twist: valid from its arrival, in command_frame
            self._submit(VelocityCommand(self._now_ns(), self._values['command_frame'], msg.velocity))
            return
        if not self._lockstep:
            now = self._now_ns()
            if stamp == 0:
                self._warn('cmd_vel stamp zero', 'cmd_vel stamped zero: taken as stamped now')
                stamp = now
            stamp = min(stamp, now)  # a clock ahead of ours must not delay the command
        self._submit(VelocityCommand(stamp, self._frame_of(msg.frame_id), msg.velocity))

    def _submit(self, command: VelocityCommand) -> None:
        refusal = self._core.submit(command, self._now_ns())
        if refusal:
            self._warn(f'cmd_vel {refusal.kind}', f'cmd_vel ignored: {refusal.reason}')
        elif self._lockstep:
            self._timing.try_answer()
        else:
            self._timing.on_command()

    # ------------------------------------------------------------------ measured state

    def _on_odom(self, data: bytes) -> None:
        try:
            stamp, orientation = self._odom_bytes.read(data)
            heading = odometry_heading(orientation)
        except ValueError as error:
            self._warn('odom', f'odom ignored: {error}')
            return
        self._heading, self._odom_stamp = heading, stamp
        if self._lockstep:
            self._timing.try_answer()

    def _on_joint_state(self, data: bytes) -> None:
        try:
            state = self._joint_bytes.read(data)
            rates = self._reader.wheel_rates(state.names, state.velocity)
            positions = self._reader.wheel_positions(state.names, state.position) if self._odometry else None
        except ValueError as error:
            self._warn('joint_states', f'joint_states ignored: {error}')
            return
        if self._odometry is not None:
            self._update_odometry(state.stamp_ns, positions, rates)
        self._timing.on_state(state.stamp_ns, rates, self.get_clock().now().nanoseconds)

    def _update_odometry(self, stamp: int, positions: tuple[float, float, float] | None,
                         rates: tuple[float, float, float]) -> None:
        """publish_odom: the odometry at the joint state's stamp, published; its heading for the next step."""
        odometry = self._odometry
        if positions is None and odometry.from_positions:
            odometry.from_positions = False
            self.get_logger().warning('odom_source position: the joint states carry no positions; the odometry '
                                      'integrates their velocities instead')
        problem = odometry.update(stamp, positions or rates, rates)
        if problem:
            self._warn('odometry', f'odometry: {problem}')
            return
        self._publish_odometry()

    def _publish_odometry(self) -> None:
        pose = self._odometry.pose
        self._heading, self._odom_stamp = pose.heading, pose.stamp_ns
        qz, qw = sin_cos(0.5 * pose.yaw)  # rotation about z by yaw
        sec, nanosec = divmod(pose.stamp_ns, 1_000_000_000)
        self._odom_pub.publish(self._odom_writer.pack(sec, nanosec, pose.x, pose.y, qz, qw, *pose.twist))
        if self._tf is not None:
            message, publisher = self._tf
            publisher.publish(message.pack(sec, nanosec, pose.x, pose.y, qz, qw))

    def _on_reset_odometry(self, request: ResetState.Request, response: ResetState.Response) -> ResetState.Response:
        """Put the odometry at (x, y, yaw); it has no velocity to set, so the twist must be zero."""
        values = (request.x, request.y, request.yaw)
        twist = request.twist
        if not all_finite(values) or max(abs(request.x), abs(request.y)) > _MAX_ODOMETRY_POSITION \
                or abs(request.yaw) > math.pi:
            response.success, response.message = False, (f'pose {list(values)}: x and y must be finite within '
                                                         f'{_MAX_ODOMETRY_POSITION:g} m, |yaw| <= pi')
        elif any((twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z)):
            response.success, response.message = False, 'the odometry has no velocity to set: leave twist zero'
        else:
            self._odometry.reset(*values)
            self._publish_odometry()
            response.success = True
            response.message = f'odometry at x {values[0]:g} m, y {values[1]:g} m, yaw {values[2]:g} rad'
            self.get_logger().info(response.message)
        return response

    def _on_emergency_stop(self, msg: Bool) -> None:
        stopped = self._core.stopped
        self._core.emergency_stop(bool(msg.data), self._now_ns())
        if msg.data and not stopped:
            self.get_logger().warning('emergency stop: braking to rest within the acceleration limits, then zero '
                                      'torque until released and commanded again')
        elif not msg.data and stopped:
            self.get_logger().info('emergency stop released: the next command drives again')
        self._report_stop()

    def _report_stop(self) -> None:
        """The emergency stop on /diagnostics: WARN while it holds, OK otherwise."""
        stopped = self._core.stopped
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if stopped else DiagnosticStatus.OK,
            name=f'{self.get_fully_qualified_name()}: emergency stop', hardware_id=self._base_frame,
            message='engaged: braking or holding zero torque until released and commanded' if stopped else 'clear')
        diagnostics = DiagnosticArray(status=[status])
        diagnostics.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(diagnostics)

    def _missing_for(self, stamp: int) -> list[str]:
        """Lockstep: what the answer to the joint state at ``stamp`` still waits for."""
        missing = []
        newest = self._core.newest_command_stamp
        if (newest is None or newest < stamp) and self._stamped_publishers():
            missing.append('a cmd_vel stamped at or after it')
        odom_stamp = self._odom_stamp
        if (self._odom_sub is not None and (odom_stamp is None or odom_stamp < stamp)
                and self.count_publishers(self._odom_sub.topic_name)):
            missing.append('its odom')
        return missing

    # ------------------------------------------------------------------ output

    def _control(self, rates: Sequence[float], stamp: int, dt: float) -> None:
        self._publish(self._core.step(rates, self._now_ns(), self._heading, dt), rates, stamp)

    def _redo(self, rates: Sequence[float], stamp: int) -> None:
        step = self._core.restep(self._now_ns(), self._heading)
        if step is not None:
            self._publish(step, rates, stamp)

    def _publish(self, step: ControlStep, rates: Sequence[float], stamp: int) -> None:
        """The torque command and controller_state of a step for the joint state at ``stamp``."""
        if step.fault is not None:
            self._warn('control step', f'control step at {stamp * 1e-9:.3f} s: {step.fault}')
        pid = step.pid
        if not (all_finite(pid.torque) and math.isfinite(step.lyapunov)):
            self.get_logger().error(f'the step at {stamp * 1e-9:.3f} s gave torques {list(pid.torque)}: '
                                    'not published, controller reset')
            self._reset()
            return
        self._last_torque = self._torque_bytes.pack(stamp, pid.torque)
        self._torque_pub.publish(self._last_torque)
        self._state_pub.publish(self._state_bytes.pack(
            stamp, step.command, step.reference, rates, pid.error, pid.integral, pid.derivative, pid.torque,
            pid.saturated, step.lyapunov, step.lyapunov_rate))
        self._report(step.status)

    def _repeat(self) -> None:
        self._torque_pub.publish(self._last_torque)

    def _reset(self) -> None:
        self._core.reset()
        if self._lockstep:
            self._core.clear_commands()

    def _stop_output(self) -> None:
        """Missing joint states: one zero command (the output then waits for them)."""
        stamp = self._timing.latest_stamp
        self._torque_pub.publish(self._torque_bytes.pack(stamp if stamp is not None else self._now_ns(), _ZERO))

    def _report(self, status: CommandStatus) -> None:
        if (self._status is CommandStatus.EMERGENCY_STOP) != (status is CommandStatus.EMERGENCY_STOP):
            self._report_stop()  # the stop ended with a fresh command, or began
        if status is CommandStatus.TIMED_OUT and self._status is not CommandStatus.TIMED_OUT:
            self.get_logger().info(f"cmd_vel timed out (older than cmd_vel_timeout = "
                                   f"{self._values['cmd_vel_timeout']:g} s): reference zero, braking")
        elif status is CommandStatus.NO_POSE:
            self._warn('no pose', 'fixed-frame command but no odom received yet: reference zero')
        self._status = status

    # ------------------------------------------------------------------ parameters, shutdown

    def _on_parameters(self, changes: Mapping[str, Any]) -> None:
        """Apply accepted run-time changes (validated as a whole by omnibase_ros.parameters)."""
        if changes.keys() & set(GAIN_NAMES):
            self._core.set_gains(pid_gains(self._values))
            gains = self._core.gains
            self.get_logger().info(f'gains changed (bumpless): K_P {gains.kp}, K_I {gains.ki}, K_D {gains.kd}')
            self._report_loop()
        if 'max_wheel_torque' in changes:
            self._core.set_torque_limit(changes['max_wheel_torque'])
        if changes.keys() & set(LIMIT_NAMES):
            self._core.limits = command_limits(self._values)
        v = self._values
        self._core.command_timeout = v['cmd_vel_timeout']
        self._core.reject_linear_velocity = v['reject_linear_velocity']
        self._core.reject_angular_velocity = v['reject_angular_velocity']
        self._reader.max_rate = v['max_joint_rate']
        self._core.set_max_joint_rate(v['max_joint_rate'])
        if self._odometry is not None:
            self._odometry.max_rate = v['max_joint_rate']
            self._odom_writer.set_covariances(v['pose_covariance_diagonal'], v['twist_covariance_diagonal'])
        self._timing.state_timeout = v['joint_state_timeout']
        self._timing.lockstep_timeout = v['lockstep_timeout']

    def on_shutdown(self) -> None:
        """Last action before the node is destroyed: one zero-torque command, then a short grace.

        A reader takes a sample from the writer's memory: one destroyed before the reader got to it
        loses it (a third of the stops under two CPU burners without the grace). Fast DDS readers
        acknowledge only on the writer's periodic heartbeat (3 s), so the wait for acknowledgements
        mostly runs its full ``_SHUTDOWN_GRACE``.
        """
        self._stop_output()
        delivered = self._torque_pub.wait_for_all_acked(Duration(seconds=_SHUTDOWN_GRACE))
        self.get_logger().info('shutting down: zero torque sent' + ('' if delivered else ' (not acknowledged)'))


def main(args: list[str] | None = None) -> int:
    """``ros2 run omnibase_control controller``."""
    return run_node(ControllerNode, args)
