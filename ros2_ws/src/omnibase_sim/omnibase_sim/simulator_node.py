"""``ros2 run omnibase_sim simulator``: the simulated base on the ROS graph.

A physics thread integrates the port-Hamiltonian model (16)-(21) with the model's midpoint
integrator at ``physics_rate``, paces it against the monotonic clock at ``real_time_factor`` and
publishes the state topics every ``physics_rate / publish_rate`` steps and ``/clock`` every
``clock_period_steps`` steps and with each state, as CDR bytes packed by
:mod:`omnibase_sim.messages`.  Services, parameter changes and the
disturbance subscription run in the executor of the main thread and share one lock (a condition
variable) with the physics thread.  Torque commands are taken by the physics thread itself once
per wake-up (``steps_per_wakeup``) when running free (no executor wake-up, no contention for the
interpreter lock at the command rate) and delivered by the executor in lockstep, where the
physics thread sleeps until the awaited one arrives.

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

import threading
import time
import traceback
from collections.abc import Callable, Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from omnibase_model import BaseParameters, InputError
from omnibase_model.exceptions import StepRefusedError
from omnibase_msgs.msg import EnergyState, RollingForces, WheelTorqueCommand
from omnibase_msgs.srv import ResetState, StepSimulation
from omnibase_ros.conversions import time_to_ns
from omnibase_ros.entry_point import run_node, shutdown_trigger
from omnibase_ros.parameters import ParameterValueError, declare_parameters
from omnibase_ros.polling import NeverExecuted, taken_messages
from omnibase_ros.qos import STREAM_DEPTH
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from .commands import InputBounds, validate_reset, validate_torque, validate_wrench
from .description import urdf, wheel_joints
from .diagnostics import RateWindow
from .messages import StateMessages, clock_bytes
from .pacing import Pacer
from .parameters import PHYSICAL_PARAMETERS, SIMULATOR_PARAMETERS, rate_conflict
from .scheduling import set_thread_priority
from .simulation import NS_PER_S, Simulation

try:  # stock installs have tf2_msgs; the PyPI wheels do not
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None

__all__ = ['MAX_STEPS_PER_CALL', 'SimulatorNode', 'main']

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


_NAP_S = 0.01  # pacing sleeps up to this are uninterruptible time.sleep (cheaper than Event.wait)
_THROTTLE_S = 2.0


class SimulatorNode(Node):
    """The simulator; see the module docstring and ``config/simulator.yaml``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('simulator', **kwargs)
        p = declare_parameters(self, SIMULATOR_PARAMETERS, self._on_parameters_changed)
        reason = rate_conflict(p['physics_rate'], p['publish_rate'])
        if reason:
            raise ParameterValueError(f'publish_rate: {reason}')
        self.add_on_set_parameters_callback(self._check_publish_rate)
        self._physics_rate = p['physics_rate']
        self._period_steps = p['physics_rate'] // p['publish_rate']
        self._clock_period_steps = p['clock_period_steps']
        self._bounds = InputBounds(**{name: p[name] for name in InputBounds._fields})
        self._lockstep = p['lockstep']
        self._lockstep_timeout = p['lockstep_timeout']
        self._disturbance_duration = p['disturbance_duration']
        self._odom_frame = p['frame_prefix'] + 'odom'
        params = BaseParameters.from_mapping({spec.name: p[spec.name] for spec in PHYSICAL_PARAMETERS})
        self._sim = Simulation(params, p['physics_rate'], torque_limit=p['max_wheel_torque'],
                               command_timeout=p['command_timeout'],
                               pose=(p['initial_x'], p['initial_y'], p['initial_yaw']))
        self._messages = StateMessages(p['frame_prefix'], p['pose_covariance_diagonal'],
                                       p['twist_covariance_diagonal'],
                                       wheel_joints(params, p['frame_prefix']) if p['publish_wheel_tf'] else ())

        self._lock = threading.Condition()
        self._wake = threading.Event()
        self._paused = p['start_paused']
        self._started = False  # whether the initial /clock and state went out
        self.exit_code = 0
        self._stopping = False
        self._answered_ns: int | None = None  # header.stamp of the last valid command (lockstep)
        self._thread_priority = p['thread_priority']
        self._priority = 0  # the physics thread's current SCHED_FIFO priority (0: normal)
        self._pacer = Pacer(NS_PER_S / p['physics_rate'], p['real_time_factor'], self._nap,
                            steps_per_wakeup=p['steps_per_wakeup'], yield_unpaced=not self._lockstep)

        self._clock_pub = self.create_publisher(ClockMessage, '/clock', STREAM_DEPTH)
        self._odom_pub = self.create_publisher(Odometry, 'odom', STREAM_DEPTH)
        self._tf_pub = (self.create_publisher(TFMessage, '/tf', STREAM_DEPTH)
                        if TFMessage is not None and p['publish_tf'] else None)
        self._energy_pub = self.create_publisher(EnergyState, 'energy', STREAM_DEPTH)
        self._rolling_pub = self.create_publisher(RollingForces, 'rolling_forces', STREAM_DEPTH)
        self._joint_pub = self.create_publisher(JointState, 'joint_states', STREAM_DEPTH)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._description_pub = self.create_publisher(  # latched, as robot_state_publisher's
            String, 'robot_description', QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._description_pub.publish(String(data=urdf(params, p['frame_prefix'])))
        self._send_clock, self._send_odom, self._send_energy, self._send_rolling, self._send_joints = map(
            _raw_send, (self._clock_pub, self._odom_pub, self._energy_pub, self._rolling_pub, self._joint_pub))
        self._send_tf = _raw_send(self._tf_pub) if self._tf_pub is not None else None
        # Running free, the physics thread takes the commands itself at each step; in lockstep the
        # executor delivers them, so that the physics thread can sleep until the awaited one.
        self._command_sub = self.create_subscription(
            WheelTorqueCommand, 'wheel_torque_cmd', self._on_torque_command, 10,
            callback_group=None if self._lockstep else NeverExecuted())
        self.create_subscription(WrenchStamped, 'disturbance', self._on_disturbance, 10)
        self.create_service(ResetState, 'reset', self._on_reset)
        self.create_service(Trigger, 'pause', self._on_pause)
        self.create_service(Trigger, 'resume', self._on_resume)
        self.create_service(StepSimulation, 'step', self._on_step)
        self._rate_window = RateWindow()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['diagnostics_period'], self._report_diagnostics, clock=steady)

        self._shut_down = shutdown_trigger(self)
        self._thread = threading.Thread(target=self._run, name='physics', daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'simulating at {self._physics_rate} Hz, state at {p["publish_rate"]} Hz, real-time factor '
            f'{p["real_time_factor"]}{", lockstep" if self._lockstep else ""}'
            f'{", paused" if self._paused else ""}')

    # --- physics thread -------------------------------------------------------------------------

    def _run(self) -> None:
        try:
            with self._lock:  # started paused: the first state goes out on resume, to whoever is there then
                self._lock.wait_for(lambda: not self._paused or self._stopping)
            if self._stopping or (self._lockstep and not self._wait_for_peers()):
                return
            with self._lock:
                self._publish_initial_state()
            self._pacer.restart()
            while self._next_step():
                pass
        except Exception:  # noqa: BLE001 - the thread must not die silently
            if self.context.ok() and not self._stopping:
                self.get_logger().fatal(f'physics thread failed; shutting down\n{traceback.format_exc()}')
                self.exit_code = 1
                self._shut_down()

    def _wait_for_peers(self) -> bool:
        """Lockstep: hold t = 0 until joint_states has a reader and wheel_torque_cmd a writer."""
        self.get_logger().info('lockstep: waiting for a subscriber of joint_states and a publisher '
                               'of wheel_torque_cmd')
        while not self._stopping:
            if self._joint_pub.get_subscription_count() and self._command_sub.get_publisher_count():
                return True
            time.sleep(_NAP_S)
        return False

    def _next_step(self) -> bool:
        """Pace, wait for the lockstep answer, run one step; False once stopping."""
        if self._paused:  # read without the lock, then waited for under it
            with self._lock:
                self._lock.wait_for(lambda: not self._paused or self._stopping)
            self._pacer.restart()
        if self._stopping:
            return False
        if self._wake.is_set():
            self._wake.clear()
        self._schedule()
        if self._pacer.wait() is None:
            return True  # woken by a pause, a rate change or the stop: look again
        with self._lock:
            boundary = self._sim.steps % self._period_steps == 0
            if self._paused or self._stopping or (self._lockstep and boundary and not self._await_answer()):
                return not self._stopping
            self._advance(latch=boundary or not self._lockstep, take_commands=self._pacer.wakeup)
        return True

    def _schedule(self) -> None:
        """SCHED_FIFO at thread_priority while paced, normal scheduling when unpaced (factor 0)."""
        wanted = self._thread_priority if self._pacer.factor > 0 else 0
        if wanted == self._priority:
            return
        reason = set_thread_priority(wanted)
        if reason and wanted:
            self.get_logger().info(f'physics thread keeps normal scheduling (SCHED_FIFO {wanted} refused: '
                                   f'{reason}); late steps are likelier on a loaded machine')
        self._priority = wanted

    def _await_answer(self) -> bool:
        """Lockstep (lock held, released while waiting): the command stamped with the current sim time.

        False when paused or stopped meanwhile; after ``lockstep_timeout`` logged and True.
        """
        now = self._sim.time_ns
        if self._answered_ns == now:
            return True
        answered = self._lock.wait_for(
            lambda: self._answered_ns == now or self._paused or self._stopping, self._lockstep_timeout)
        if self._paused or self._stopping:
            return False
        if not answered:
            self.get_logger().warning(
                f'lockstep: no wheel_torque_cmd stamped {now / NS_PER_S:.6f} s within '
                f'{self._lockstep_timeout} s; going on with the held torque')
        self._pacer.restart()
        return True

    def _take_commands(self) -> None:
        """Handle the torque commands that arrived (lock held) when no executor runs them.

        Taking them here keeps the main thread (and its share of the interpreter lock) out of the
        100-1000 Hz command stream.
        """
        for msg, _ in taken_messages(self._command_sub):
            self._on_torque_command(msg)

    def _advance(self, latch: bool, take_commands: bool) -> None:
        """One physics step (lock held): apply pending inputs, integrate, publish /clock and the state.

        Running free, the commands that arrived are taken when ``take_commands`` (once per wake-up
        of the pacer, and at the start of each step call).
        """
        sim = self._sim
        if take_commands and not self._lockstep:
            self._take_commands()
        if latch:
            sim.latch()
        try:
            expired = sim.step()
        except StepRefusedError as error:
            self.get_logger().error(f'physics: {error}; inputs dropped', throttle_duration_sec=_THROTTLE_S)
            expired = False
        if expired:
            self.get_logger().warning(
                f'no wheel_torque_cmd for more than command_timeout = {sim.command_timeout} s: zero torque',
                throttle_duration_sec=_THROTTLE_S)  # a tiny timeout expires every command
        state_due = sim.steps % self._period_steps == 0
        if state_due or sim.steps % self._clock_period_steps == 0:
            self._send_clock(clock_bytes(sim.time_ns))
        if state_due:
            self._publish_state()

    def _publish_initial_state(self) -> None:
        """/clock and the state at the start time, once: on the first resume or the first step call."""
        if not self._started:
            self._started = True
            self._send_clock(clock_bytes(self._sim.time_ns))
            self._publish_state()

    def _publish_state(self) -> None:
        """odom, /tf, energy, rolling_forces, joint_states at the current sim time (lock held)."""
        payloads = self._messages.serialize(self._sim.snapshot(), transform=self._send_tf is not None)
        self._send_odom(payloads.odometry)
        if self._send_tf is not None:
            self._send_tf(payloads.transform)
        self._send_energy(payloads.energy)
        self._send_rolling(payloads.rolling_forces)
        self._send_joints(payloads.joint_state)

    def _nap(self, seconds: float) -> bool:
        """Pacing sleep; True when woken early (stop, pause, new real-time factor)."""
        if seconds <= _NAP_S:
            time.sleep(seconds)
            return False
        return self._wake.wait(seconds)

    # --- inputs (the executor; commands when running free: the physics thread) -----------------

    def _on_torque_command(self, msg: WheelTorqueCommand) -> None:
        try:
            torque = validate_torque(msg.torque)
        except InputError as error:
            self.get_logger().warning(f'dropped wheel_torque_cmd: {error}', throttle_duration_sec=_THROTTLE_S)
            return
        with self._lock:
            clipped = self._sim.command(torque)
            self._answered_ns = time_to_ns(msg.header.stamp)
            self._lock.notify_all()
        if clipped:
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
        with self._lock:
            self._sim.push(wrench, self._disturbance_duration)

    # --- services -------------------------------------------------------------------------------

    def _on_reset(self, request: ResetState.Request, response: ResetState.Response) -> ResetState.Response:
        try:
            pose, twist = validate_reset((request.x, request.y, request.yaw), request.twist, self._bounds)
        except InputError as error:
            self.get_logger().warning(f'refused reset: {error}', throttle_duration_sec=_THROTTLE_S)
            response.success, response.message = False, f'refused: {error}'
            return response
        with self._lock:
            self._sim.reset(pose, twist)
        response.success = True
        response.message = f'reset to x={request.x}, y={request.y}, yaw={request.yaw}'
        return response

    def _on_pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._set_paused(True, response)

    def _on_resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._set_paused(False, response)

    def _set_paused(self, paused: bool, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            was = self._paused
            self._paused = paused
            self._lock.notify_all()
            now = self._sim.time_ns / NS_PER_S
        self._wake.set()
        word = 'paused' if paused else 'running'
        response.success = True
        response.message = f'{"already " if was == paused else ""}{word} at t = {now:.6f} s'
        return response

    def _on_step(self, request: StepSimulation.Request,
                 response: StepSimulation.Response) -> StepSimulation.Response:
        with self._lock:
            if not self._paused:
                response.success, response.message = False, 'refused: pause the simulation first'
            elif request.steps > MAX_STEPS_PER_CALL:
                response.success = False
                response.message = f'refused: at most {MAX_STEPS_PER_CALL} steps per call'
            else:
                self._publish_initial_state()
                for k in range(request.steps):
                    self._advance(latch=not self._lockstep or self._sim.steps % self._period_steps == 0,
                                  take_commands=k == 0)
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
        with self._lock:
            if 'publish_rate' in changes:
                self._period_steps = self._physics_rate // changes['publish_rate']
            if 'real_time_factor' in changes:
                self._pacer.factor = changes['real_time_factor']
            self._pacer.steps_per_wakeup = changes.get('steps_per_wakeup', self._pacer.steps_per_wakeup)
            if 'command_timeout' in changes:
                self._sim.command_timeout = changes['command_timeout']
            if 'max_wheel_torque' in changes:
                self._sim.torque_limit = changes['max_wheel_torque']
            self._lockstep_timeout = changes.get('lockstep_timeout', self._lockstep_timeout)
            self._disturbance_duration = changes.get('disturbance_duration', self._disturbance_duration)
            self._clock_period_steps = changes.get('clock_period_steps', self._clock_period_steps)
            self._bounds = self._bounds._replace(**{k: v for k, v in changes.items() if k in InputBounds._fields})
            if {'pose_covariance_diagonal', 'twist_covariance_diagonal'} & set(changes):
                self._messages.set_covariances(self.get_parameter('pose_covariance_diagonal').value,
                                               self.get_parameter('twist_covariance_diagonal').value)
        self._wake.set()

    def _report_diagnostics(self) -> None:
        """Real-time factor and late steps since the last report: a log line and /diagnostics."""
        with self._lock:
            sim_ns, paused = self._sim.time_ns, self._paused
            report = self._rate_window.report(sim_ns, self._pacer.paced_steps, self._pacer.late_steps,
                                              self._pacer.factor, paused)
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
        with self._lock:
            if self._stopping:
                return
            self._stopping = True
            self._lock.notify_all()
        self._wake.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self.get_logger().info(
            f'stopped at sim time {self._sim.time_ns / NS_PER_S:.3f} s after {self._sim.steps} steps, '
            f'{self._pacer.late_steps} of {self._pacer.paced_steps} paced steps late')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_sim simulator``."""
    return run_node(SimulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
