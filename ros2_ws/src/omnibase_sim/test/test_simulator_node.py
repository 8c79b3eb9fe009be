"""The simulator process on the ROS graph, driven from a test node as a user would drive it.

What only a graph shows: the wiring of topics, services and parameters to the physics loop, the
lockstep run against the offline integrator and under load.  The protocol's logic (start, pause
and step, lockstep waits, publication periods) is tested without ROS in ``test_physics_loop.py``.
"""
from __future__ import annotations

import math
import signal
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ros_harness import INSTALL, NodeProcess, call_until_answered, spin_until

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.slow
from omnibase_model import (BaseParameters, MidpointIntegrator, chassis_to_world, newton_dynamics,  # noqa: E402
                            world_to_chassis)
from omnibase_ros.conversions import quaternion_to_yaw, time_to_ns  # noqa: E402
from rclpy.duration import Duration  # noqa: E402

MS = 1_000_000


def _offline(params: BaseParameters, state: list[float], torque: list[float], steps: int, rate: int) -> list[float]:
    """The model's integrator run offline, as the simulator should have run it."""
    integrator = MidpointIntegrator(params, 1.0 / rate)
    state = list(state)
    for _ in range(steps):
        integrator.step(state, [0.0, 0.0, 0.0, *torque])
    return state


def _odom_vector(msg) -> list[float]:
    pose, twist = msg.pose.pose, msg.twist.twist
    return [pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation),
            twist.linear.x, twist.linear.y, twist.angular.z]


def _expected_odom(params: BaseParameters, state: list[float]) -> list[float]:
    qdot = np.array(state[3:6]) / np.array(params.mass_matrix_diagonal)  # ptilde = M qdot (19)
    yaw = math.remainder(state[2], 2 * math.pi)
    return [state[0], state[1], yaw, *world_to_chassis(state[2], qdot).tolist()]  # eta = R qdot (1)


def _drive_lockstep(client, law, periods: int, timeout: float = 120.0) -> None:
    """Answer every joint state with ``law(joint_state)``, stamped with its stamp, ``periods`` times.

    The first answer waits until the simulator has matched every subscription of the client: it
    holds t = 0 for the joint states and the command only, and the rest (rolling_forces) is read from 10 ms on.
    """
    client.wait_for_services()
    client.wait_for_command_link()
    answered = 0

    def answer() -> bool:
        nonlocal answered
        while answered < min(len(client.joints), periods):
            msg = client.joints.messages[answered]
            client.publish_torque(law(msg), msg.header.stamp)
            answered += 1
        return answered >= periods and min(len(client.odom), len(client.joints)) > periods

    assert client.spin_until(answer, timeout), f'lockstep stalled after {answered} answers'


def _wait_for_log(process: NodeProcess, words: str, node, timeout: float = 15.0) -> bool:
    return spin_until(node, lambda: words in process.output(), timeout)


# --- lockstep: the odometry is the offline integrator's, and repeatable under load -------------

PARAMS = BaseParameters(wheel_friction=0.002)
PHYSICAL = {'wheel_friction': 0.002}


def test_constant_torque_odometry_equals_the_offline_integrator(simulator) -> None:
    torque, rate, period = [0.12, -0.05, 0.08], 1000, 10
    start = [0.5, -1.0, 0.3]
    process, client = simulator(lockstep=True, real_time_factor=0.0, physics_rate=rate, publish_rate=100,
                                initial_x=start[0], initial_y=start[1], initial_yaw=start[2],
                                command_timeout=1.0, **PHYSICAL)
    _drive_lockstep(client, lambda msg: torque, periods=40)
    state = start + [0.0] * 6
    for k, msg in enumerate(client.odom.messages[:41]):
        assert time_to_ns(msg.header.stamp) == k * period * MS
        assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
        assert_allclose(_odom_vector(msg), _expected_odom(PARAMS, state), rtol=0, atol=1e-9)
        joints = client.joints.messages[k]
        assert list(joints.name) == ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']
        assert_allclose(joints.position, state[6:], rtol=0, atol=1e-9)
        assert list(joints.effort) == (torque if k > 0 else [0.0, 0.0, 0.0])
        if k > 0:  # the ground forces by the Newton route (4)-(7), not the port-Hamiltonian one
            rolling = client.message_at(client.rolling, k * period * MS)
            qdot = np.array(state[3:6]) / np.array(PARAMS.mass_matrix_diagonal)
            newton = newton_dynamics(PARAMS, state[:3], qdot, torque, [0.0, 0.0, 0.0])
            wrench = rolling.chassis_wrench
            assert rolling.header.frame_id == 'odom'
            assert_allclose(rolling.traction_force, newton.traction_forces, rtol=0, atol=1e-9)
            assert_allclose([wrench.force.x, wrench.force.y, wrench.torque.z], newton.chassis_force,
                            rtol=0, atol=1e-9)
        state = _offline(PARAMS, state, torque, period, rate)
    assert process.stop(signal.SIGTERM) == 0


def _velocity_law(msg) -> list[float]:
    """A deterministic wheel-rate feedback towards 1.5, -1.0, 0.5 rad/s, with a nonlinearity."""
    return [0.05 * math.tanh(ref - rate) for ref, rate in zip((1.5, -1.0, 0.5), msg.velocity)]


def _lockstep_trajectory(simulator) -> list[tuple]:
    process, client = simulator(lockstep=True, real_time_factor=1.0, physics_rate=1000, publish_rate=100,
                                **PHYSICAL)
    _drive_lockstep(client, _velocity_law, periods=100)
    process.stop()
    return [(time_to_ns(m.header.stamp), *_odom_vector(m)) for m in client.odom.messages[:101]] + \
           [tuple(m.position) + tuple(m.velocity) + tuple(m.effort) for m in client.joints.messages[:101]]


def test_lockstep_gives_the_same_trajectory_bit_for_bit_while_the_cpu_is_loaded(simulator) -> None:
    idle = _lockstep_trajectory(simulator)
    burners = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
    try:
        loaded = _lockstep_trajectory(simulator)
    finally:
        for burner in burners:
            burner.kill()
            burner.wait()
    assert loaded == idle
    assert idle[100][4] != 0.0  # the base moved: the comparison is not of two rests


def test_an_answer_that_never_comes_is_logged_and_the_run_goes_on_with_the_torque_held(simulator) -> None:
    """A controller that stops answering does not stop the simulator: each boundary waits
    lockstep_timeout, logs it, and runs the period with the held torque."""
    process, client = simulator(lockstep=True, real_time_factor=0.0, publish_rate=100, lockstep_timeout=0.1)
    client.wait_for_command_link()
    assert client.spin_until(lambda: len(client.joints) >= 4), process.output()
    assert [time_to_ns(m.header.stamp) for m in client.joints.messages[:4]] == [0, 10 * MS, 20 * MS, 30 * MS]
    assert all(list(m.effort) == [0.0, 0.0, 0.0] for m in client.joints.messages[:4])
    for k in range(3):
        assert _wait_for_log(process, f'no torque command stamped 0.0{k}0000 s within 0.1 s', client.node)
    assert process.running(), process.output()


# --- /clock and the world-control services ------------------------------------------------------

def test_clock_period_steps_thins_the_clock_but_every_state_has_its_clock(simulator) -> None:
    process, client = simulator(start_paused=True, physics_rate=1000, publish_rate=100, clock_period_steps=4)
    client.wait_for_services()
    client.step(25)
    client.message_at(client.clock, 24 * MS)
    thinned = [k * MS for k in range(1, 26) if k % 4 == 0 or k % 10 == 0]  # every 4th step and each state
    assert [time_to_ns(m.clock) for m in client.clock.messages if time_to_ns(m.clock) > 0] == thinned
    assert client.set_parameters(clock_period_steps=1)[0].successful
    client.step(5)
    client.message_at(client.clock, 30 * MS)
    assert [time_to_ns(m.clock) for m in client.clock.messages if time_to_ns(m.clock) > 25 * MS] == \
        [k * MS for k in range(26, 31)]


def test_pause_stops_time_resume_restarts_it_and_step_is_refused_while_running(simulator) -> None:
    process, client = simulator(real_time_factor=1.0)
    client.wait_for_services()
    assert client.spin_until(lambda: len(client.clock) > 50)
    assert not client.call('step', steps=1).success  # only while paused
    assert client.call('pause').success
    paused_at = client.step(0).step_count * MS  # no reset here: sim time = steps * dt
    client.spin_until(lambda: False, timeout=0.5)
    assert max(time_to_ns(m.clock) for m in client.clock.messages) <= paused_at  # time stands still
    client.step(7)
    client.message_at(client.clock, paused_at + 7 * MS)
    after = sorted(time_to_ns(m.clock) for m in client.clock.messages if time_to_ns(m.clock) > paused_at)
    assert after == [paused_at + k * MS for k in range(1, 8)]
    assert client.call('resume').success
    assert client.spin_until(lambda: time_to_ns(client.clock.messages[-1].clock) > paused_at + 100 * MS)
    assert process.stop(signal.SIGINT) == 0


def test_reset_puts_the_base_at_the_pose_with_the_twist(simulator) -> None:
    from geometry_msgs.msg import Twist
    process, client = simulator(start_paused=True, **PHYSICAL)
    client.wait_for_services()
    client.step(30)
    twist = Twist()
    twist.linear.x, twist.linear.y, twist.angular.z = 0.3, -0.1, 0.4
    response = client.call('reset', x=1.0, y=-2.0, yaw=0.5, twist=twist)
    assert response.success, response.message
    assert client.step(10).step_count == 10
    qdot = chassis_to_world(0.5, [0.3, -0.1, 0.4])  # R(q)^T eta (1)
    state = [1.0, -2.0, 0.5, *(np.array(PARAMS.mass_matrix_diagonal) * qdot).tolist(), 0.0, 0.0, 0.0]
    state = _offline(PARAMS, state, [0.0, 0.0, 0.0], 10, 1000)
    odom = client.message_at(client.odom, 40 * MS)  # sim time runs on through a reset
    assert_allclose(_odom_vector(odom), _expected_odom(PARAMS, state), rtol=0, atol=1e-9)
    energy = client.message_at(client.energy, 40 * MS)
    assert energy.supplied_energy == 0.0 and energy.dissipated_energy > 0.0
    assert abs(energy.balance_residual) < 1e-12
    nan = client.call('reset', x=math.nan, y=0.0, yaw=0.0, twist=Twist())
    assert not nan.success and 'pose' in nan.message


def test_absurd_resets_and_step_counts_are_refused_with_a_reason_and_change_nothing(simulator) -> None:
    from geometry_msgs.msg import Twist
    process, client = simulator(start_paused=True, max_reset_speed=5.0, **PHYSICAL)
    client.wait_for_services()
    client.step(10)
    fast = Twist()
    fast.linear.x = 1e308
    spin = Twist()
    spin.angular.z = -1e19
    refusals = [
        (dict(x=1e308, y=0.0, yaw=0.0, twist=Twist()), 'max_reset_position'),
        (dict(x=0.0, y=-3.4e38, yaw=0.0, twist=Twist()), 'max_reset_position'),
        (dict(x=0.0, y=0.0, yaw=1e19, twist=Twist()), 'pose.yaw'),
        (dict(x=0.0, y=0.0, yaw=0.0, twist=fast), 'max_reset_speed'),
        (dict(x=0.0, y=0.0, yaw=0.0, twist=spin), 'max_reset_yaw_rate'),
    ]
    for fields, words in refusals:
        response = client.call('reset', **fields)
        assert not response.success and words in response.message, (fields, response.message)
    for steps in (2**32 - 1, 100_001):
        response = client.call('step', steps=steps)
        assert not response.success and 'at most 100000' in response.message, response.message
    assert client.step(1).step_count == 11  # nothing was reset, nothing stepped
    assert _wait_for_log(process, 'refused reset', client.node)
    assert process.running()


# --- torque commands: timeout, clipping, rejection ------------------------------------------

def _step_until(client, predicate, rate: int, limit: int = 200) -> int:
    """Step once at a time (publish_rate = physics_rate) until ``predicate(joint_state)``; its time."""
    for _ in range(limit):
        time_ns = client.step(1).step_count * 1_000_000_000 // rate
        if predicate(client.message_at(client.joints, time_ns)):
            return time_ns
    raise AssertionError('the condition never held')


def test_each_step_call_applies_the_torque_that_arrived_before_it(simulator) -> None:
    process, client = simulator(start_paused=True, physics_rate=100, publish_rate=100, steps_per_wakeup=10)
    client.wait_for_services()
    client.wait_for_command_link()
    client.step(3)  # not a multiple of steps_per_wakeup
    client.publish_torque([0.1, -0.2, 0.3])
    assert client.torque_pub.wait_for_all_acked(Duration(seconds=10.0)), 'the simulator did not take the command'
    client.step(1)
    assert list(client.message_at(client.joints, 40 * MS).effort) == [0.1, -0.2, 0.3]


def test_command_timeout_falls_back_to_zero_torque_with_one_warning(simulator) -> None:
    process, client = simulator(start_paused=True, physics_rate=100, publish_rate=100, command_timeout=0.05)
    client.wait_for_services()
    client.wait_for_command_link()
    client.publish_torque([0.1, 0.2, 0.3])
    first = _step_until(client, lambda msg: list(msg.effort) == [0.1, 0.2, 0.3], 100)
    zero = _step_until(client, lambda msg: list(msg.effort) == [0.0, 0.0, 0.0], 100)
    # Steps starting at ages 0, 10, ..., 50 ms of sim time hold the command: six steps.
    assert zero - first == 6 * 10 * MS
    client.step(10)
    assert _wait_for_log(process, 'zero torque', client.node)
    client.spin_until(lambda: False, timeout=0.3)
    assert process.output().count('zero torque') == 1


def test_torques_beyond_the_limit_are_clipped_and_reported(simulator) -> None:
    process, client = simulator(start_paused=True, publish_rate=1000, max_wheel_torque=0.5, command_timeout=10.0)
    client.wait_for_services()
    client.wait_for_command_link()
    client.publish_torque([2.0, -3.0, 0.25])
    time_ns = _step_until(client, lambda msg: any(msg.effort), 1000)
    assert list(client.message_at(client.joints, time_ns).effort) == [0.5, -0.5, 0.25]
    assert _wait_for_log(process, 'clipped', client.node)


def test_nan_and_inf_commands_are_dropped_and_never_reach_the_state(simulator) -> None:
    process, client = simulator(start_paused=True, publish_rate=1000, command_timeout=10.0)
    client.wait_for_services()
    client.wait_for_command_link()
    client.publish_torque([0.1, 0.1, 0.1])
    start = _step_until(client, lambda msg: list(msg.effort) == [0.1, 0.1, 0.1], 1000)
    for bad in ([math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, -math.inf]):
        client.publish_torque(bad)
    client.publish_torque([0.2, 0.2, 0.2])  # after the bad ones on the same topic: their marker
    end = _step_until(client, lambda msg: list(msg.effort) == [0.2, 0.2, 0.2], 1000)
    seen = {tuple(msg.effort) for msg in client.joints.messages if start <= time_to_ns(msg.header.stamp) <= end}
    assert seen == {(0.1, 0.1, 0.1), (0.2, 0.2, 0.2)}
    assert all(math.isfinite(v) for msg in client.odom.messages for v in _odom_vector(msg))
    assert _wait_for_log(process, 'dropped wheel_torque_cmd', client.node)


# --- disturbance -----------------------------------------------------------------------------------

def test_disturbance_pushes_the_base_in_the_fixed_frame(simulator) -> None:
    from geometry_msgs.msg import WrenchStamped
    process, client = simulator(start_paused=True, publish_rate=1000, initial_yaw=math.pi / 2,
                                disturbance_duration=0.05, frame_prefix='r1/')
    client.wait_for_services()
    assert client.spin_until(lambda: client.disturbance_pub.get_subscription_count() > 0)
    push = WrenchStamped()
    push.wrench.force.x = 2.0
    push.header.frame_id = 'base_link'  # not the fixed frame: dropped
    client.disturbance_pub.publish(push)
    push.header.frame_id = 'r1/odom'
    client.disturbance_pub.publish(push)
    # Until the push has started, then on past its end.
    _step_until(client, lambda msg: any(msg.velocity), 1000, limit=1000)
    steps = client.step(100).step_count
    odom = client.message_at(client.odom, steps * MS)
    # Impulse F d along odom x; the base faces +y, so base_link sees it along -y (eta = R qdot).
    speed = 2.0 * 0.05 / BaseParameters().mass_matrix_diagonal[0]
    assert_allclose(_odom_vector(odom)[2:], [math.pi / 2, 0.0, -speed, 0.0], atol=1e-12)
    assert (odom.header.frame_id, odom.child_frame_id) == ('r1/odom', 'r1/base_link')
    assert client.message_at(client.joints, steps * MS).name[0] == 'r1/wheel_1_joint'
    assert _wait_for_log(process, "frame_id 'base_link' is not the fixed frame", client.node)


def test_a_huge_finite_disturbance_is_dropped_and_the_physics_thread_goes_on(simulator) -> None:
    # Issue 15: a 1e308 N push passed validation, overflowed the state and the node exited 1.
    from geometry_msgs.msg import WrenchStamped
    process, client = simulator(start_paused=True, publish_rate=1000, disturbance_duration=0.05)
    client.wait_for_services()
    assert client.spin_until(lambda: client.disturbance_pub.get_subscription_count() > 0)
    for fx, tz in ((1e308, 0.0), (0.0, 3.4e38), (1e19, 0.0)):
        huge = WrenchStamped()
        huge.wrench.force.x, huge.wrench.torque.z = fx, tz
        client.disturbance_pub.publish(huge)
    push = WrenchStamped()  # after the huge ones on the same topic: their marker
    push.wrench.force.y = 2.0
    client.disturbance_pub.publish(push)
    _step_until(client, lambda msg: any(msg.velocity), 1000, limit=1000)
    steps = client.step(100).step_count
    speed = 2.0 * 0.05 / BaseParameters().mass_matrix_diagonal[0]  # only the valid push acted
    assert_allclose(_odom_vector(client.message_at(client.odom, steps * MS))[3:], [0.0, speed, 0.0], atol=1e-12)
    assert all(math.isfinite(v) for msg in client.odom.messages for v in _odom_vector(msg))
    assert _wait_for_log(process, 'max_disturbance_force', client.node)  # the first; then throttled
    assert process.running() and 'Traceback' not in process.output()


# --- parameters ------------------------------------------------------------------------------------

def test_invalid_parameter_changes_are_refused_and_the_node_keeps_running(simulator) -> None:
    process, client = simulator()
    client.wait_for_services()
    refusals = [
        ('publish_rate', 300, 'must divide'),
        ('real_time_factor', -1.0, 'out of range'),
        ('steps_per_wakeup', 0, 'out of range'),
        ('max_wheel_torque', math.inf, 'out of range'),
        ('max_disturbance_force', 1e308, 'out of range'),
        ('real_time_factor', 5e-324, 'neither 0'),
        ('clock_period_steps', 0, 'out of range'),
        ('wheel_radius', 0.05, 'read-only'),
        ('pose_covariance_diagonal', [0.1, 0.1], '6 values'),
    ]
    for name, value, words in refusals:
        result, = client.set_parameters(**{name: value})
        assert not result.successful and words in result.reason, (name, result.reason)
    result, = client.set_parameters(publish_rate=50)
    assert result.successful
    result, = client.set_parameters(steps_per_wakeup=3)
    assert result.successful

    def spaced_20_ms() -> bool:
        stamps = [time_to_ns(m.header.stamp) for m in client.odom.messages[-3:]]
        return len(stamps) == 3 and np.diff(stamps).tolist() == [20 * MS, 20 * MS]

    assert client.spin_until(spaced_20_ms)
    assert process.process.poll() is None


def test_the_installed_parameter_file_loads(simulator, tmp_path) -> None:
    # The installed file with one value changed: the node must take it (the file applies under a
    # namespace) and start (every other value has the type and range the node declares).
    config = INSTALL / 'omnibase_sim' / 'share' / 'omnibase_sim' / 'config' / 'simulator.yaml'
    text = config.read_text()
    assert '    publish_rate: 100 ' in text
    changed = tmp_path / 'simulator.yaml'
    changed.write_text(text.replace('    publish_rate: 100 ', '    publish_rate: 50  '))
    process, client = simulator(args=('--ros-args', '--params-file', str(changed)))
    client.wait_for_services()
    assert client.parameters.wait_for_services(timeout_sec=30.0)
    names = ['publish_rate', 'wheel_inertia']
    response = call_until_answered(client.node, lambda: client.parameters.get_parameters(names))
    assert response is not None, 'get_parameters did not answer'
    assert [response.values[0].integer_value, response.values[1].double_value] == [50, 3.0e-4]
    assert client.spin_until(lambda: len(client.odom) > 2)


@pytest.mark.parametrize('params, name', [
    ({'publish_rate': 300}, 'publish_rate'),
    ({'wheel_radius': -0.04}, 'wheel_radius'),
    ({'physics_rate': 0}, 'physics_rate'),
], ids=['rate-not-dividing', 'negative-radius', 'zero-rate'])
def test_invalid_start_values_stop_the_node_with_a_reason(simulator, params, name) -> None:
    process, _ = simulator(**params)
    assert process.process.wait(timeout=60) == 2
    assert name in process.output()


# --- diagnostics and tf ------------------------------------------------------------------------

def test_diagnostics_report_the_real_time_factor_and_late_steps(simulator, test_node) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from ros_harness import Collector
    reports = Collector()
    test_node.create_subscription(DiagnosticArray, '/diagnostics', reports, 10)
    process, client = simulator(diagnostics_period=0.5)
    ours = f'/{client.namespace}/simulator: physics'
    assert client.spin_until(lambda: any(s.name == ours for m in reports.messages for s in m.status))
    status = next(s for m in reports.messages for s in m.status if s.name == ours)
    values = {kv.key: kv.value for kv in status.values}
    assert {'real_time_factor', 'late_steps', 'paced_steps', 'sim_time'} <= set(values)
    assert float(values['sim_time']) > 0.0 and int(values['paced_steps']) > 0
    assert _wait_for_log(process, 'real-time factor', client.node)


def test_odom_to_base_link_is_broadcast_on_tf(simulator, test_node) -> None:
    tf2_msgs = pytest.importorskip('tf2_msgs.msg', reason='tf2_msgs is not installed (stock installs have it)')
    from ros_harness import Collector
    transforms = Collector()
    test_node.create_subscription(tf2_msgs.TFMessage, '/tf', transforms, 100)
    process, client = simulator(initial_x=1.5, initial_yaw=0.25)
    assert client.spin_until(lambda: len(transforms) > 0)
    tf = transforms.messages[-1].transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ('odom', 'base_link')
    assert tf.transform.translation.x == 1.5
    assert_allclose(quaternion_to_yaw(tf.transform.rotation), 0.25, atol=1e-12)
