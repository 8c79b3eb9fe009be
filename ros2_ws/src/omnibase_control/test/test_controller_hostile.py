"""The installed controller against hostile input: rogue joint states and odom, zero-stamped and stale
commands, parameter changes that would break the loop. It refuses each with a warning naming the
field, keeps running, and the loop still tracks afterwards.
"""
from __future__ import annotations

import struct
import time
from typing import NamedTuple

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

from omnibase_control.controller_node import _THROTTLE  # noqa: E402
from omnibase_ros.conversions import time_from_ns  # noqa: E402
from ros_harness import Collector, spin_until  # noqa: E402

pytestmark = pytest.mark.slow
WHEELS = ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']
ROGUE_TEST_TWIST = (0.3, -0.1, 0.5)  # m/s, m/s, rad/s: the command the loops track
ROGUE_CONTROLLERS = 4  # 10 rogue joint states: 3 rounds, 2 throttle periods (one controller: 12 periods, 26 s)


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
        (good[:30], 'do not fit'),  # the name sequence cut inside its first string
        (b'\x00\x01\x00\x00' + struct.pack('<iII', 7, 0, 0xFFFFFFF0), 'do not fit'),
        (b'garbage!' * 5, 'not little-endian plain CDR'),
    ]  # no empty payload: DDS never delivers it (and the publisher's stream stops behind it); a unit test reads it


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


class RogueTarget(NamedTuple):
    """One lockstep controller in its own namespace, its plant and the rogue publishers beside it."""
    process: object  # NodeProcess
    plant: object  # LockstepPlant
    command: object  # Publisher of Twist
    joint_states: object  # Publisher of JointState (raw bytes)
    odom: object  # Publisher of Odometry (raw bytes)

    def drive(self, periods: int) -> None:
        """Advance the plant ``periods`` lockstep periods, the command published on each /clock."""
        self.plant.advance(periods, on_clock=lambda t: self.command.publish(twist(*ROGUE_TEST_TWIST)))


@pytest.fixture
def namespaced_nodes(rclpy_context):
    """``make(namespace)``: a test-process node in ``namespace``, destroyed after the test."""
    made = []

    def make(namespace: str):
        made.append(rclpy_context.create_node('rogue_test', namespace=namespace))
        return made[-1]
    yield make
    for node in made:
        node.destroy_node()


def _start_rogue_targets(count: int, controller, lockstep_plant, namespaced_nodes) -> list[RogueTarget]:
    processes = [controller(namespace=f'/rogue_{i}', lockstep=True, cmd_vel_type='twist', lockstep_timeout=0.2)
                 for i in range(count)]  # all started before the first is waited for
    targets = []
    for i, process in enumerate(processes):
        node = namespaced_nodes(f'/rogue_{i}')
        target = RogueTarget(process, lockstep_plant(node=node), node.create_publisher(Twist, 'cmd_vel', 10),
                             node.create_publisher(JointState, 'joint_states', 10),
                             node.create_publisher(Odometry, 'odom', 10))
        target.plant.wait_for_controller()
        assert spin_until(node, lambda: all(p.get_subscription_count() > 0
                                            for p in (target.command, target.joint_states, target.odom)))
        targets.append(target)
    return targets


def _rogue_rounds(targets: list[RogueTarget]) -> list[list[tuple]]:
    """Every rogue message once, as rounds of (target, publisher, bytes, words of the warning) with
    at most one joint state and one odom per target and round (one throttled warning key each)."""
    joint_cases, odom_cases = _rogue_joint_states(), _rogue_odometry()
    assert len(odom_cases) <= len(targets)
    rounds = [[(target, target.joint_states, *case) for target, case in zip(targets, joint_cases[start:])]
              for start in range(0, len(joint_cases), len(targets))]
    rounds[0] += [(target, target.odom, *case) for target, case in zip(targets, odom_cases)]
    return rounds


def test_rogue_joint_states_and_odom_are_refused_and_the_loop_still_tracks(
        controller, lockstep_plant, namespaced_nodes) -> None:
    """Each rogue message gives its own warning. The warnings of one key are throttled (one per
    ``_THROTTLE`` s), so the messages are spread over ROGUE_CONTROLLERS controllers in rounds, the
    loops running on while a throttle period passes."""
    targets = _start_rogue_targets(ROGUE_CONTROLLERS, controller, lockstep_plant, namespaced_nodes)
    for target in targets:
        target.drive(100)
    throttle_over = 0.0
    for round_ in _rogue_rounds(targets):
        while time.monotonic() < throttle_over:
            for target in targets:
                target.drive(1)
        for target, publisher, data, words in round_:
            before = target.process.output().count(words)
            publisher.publish(data)
            assert spin_until(target.plant.node, lambda: target.process.output().count(words) > before, 10.0), (
                words, target.process.output())
        throttle_over = time.monotonic() + _THROTTLE + 0.1  # after the last warning of the round was seen
        for target in targets:
            target.drive(10)
    for target in targets:
        target.drive(300)
        assert target.process.running()
        assert 'Traceback' not in target.process.output()
        assert_allclose(target.plant.twist(), ROGUE_TEST_TWIST, atol=0.005)
        assert all(np.all(np.isfinite(s.torque)) for s in target.plant.controller_states)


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
