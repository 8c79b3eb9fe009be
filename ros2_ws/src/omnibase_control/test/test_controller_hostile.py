"""The installed controller against hostile input: rogue joint states and odom, zero-stamped and stale
commands, parameter changes that would break the loop. It refuses each with a warning naming the
field, keeps running, and the loop still tracks afterwards.
"""
from __future__ import annotations

import struct

import numpy as np
import pytest
from numpy.testing import assert_allclose

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import Twist, TwistStamped, Vector3  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_msgs.msg import ControllerState  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from omnibase_ros.conversions import time_from_ns  # noqa: E402
from ros_harness import Collector, spin_until  # noqa: E402

pytestmark = pytest.mark.slow
WHEELS = ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']


def twist(vx: float, vy: float, wz: float) -> Twist:
    return Twist(linear=Vector3(x=vx, y=vy), angular=Vector3(z=wz))


def _rogue_joint_states() -> list[tuple[bytes, str]]:
    """(CDR bytes, words of the warning) of joint states the controller must refuse."""
    def state(names, velocity, stamp=7_000_000_000):
        msg = JointState(name=names, position=[0.0] * len(names), velocity=velocity)
        msg.header.stamp = time_from_ns(stamp)
        return serialize_message(msg)
    good = state(WHEELS, [0.1, 0.2, 0.3])
    return [
        (state(WHEELS, [1e308, 0.0, 0.0]), 'beyond max_joint_rate'),
        (state(WHEELS, [0.0, 3.4e38, 0.0]), 'beyond max_joint_rate'),
        (state(WHEELS, [0.0, 0.0, 1e19]), 'beyond max_joint_rate'),
        (state(WHEELS, [float('nan'), 0.0, 0.0]), 'NaN or Inf'),
        (state(WHEELS + ['wheel_2_joint'], [0.0] * 4), 'more than once'),
        (state(WHEELS, [0.0, 0.0]), '2 velocities for 3 joints'),
        (good[:-9], 'ends after'),
        (good[:30], 'ends after'),
        (b'\x00\x01\x00\x00' + struct.pack('<iII', 7, 0, 0xFFFFFFF0), 'do not fit'),
        (b'garbage!' * 5, 'not little-endian plain CDR'),
        (b'', 'not little-endian plain CDR'),
    ]


def _rogue_odometry() -> list[tuple[bytes, str]]:
    def odom(x, y, z, w):
        msg = Odometry()
        msg.header.stamp = time_from_ns(7_000_000_000)
        q = msg.pose.pose.orientation
        q.x, q.y, q.z, q.w = x, y, z, w
        return serialize_message(msg)
    return [(odom(0.0, 0.0, 1e308, 1e308), 'not a unit quaternion'),
            (odom(0.0, 0.0, 0.0, 0.0), 'not a unit quaternion'),
            (odom(0.0, 0.0, 0.0, 1.0)[:100], 'ends after')]


def test_rogue_joint_states_and_odom_are_refused_and_the_loop_still_tracks(
        test_node, controller, lockstep_plant, output_waiter, params) -> None:
    process = controller(lockstep=True, cmd_vel_type='twist', lockstep_timeout=0.2)
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    rogue_joints = test_node.create_publisher(JointState, 'joint_states', 10)
    rogue_odom = test_node.create_publisher(Odometry, 'odom', 10)
    plant = lockstep_plant()
    plant.wait_for_controller()
    assert spin_until(test_node, lambda: publisher.get_subscription_count() > 0
                      and rogue_joints.get_subscription_count() > 0 and rogue_odom.get_subscription_count() > 0)
    command = lambda t: publisher.publish(twist(0.3, -0.1, 0.5))  # noqa: E731
    plant.advance(100, on_clock=command)
    cases = [(rogue_joints, data, words) for data, words in _rogue_joint_states()]
    cases += [(rogue_odom, data, words) for data, words in _rogue_odometry()]
    for pub, data, words in cases:
        pub.publish(data)
        assert output_waiter(process, words, 10.0), (words, process.output())
        plant.advance(10, on_clock=command)  # throttled warnings: one period each ...
        plant.advance(1, on_clock=lambda t: spin_until(test_node, lambda: False, 2.1) or command(t))  # ... past it
    plant.advance(300, on_clock=command)
    assert process.running()
    assert 'Traceback' not in process.output()
    assert_allclose(plant.twist(), [0.3, -0.1, 0.5], atol=0.005)
    assert all(np.all(np.isfinite(s.torque)) for s in plant.controller_states)


class FreePlant:
    """Joint states at 100 Hz stamped with the test node's clock (and /clock when on sim time)."""

    def __init__(self, node, sim_time: bool) -> None:
        self.node, self.sim_time = node, sim_time
        self.t_ns = 1_000_000_000
        self._joints = node.create_publisher(JointState, 'joint_states', 10)
        self._clock = node.create_publisher(Clock, '/clock', 10)
        self.states = Collector()
        node.create_subscription(ControllerState, 'controller_state', self.states, 1000)
        node.create_timer(0.01, self._tick)

    def now_ns(self) -> int:
        return self.t_ns if self.sim_time else self.node.get_clock().now().nanoseconds

    def _tick(self) -> None:
        self.t_ns += 10_000_000
        stamp = time_from_ns(self.now_ns())
        if self.sim_time:
            self._clock.publish(Clock(clock=stamp))
        msg = JointState(name=WHEELS, position=[0.0] * 3, velocity=[0.0] * 3)
        msg.header.stamp = stamp
        self._joints.publish(msg)


@pytest.mark.parametrize('sim_time', [False, True], ids=['wall-clock', 'sim-time'])
def test_zero_stamped_twist_stamped_is_taken_as_now_and_a_stale_stamp_is_dropped(
        test_node, controller, output_waiter, sim_time) -> None:
    process = controller(cmd_vel_type='twist_stamped', use_sim_time=sim_time, control_rate=100.0,
                         max_linear_acceleration=1e4)
    plant = FreePlant(test_node, sim_time)
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert spin_until(test_node, lambda: publisher.get_subscription_count() > 0 and len(plant.states) > 10, 20.0)
    zero = TwistStamped(twist=twist(0.2, 0.0, 0.0))  # header.stamp zero
    publisher.publish(zero)
    assert spin_until(test_node, lambda: any(s.command.linear.x == pytest.approx(0.2) for s in plant.states.messages), 5.0)
    assert output_waiter(process, 'cmd_vel stamped zero: taken as stamped now')
    stale = TwistStamped(twist=twist(0.4, 0.0, 0.0))
    stale.header.stamp = time_from_ns(plant.now_ns() - 2_000_000_000)
    publisher.publish(stale)
    assert output_waiter(process, 'cmd_vel ignored: stale'), process.output()
    count = len(plant.states)
    assert spin_until(test_node, lambda: len(plant.states) > count + 20, 5.0)
    assert not any(s.command.linear.x == pytest.approx(0.4) for s in plant.states.messages)


def test_parameter_changes_that_would_break_the_loop_are_refused(controller, output_waiter, set_parameters) -> None:
    process = controller(lockstep=True, cmd_vel_type='twist')
    assert output_waiter(process, 'closed loop at 200 Hz')
    results = set_parameters(Parameter('kd', value=[1e308] * 3))
    assert not results[0].successful and 'out of range' in results[0].reason
    results = set_parameters(Parameter('kp', value=[1000.0] * 3))
    assert not results[0].successful and 'unstable at 200 Hz' in results[0].reason
    results = set_parameters(Parameter('kp', value=[0.7, 0.7, 500.0]))  # unequal gains: the coupled loop
    assert not results[0].successful and 'unstable' in results[0].reason
    results = set_parameters(Parameter('kd', value=[100.0] * 3), Parameter('ki', value=[1e5] * 3))
    assert not all(r.successful for r in results) and any('unstable' in r.reason or 'fails' in r.reason for r in results)
    results = set_parameters(Parameter('max_joint_rate', value=float('inf')))
    assert not results[0].successful
    results = set_parameters(Parameter('kp', value=[0.9, 0.8, 0.7]))
    assert results[0].successful, results[0].reason
    assert output_waiter(process, 'gains changed')
    assert process.running() and 'Traceback' not in process.output()
