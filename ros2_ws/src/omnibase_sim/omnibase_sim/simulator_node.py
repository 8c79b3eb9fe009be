"""``ros2 run omnibase_sim simulator``: the simulated base on the ROS graph.

A physics thread (:class:`omnibase_sim.physics_loop.PhysicsLoop`, which holds the pacing, pause
and step and lockstep protocol) integrates the port-Hamiltonian model (16)-(21) with the model's
midpoint integrator at ``physics_rate``, paces it against the monotonic clock at
``real_time_factor`` and publishes through this node the state topics every ``physics_rate /
publish_rate`` steps and ``/clock`` every ``clock_period_steps`` steps and with each state, as
CDR bytes packed by :mod:`omnibase_sim.messages`.  This node wires the loop to the graph:
services, parameter changes and the disturbance subscription run in the executor of the main
thread and go through the loop's lock.  Torque commands, read as CDR bytes, are taken by the
physics thread itself once per wake-up (``steps_per_wakeup``) when running free (no executor
wake-up, no contention for the interpreter lock at the command rate) and delivered by the
executor in lockstep, where the physics thread sleeps until the awaited one arrives.  They come
as omnibase_msgs/WheelTorqueCommand on ``wheel_torque_cmd`` (``torque_input: wheel_torque_cmd``, the
default) or as std_msgs/Float64MultiArray, three entries in joint order, on
``effort_controller/commands`` (``float64_array``: what ros2_control's
effort_controllers/JointGroupEffortController takes); ``torque_topic`` names another topic.  An
array has no stamp, so lockstep refuses it at start.  The ground-truth odometry goes out on
``odom_topic`` (``odom``; bringup moves it to ``ground_truth/odom`` when the controller publishes
odom from the wheels).

While no torque command is held (before the first, after a reset, after ``command_timeout``) the
wheels coast (``command_timeout_action: coast``, zero torque) or are braked (``brake``: a
short-circuit damping ``-brake_damping * Omega_r`` per wheel, integrated as the axle friction is;
:class:`omnibase_sim.simulation.Simulation`).

joint_states carries the exact wheel angles and rates unless the simulated driver hardware is on
(:mod:`omnibase_sim.joint_state_sensor`, every effect off by default): ``encoder_resolution``
quantises the positions and takes the velocities from their differences, ``joint_state_noise``
(seeded by ``noise_seed``) adds Gaussian noise to the velocities, ``joint_state_delay`` publishes
each state later (stamped with its measurement time) and ``joint_state_drop`` loses a fraction of
them.  Lockstep refuses a delay or drops at start (its protocol needs every state at its time); odom,
energy, rolling_forces and /tf stay exact and on time.

Inputs take effect at the next physics step (commands running free: at the next wake-up); in
lockstep at the next control-period boundary, so that the trajectory depends only on the
commands, not on when they arrive.  A wrench on ``disturbance`` (force and torque in the fixed
frame ``odom``, header.frame_id ``odom`` or empty) acts for ``disturbance_duration`` s of sim
time from then on, and replaces the previous one.

Hostile input is refused at the boundary: non-finite values, wrong shapes, and finite values
beyond the ``max_*`` parameters (one throttled warning naming the field; a service answers
success = false with the reason).  Should a step still produce a non-finite or huge state, the
simulation keeps its last good state and drops the inputs (one throttled error); the physics
thread goes on.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from omnibase_model import BaseParameters, InputError
from omnibase_msgs.msg import EnergyState, RollingForces, WheelTorqueCommand
from omnibase_msgs.srv import ResetState, StepSimulation
from omnibase_ros.contract import (CLOCK_TOPIC, DIAGNOSTICS_TOPIC, DISTURBANCE_TOPIC, ENERGY_TOPIC, FIXED_FRAME,
                                   JOINT_STATES_TOPIC, ROBOT_DESCRIPTION_TOPIC, ROLLING_FORCES_TOPIC, TF_TOPIC,
                                   torque_topic)
from omnibase_ros.entry_point import run_node, shutdown_trigger
from omnibase_ros.parameters import ParameterValueError, declare_parameters
from omnibase_ros.polling import NeverExecuted, taken_messages
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_ros.qos import STREAM_DEPTH
from omnibase_ros.realtime import set_thread_priority
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from .input_checks import InputBounds, validate_effort_array, validate_reset, validate_torque, validate_wrench
from .description import urdf, wheel_joints
from .diagnostics import RateWindow
from .messages import StateMessages, clock_bytes, read_effort_array, read_torque_command
from .physics_loop import LoopEvent, PhysicsLoop
from .simulation import NS_PER_S, Simulation
from .simulator_parameters import SIMULATOR_PARAMETERS, lockstep_conflict, rate_conflict

if TYPE_CHECKING:
    from .joint_state_sensor import JointStateSensor

try:  # stock installs have tf2_msgs; the PyPI wheels do not
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None

__all__ = ['MATCHED_LINE', 'MAX_STEPS_PER_CALL', 'SimulatorNode', 'peers_matched', 'main']

MAX_STEPS_PER_CALL = 100_000
"""Largest ``step`` request (about a second of work): the call runs in the executor, which answers
nothing else meanwhile."""


def _raw_send(publisher: Publisher) -> Callable[[bytes], None]:
    """``publisher``'s publish of CDR bytes, without rclpy's per-call dispatch.

    ``Publisher.publish`` checks the message type and enters the handle's context on each call,
    about 1 us, 5 us per physics step with the state at 1 kHz.  The physics thread publishes only
    bytes, and stops before the node destroys its publishers.
    """
    return publisher.handle.publish_raw


_THROTTLE_S = 2.0
_MATCH_POLL_S = 0.1  # s, wall: lockstep, looks at the matched peers

MATCHED_LINE = ('lockstep: matched {} /clock, {} joint_states and {} odom subscriber(s), '
                '{} wheel_torque_cmd publisher(s); {} energy and {} rolling_forces subscriber(s)')
"""The simulator's log line (lockstep) whenever these counts change."""
_MATCHED = re.compile(re.escape(MATCHED_LINE).replace(r'\{\}', r'(\d+)'))


def peers_matched(output: str, needed: Sequence[int]) -> bool:
    """Whether the last :data:`MATCHED_LINE` in a simulator's ``output`` counts at least ``needed``
    (/clock, joint_states and odom readers, wheel_torque_cmd writers, then optionally energy and
    rolling_forces readers); False before the first."""
    lines = _MATCHED.findall(output)
    return bool(lines) and all(int(have) >= need for have, need in zip(lines[-1], needed))


class SimulatorNode(Node):
    """The simulator; see the module docstring and ``config/simulator.yaml``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('simulator', **kwargs)
        p = declare_parameters(self, SIMULATOR_PARAMETERS, self._on_parameters_changed)
        reason = rate_conflict(p['physics_rate'], p['publish_rate'])
        if reason:
            raise ParameterValueError(f'publish_rate: {reason}')
        reason = lockstep_conflict(p)
        if reason:
            raise ParameterValueError(reason)
        self.add_on_set_parameters_callback(self._check_publish_rate)
        self._physics_rate = p['physics_rate']
        self._bounds = InputBounds(**{name: p[name] for name in InputBounds._fields})
        lockstep = p['lockstep']
        self._disturbance_duration = p['disturbance_duration']
        self._odom_frame = p['frame_prefix'] + FIXED_FRAME
        params = BaseParameters.from_mapping({spec.name: p[spec.name] for spec in PHYSICAL_PARAMETERS})
        self._sim = Simulation(params, p['physics_rate'], torque_limit=p['max_wheel_torque'],
                               command_timeout=p['command_timeout'],
                               pose=(p['initial_x'], p['initial_y'], p['initial_yaw']),
                               timeout_action=p['command_timeout_action'], brake_damping=p['brake_damping'])
        self._messages = StateMessages(p['frame_prefix'], p['pose_covariance_diagonal'],
                                       p['twist_covariance_diagonal'],
                                       wheel_joints(params, p['frame_prefix']) if p['publish_wheel_tf'] else ())
        self._sensor: JointStateSensor | None = None
        """The simulated driver's joint states; None: the exact ones, at once (the default)."""
        if any(p[name] for name in ('encoder_resolution', 'joint_state_noise', 'joint_state_delay',
                                    'joint_state_drop')):
            from .joint_state_sensor import JointStateSensor  # only then: the default process stays as it was
            self._sensor = JointStateSensor(p['encoder_resolution'], p['joint_state_noise'],
                                            round(p['joint_state_delay'] * NS_PER_S), p['joint_state_drop'],
                                            p['noise_seed'])
        self.exit_code = 0

        self._clock_pub = self.create_publisher(ClockMessage, CLOCK_TOPIC, STREAM_DEPTH)
        self._odom_pub = self.create_publisher(Odometry, p['odom_topic'], STREAM_DEPTH)
        self._tf_pub = (self.create_publisher(TFMessage, TF_TOPIC, STREAM_DEPTH)
                        if TFMessage is not None and p['publish_tf'] else None)
        self._energy_pub = self.create_publisher(EnergyState, ENERGY_TOPIC, STREAM_DEPTH)
        self._rolling_pub = self.create_publisher(RollingForces, ROLLING_FORCES_TOPIC, STREAM_DEPTH)
        self._joint_pub = self.create_publisher(JointState, JOINT_STATES_TOPIC, STREAM_DEPTH)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._description_pub = self.create_publisher(  # latched, as robot_state_publisher's
            String, ROBOT_DESCRIPTION_TOPIC, QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._description_pub.publish(String(data=urdf(params, p['frame_prefix'])))
        self._send_clock, self._send_odom, self._send_energy, self._send_rolling, self._send_joints = map(
            _raw_send, (self._clock_pub, self._odom_pub, self._energy_pub, self._rolling_pub, self._joint_pub))
        self._send_tf = _raw_send(self._tf_pub) if self._tf_pub is not None else None
        # Running free, the physics thread takes the commands itself at each step; in lockstep the
        # executor delivers them, so that the physics thread can sleep until the awaited one.
        arrays = p['torque_input'] == 'float64_array'
        self._on_command = self._on_effort_array if arrays else self._on_torque_command
        self._command_sub = self.create_subscription(
            Float64MultiArray if arrays else WheelTorqueCommand, torque_topic(p['torque_input'], p['torque_topic']),
            self._on_command, 10,
            callback_group=None if lockstep else NeverExecuted(), raw=True)
        self.create_subscription(WrenchStamped, DISTURBANCE_TOPIC, self._on_disturbance, 10)
        self.create_service(ResetState, 'reset', self._on_reset)
        self.create_service(Trigger, 'pause', self._on_pause)
        self.create_service(Trigger, 'resume', self._on_resume)
        self.create_service(StepSimulation, 'step', self._on_step)
        self._rate_window = RateWindow()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['diagnostics_period'], self._report_diagnostics, clock=steady)
        self._matches: tuple[int, ...] = ()
        if lockstep:
            self.create_timer(_MATCH_POLL_S, self._report_matches, clock=steady)

        self._shut_down = shutdown_trigger(self)
        logger = self.get_logger()
        loggers = {  # one call site each: rclpy throttles per call site
            LoopEvent.INFO: lambda text: logger.info(text),
            LoopEvent.LOCKSTEP_TIMEOUT: lambda text: logger.warning(text),
            LoopEvent.STEP_REFUSED: lambda text: logger.error(text, throttle_duration_sec=_THROTTLE_S),
            LoopEvent.TORQUE_EXPIRED: lambda text: logger.warning(text, throttle_duration_sec=_THROTTLE_S),
        }
        self._loop = PhysicsLoop(
            self._sim, lockstep=lockstep, start_paused=p['start_paused'], real_time_factor=p['real_time_factor'],
            steps_per_wakeup=p['steps_per_wakeup'], state_period_steps=p['physics_rate'] // p['publish_rate'],
            clock_period_steps=p['clock_period_steps'], lockstep_timeout=p['lockstep_timeout'],
            thread_priority=p['thread_priority'], publish_clock=self._publish_clock,
            publish_state=self._publish_state if self._sensor is None else self._publish_measured_state,
            take_commands=self._take_commands, peers_ready=self._peers_ready,
            set_priority=set_thread_priority, log=lambda event, text: loggers[event](text),
            on_failure=self._on_physics_failure)
        self._loop.start()
        logger.info(
            f'simulating at {self._physics_rate} Hz, state at {p["publish_rate"]} Hz, real-time factor '
            f'{p["real_time_factor"]}{", lockstep" if lockstep else ""}'
            f'{", paused" if p["start_paused"] else ""}'
            f'{f", torques as Float64MultiArray on {self._command_sub.topic_name}" if arrays else ""}'
            f'{f", joint states {_sensor_summary(self._sensor)}" if self._sensor is not None else ""}')

    # --- the physics loop's callbacks (physics thread, or the executor in a step call; lock held) ---

    def _publish_clock(self, time_ns: int) -> None:
        self._send_clock(clock_bytes(time_ns))

    def _publish_state(self) -> None:
        """odom, /tf, energy, rolling_forces, joint_states at the current sim time."""
        payloads = self._messages.serialize(self._sim.snapshot(), transform=self._send_tf is not None)
        self._send_odom(payloads.odometry)
        if self._send_tf is not None:
            self._send_tf(payloads.transform)
        self._send_energy(payloads.energy)
        self._send_rolling(payloads.rolling_forces)
        self._send_joints(payloads.joint_state)

    def _publish_measured_state(self) -> None:
        """As :meth:`_publish_state`, but joint_states are those of the simulated driver due now."""
        snap = self._sim.snapshot()
        payloads = self._messages.serialize(snap, transform=self._send_tf is not None)
        self._send_odom(payloads.odometry)
        if self._send_tf is not None:
            self._send_tf(payloads.transform)
        self._send_energy(payloads.energy)
        self._send_rolling(payloads.rolling_forces)
        for reading in self._sensor.measure(snap.time_ns, snap.wheel_angles, snap.observed.wheel_rates,
                                            snap.torque):
            self._send_joints(self._messages.joint_state(reading))

    def _take_commands(self) -> None:
        """Handle the torque commands that arrived, when no executor runs them (running free).

        Taking them in the physics thread keeps the main thread (and its share of the interpreter
        lock) out of the 100-1000 Hz command stream.
        """
        for msg, _ in taken_messages(self._command_sub):
            self._on_command(msg)

    def _peers_ready(self) -> bool:
        return bool(self._joint_pub.get_subscription_count() and self._command_sub.get_publisher_count())

    def _report_matches(self) -> None:
        """Lockstep: a log line whenever the matched peers change (an orchestrator resumes once they are all there)."""
        matches = (self._clock_pub.get_subscription_count(), self._joint_pub.get_subscription_count(),
                   self._odom_pub.get_subscription_count(), self._command_sub.get_publisher_count(),
                   self._energy_pub.get_subscription_count(), self._rolling_pub.get_subscription_count())
        if matches != self._matches:
            self._matches = matches
            self.get_logger().info(MATCHED_LINE.format(*matches))

    def _on_physics_failure(self, trace: str) -> None:
        if self.context.ok():
            self.get_logger().fatal(f'physics thread failed; shutting down\n{trace}')
            self.exit_code = 1
            self._shut_down()

    # --- inputs (the executor; commands when running free: the physics thread) -----------------

    def _on_torque_command(self, data: bytes) -> None:
        try:
            stamp, values = read_torque_command(data)
            torque = validate_torque(values)
        except ValueError as error:  # CdrError, InputError
            self.get_logger().warning(f'dropped wheel_torque_cmd: {error}', throttle_duration_sec=_THROTTLE_S)
            return
        if self._loop.command(torque, stamp):
            self.get_logger().warning(
                f'wheel torque {torque} clipped to +-max_wheel_torque = {self._sim.torque_limit} N m',
                throttle_duration_sec=_THROTTLE_S)

    def _on_effort_array(self, data: bytes) -> None:
        """A std_msgs/Float64MultiArray of the three torques (``torque_input: float64_array``); no stamp."""
        try:
            torque = validate_effort_array(read_effort_array(data))
        except ValueError as error:  # CdrError, InputError
            self.get_logger().warning(f'dropped {self._command_sub.topic_name}: {error}',
                                      throttle_duration_sec=_THROTTLE_S)
            return
        if self._loop.command(torque, -1):  # never a lockstep answer (refused at start)
            self.get_logger().warning(
                f'wheel torque {torque} clipped to +-max_wheel_torque = {self._sim.torque_limit} N m',
                throttle_duration_sec=_THROTTLE_S)

    def _on_disturbance(self, msg: WrenchStamped) -> None:
        if msg.header.frame_id not in ('', self._odom_frame):
            self.get_logger().warning(
                f"dropped disturbance: frame_id '{msg.header.frame_id}' is not the fixed frame "
                f"'{self._odom_frame}'", throttle_duration_sec=_THROTTLE_S)
            return
        try:
            wrench = validate_wrench(msg.wrench, self._bounds)
        except InputError as error:
            self.get_logger().warning(f'dropped disturbance: {error}', throttle_duration_sec=_THROTTLE_S)
            return
        self._loop.push(wrench, self._disturbance_duration)

    # --- services -------------------------------------------------------------------------------

    def _on_reset(self, request: ResetState.Request, response: ResetState.Response) -> ResetState.Response:
        try:
            pose, twist = validate_reset((request.x, request.y, request.yaw), request.twist, self._bounds)
        except InputError as error:
            self.get_logger().warning(f'refused reset: {error}', throttle_duration_sec=_THROTTLE_S)
            response.success, response.message = False, f'refused: {error}'
            return response
        with self._loop.turn:
            self._loop.reset(pose, twist)
            if self._sensor is not None:
                self._sensor.restart()
        response.success = True
        response.message = f'reset to x={request.x}, y={request.y}, yaw={request.yaw}'
        return response

    def _on_pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._set_paused(True, response)

    def _on_resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._set_paused(False, response)

    def _set_paused(self, paused: bool, response: Trigger.Response) -> Trigger.Response:
        with self._loop.turn:
            changed = self._loop.pause() if paused else self._loop.resume()
            now = self._sim.time_ns / NS_PER_S
        word = 'paused' if paused else 'running'
        response.success = True
        response.message = f'{"" if changed else "already "}{word} at t = {now:.6f} s'
        return response

    def _on_step(self, request: StepSimulation.Request,
                 response: StepSimulation.Response) -> StepSimulation.Response:
        with self._loop.turn:
            if request.steps > MAX_STEPS_PER_CALL:
                response.success = False
                response.message = f'refused: at most {MAX_STEPS_PER_CALL} steps per call'
            elif not self._loop.step(request.steps):
                response.success, response.message = False, 'refused: pause the simulation first'
            else:
                response.success = True
                response.message = f'stepped {request.steps}, t = {self._sim.time_ns / NS_PER_S:.6f} s'
            response.step_count = self._sim.steps_since_reset
        return response

    # --- parameters and diagnostics -------------------------------------------------------------

    def _check_publish_rate(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name == 'publish_rate' and isinstance(param.value, int):
                reason = rate_conflict(self._physics_rate, param.value)
                if reason:
                    return SetParametersResult(successful=False, reason=f'publish_rate: {reason}')
        return SetParametersResult(successful=True)

    def _on_parameters_changed(self, changes: Mapping[str, Any]) -> None:
        loop, pacer = self._loop, self._loop.pacer
        with loop.turn:
            if 'publish_rate' in changes:
                loop.state_period_steps = self._physics_rate // changes['publish_rate']
            if 'real_time_factor' in changes:
                pacer.factor = changes['real_time_factor']
            pacer.steps_per_wakeup = changes.get('steps_per_wakeup', pacer.steps_per_wakeup)
            if 'command_timeout' in changes:
                self._sim.command_timeout = changes['command_timeout']
            if 'max_wheel_torque' in changes:
                self._sim.torque_limit = changes['max_wheel_torque']
            if 'command_timeout_action' in changes:
                self._sim.timeout_action = changes['command_timeout_action']
            if 'brake_damping' in changes:
                self._sim.brake_damping = changes['brake_damping']
            loop.lockstep_timeout = changes.get('lockstep_timeout', loop.lockstep_timeout)
            self._disturbance_duration = changes.get('disturbance_duration', self._disturbance_duration)
            loop.clock_period_steps = changes.get('clock_period_steps', loop.clock_period_steps)
            self._bounds = self._bounds._replace(**{k: v for k, v in changes.items() if k in InputBounds._fields})
            if {'pose_covariance_diagonal', 'twist_covariance_diagonal'} & set(changes):
                self._messages.set_covariances(self.get_parameter('pose_covariance_diagonal').value,
                                               self.get_parameter('twist_covariance_diagonal').value)
        loop.wake()

    def _report_diagnostics(self) -> None:
        """Real-time factor and late steps since the last report: a log line and /diagnostics."""
        pacer = self._loop.pacer
        with self._loop.turn:
            sim_ns = self._sim.time_ns
            report = self._rate_window.report(sim_ns, pacer.paced_steps, pacer.late_steps, pacer.factor,
                                              self._loop.paused)
        self.get_logger().info(report.summary())
        self._diagnostics_pub.publish(report.diagnostics(f'{self.get_fully_qualified_name()}: physics', sim_ns))

    # --- shutdown -------------------------------------------------------------------------------

    def on_shutdown(self) -> None:
        """Stop the physics thread (called by run_node before the node is destroyed)."""
        self._stop_physics()

    def destroy_node(self) -> None:
        self._stop_physics()
        super().destroy_node()

    def _stop_physics(self) -> None:
        if self._loop.stop():
            pacer = self._loop.pacer
            self.get_logger().info(
                f'stopped at sim time {self._sim.time_ns / NS_PER_S:.3f} s after {self._sim.steps} steps, '
                f'{pacer.late_steps} of {pacer.paced_steps} paced steps late')


def _sensor_summary(sensor: JointStateSensor) -> str:
    """The simulated driver's effects, for the start-up line."""
    parts = [f'encoder {sensor.encoder_resolution} counts/rev' if sensor.encoder_resolution else '',
             f'noise {sensor.noise:g} rad/s' if sensor.noise else '',
             f'delay {sensor.delay_ns / NS_PER_S:g} s' if sensor.delay_ns else '',
             f'drop {sensor.drop:g}' if sensor.drop else '']
    return ', '.join(part for part in parts if part)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_sim simulator``."""
    return run_node(SimulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
