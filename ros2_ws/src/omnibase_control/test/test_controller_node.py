"""The installed controller node against the model's integrator played over ROS in the test process.

Lockstep makes the runs deterministic: the node must reproduce, to round-off, the offline loop of
the same controller on the same plant (so the ROS shell adds nothing and loses nothing), and the
base must reach the commanded velocities.
"""
from __future__ import annotations

import math
import signal

import numpy as np
import pytest
from numpy.testing import assert_allclose

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import Twist, TwistStamped  # noqa: E402
from omnibase_msgs.msg import WheelTorqueCommand  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from omnibase_control.velocity_commands import VelocityCommand  # noqa: E402
from omnibase_control.wheel_controller import WheelController  # noqa: E402
from omnibase_model import BaseParameters, chassis_to_wheel_rates  # noqa: E402
from omnibase_ros.conversions import time_from_ns  # noqa: E402
from ros_harness import Collector, spin_until  # noqa: E402

pytestmark = pytest.mark.slow  # starts processes

SECOND = 1_000_000_000


def twist(vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> Twist:
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.angular.z = float(vx), float(vy), float(wz)
    return msg


def stamped(t_ns: int, frame: str, velocity) -> TwistStamped:
    msg = TwistStamped(twist=twist(*velocity))
    msg.header.stamp, msg.header.frame_id = time_from_ns(t_ns), frame
    return msg


def schedule(t_ns: int) -> VelocityCommand:
    """1 s of a chassis-frame command, then a fixed-frame one."""
    if t_ns < SECOND:
        return VelocityCommand(t_ns, 'base_link', (0.3, -0.1, 0.8))
    return VelocityCommand(t_ns, 'odom', (0.0, 0.25, 0.0))


def test_twist_stamped_lockstep_reproduces_the_offline_loop(test_node, controller, lockstep_plant, output_waiter,
                                                            offline, default_settings, params) -> None:
    process = controller(lockstep=True)
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert output_waiter(process, 'as geometry_msgs/msg/TwistStamped'), process.output()  # auto picked it
    assert output_waiter(process, 'lockstep: 1 stamped cmd_vel publisher'), process.output()
    plant = lockstep_plant()
    plant.wait_for_controller()
    plant.advance(400, on_clock=lambda t: publisher.publish(stamped(t, schedule(t).frame, schedule(t).velocity)))
    assert 'lockstep: answering' not in process.output()  # every state had its command: no timeout

    reference = offline(WheelController(params, **default_settings), params, plant.history[0][1]).run(
        2.0, schedule)
    assert_allclose([h[2] for h in plant.history], [s.step.pid.torque for s in reference], rtol=1e-9, atol=1e-12)
    assert_allclose([h[1] for h in plant.history], [s.state for s in reference], rtol=1e-9, atol=1e-12)
    qdot = np.array(plant.state[3:6]) / params.mass_matrix_diagonal
    assert_allclose(qdot, [0.0, 0.25, 0.0], atol=0.0025)  # the fixed-frame command, to 1 %
    last = plant.last_controller_state()
    assert last.header.stamp.sec == 1 and last.header.stamp.nanosec == 995_000_000
    assert_allclose(last.torque, plant.history[-1][2])
    assert_allclose(last.command.linear.y, 0.25 * math.cos(plant.history[-1][1][2]), rtol=1e-12)


def test_twist_in_auto_mode_drives_the_base(test_node, controller, lockstep_plant, output_waiter, params) -> None:
    process = controller(lockstep=True)
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    assert output_waiter(process, 'as geometry_msgs/msg/Twist '), process.output()
    plant = lockstep_plant()
    plant.wait_for_controller()
    plant.advance(300, on_clock=lambda t: publisher.publish(twist(0.0, 0.4, 0.0)))
    assert_allclose(plant.twist(), [0.0, 0.4, 0.0], atol=0.004)
    assert_allclose(plant.last_controller_state().reference, chassis_to_wheel_rates(params, [0.0, 0.4, 0.0]), rtol=1e-12)


def test_timeout_brakes_and_nan_inf_are_ignored(test_node, controller, lockstep_plant, output_waiter,
                                                params) -> None:
    process = controller(lockstep=True, cmd_vel_type='twist', cmd_vel_timeout=0.5)
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    plant = lockstep_plant()
    plant.wait_for_controller()
    assert spin_until(test_node, lambda: publisher.get_subscription_count() > 0), 'cmd_vel is not matched'

    def bad_values_after_a_good_one(t: int) -> None:
        if t == 0:  # in the controller's reader before the state of t = 0 goes out
            publisher.publish(twist(0.3, 0.0, 0.0))
            assert publisher.wait_for_all_acked(Duration(seconds=10.0)), 'the controller did not take the Twist'
        elif t in (50_000_000, 100_000_000):
            publisher.publish(twist(math.nan if t == 50_000_000 else 0.0, 0.0, math.inf))
        elif t == 150_000_000:
            publisher.publish(twist(99.0, 0.0, 0.0))  # absurd

    plant.advance(100, on_clock=bad_values_after_a_good_one)  # 0.5 s: the command holds
    assert_allclose(plant.twist(), [0.3, 0.0, 0.0], atol=0.003)
    assert output_waiter(process, 'NaN or Inf') and output_waiter(process, 'above reject_linear_velocity'), \
        process.output()
    plant.advance(300)
    assert output_waiter(process, 'cmd_vel timed out'), process.output()
    states = plant.controller_states
    stamp = lambda m: m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec  # noqa: E731
    held = [stamp(m) for m in states if m.command.linear.x == pytest.approx(0.3, abs=1e-12)]
    braking = next(m for m in states if stamp(m) > held[0] and m.command.linear.x < 0.3 - 1e-12)
    # The Twist is stamped with the latest joint state's stamp when it arrives (0 before the first),
    # a period before the first step that uses it, and held while its age is at most cmd_vel_timeout.
    # It arrived before the state of t = 0 (acknowledged): stamped 0, used at 0 or 0.005 s.
    first_use = next(stamp(m) for m in states if m.command.linear.x > 0.0)
    given = max(0.0, first_use - 0.005)
    assert given == 0.0, first_use
    assert max(held) == pytest.approx(given + 0.5) and stamp(braking) == pytest.approx(given + 0.505)  # age > 0.5 s
    assert braking.command.linear.x == pytest.approx(0.3 - 2.0 * 0.005)  # at max_linear_acceleration
    assert not any(states[-1].reference)
    assert np.max(np.abs(plant.twist())) < 1e-3  # braked to rest


def test_stale_stamped_commands_are_dropped(test_node, controller, lockstep_plant, output_waiter, params) -> None:
    process = controller(lockstep=True, cmd_vel_type='twist_stamped', lockstep_timeout=0.05)
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert output_waiter(process, 'lockstep: 1 stamped cmd_vel publisher'), process.output()
    plant = lockstep_plant()
    plant.wait_for_controller()
    plant.t_ns = 2 * SECOND
    plant.advance(10, on_clock=lambda t: publisher.publish(stamped(t - SECOND, 'base_link', (0.3, 0.0, 0.0))))
    assert all(not any(s.reference) for s in plant.controller_states)
    assert 'cmd_vel ignored: stale: stamped' in process.output()
    plant.advance(40, on_clock=lambda t: publisher.publish(stamped(t, 'base_link', (0.3, 0.0, 0.0))))
    assert_allclose(plant.last_controller_state().reference, chassis_to_wheel_rates(params, [0.3, 0.0, 0.0]))


def test_runtime_gain_change_is_validated_and_bumpless(test_node, controller, lockstep_plant, output_waiter,
                                                       set_parameters) -> None:
    friction = BaseParameters(wheel_friction=0.004)  # the integral then holds a steady torque
    process = controller(lockstep=True, cmd_vel_type='twist')
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    plant = lockstep_plant()
    plant.params = friction
    plant.integrator = type(plant.integrator)(friction, 1e-3)
    plant.wait_for_controller()
    command = lambda t: publisher.publish(twist(0.3, 0.1, 0.5))  # noqa: E731
    plant.advance(600, on_clock=command)
    refused = set_parameters(Parameter('ki', value=[8.0, -1.0, 8.0]), Parameter('kp', value=0.0),
                             Parameter('kd', value=[0.002, math.nan, 0.002]))
    assert [r.successful for r in refused] == [False] * 3
    assert 'ki' in refused[0].reason and 'out of range' in refused[0].reason
    assert 'not a finite' in refused[2].reason
    before = plant.last_controller_state()
    integral_torque = 8.75 * np.array(before.error_integral)
    assert np.max(np.abs(integral_torque)) > 0.02
    accepted = set_parameters(Parameter('ki', value=20.0), Parameter('kp', value=[1.4, 1.4, 1.4]))
    assert all(r.successful for r in accepted)
    assert output_waiter(process, 'gains changed (bumpless)')
    plant.advance(1, on_clock=command)
    after = plant.last_controller_state()
    jump = np.max(np.abs(np.array(after.torque) - np.array(before.torque)))
    naive = np.max(np.abs((20.0 - 8.75) * np.array(before.error_integral)))
    assert jump < 1e-3 and jump < 0.01 * naive
    assert_allclose(20.0 * np.array(after.error_integral), integral_torque, rtol=1e-3)


def test_shutdown_sends_one_zero_torque(test_node, controller, lockstep_plant) -> None:
    process = controller(lockstep=True, cmd_vel_type='twist')
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    received = Collector()  # subscribed before the run: matched on both sides once the run's torques arrive
    test_node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', received, 100)
    plant = lockstep_plant()
    plant.wait_for_controller()
    plant.advance(40, on_clock=lambda t: publisher.publish(twist(0.3, 0.0, 0.0)))
    last = plant.history[-1][0]  # by stamp: the answer of the last period, and every one before it, arrived
    stamp = lambda m: m.header.stamp.sec * SECOND + m.header.stamp.nanosec  # noqa: E731
    assert spin_until(test_node, lambda: any(stamp(m) == last for m in received.messages[-5:]), 5.0)
    before = len(received)
    assert process.stop(signal.SIGINT) == 0
    assert spin_until(test_node, lambda: len(received) > before, 5.0)
    assert list(received.messages[-1].torque) == [0.0, 0.0, 0.0] and len(received) == before + 1
    assert 'zero torque sent' in process.log_path.read_text()


def test_missing_and_stale_joint_states_stop_the_torque_output(test_node, controller, output_waiter) -> None:
    process = controller(control_rate=100.0, joint_state_timeout=0.2)
    torques = Collector()
    test_node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', torques, 100)
    joints = test_node.create_publisher(JointState, 'joint_states', 10)
    assert output_waiter(process, 'no joint_states: no torque output'), process.output()
    assert spin_until(test_node, lambda: test_node.count_subscribers('joint_states') > 0)
    assert len(torques) == 0
    state = JointState(name=['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'], position=[0.0] * 3,
                       velocity=[1.0, -2.0, 1.0])
    timer = test_node.create_timer(0.02, lambda: joints.publish(state))
    assert spin_until(test_node, lambda: len(torques) > 20)
    assert any(any(t.torque) for t in torques.messages)  # the PID works against the measured rates
    test_node.destroy_timer(timer)
    assert output_waiter(process, 'torque output stopped'), process.output()
    assert spin_until(test_node, lambda: list(torques.messages[-1].torque) == [0.0, 0.0, 0.0], 5.0)  # one zero command
    count = len(torques)
    spin_until(test_node, lambda: False, 0.5)
    assert len(torques) == count  # silence after the one zero command
    joints.publish(JointState(name=['left', 'right'], velocity=[0.0, 0.0]))
    assert output_waiter(process, 'joint_states lacks wheel_1_joint'), process.output()
