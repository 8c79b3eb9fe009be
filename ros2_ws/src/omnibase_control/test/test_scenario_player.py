"""The installed scenario player: lockstep ticks, stamps, frames, the final zero and the exit codes."""
from __future__ import annotations

import pytest

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import Twist, TwistStamped  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from omnibase_ros.conversions import time_from_ns, time_to_ns  # noqa: E402
from ros_harness import Collector, NodeProcess, spin_until  # noqa: E402

pytestmark = pytest.mark.slow  # starts processes

SCENARIO = '''\
segments:
  - {duration: 0.02, linear: [0.1, 0.0]}
  - {duration: 0.01, linear: [0.0, 0.2], angular: 0.5, frame: odom}
'''


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / 'two_steps.yaml'
    path.write_text(SCENARIO)
    return path


def test_lockstep_commands_one_period_ahead_of_the_control_period_ticks(test_node, scenario_file) -> None:
    received = Collector()
    test_node.create_subscription(TwistStamped, 'cmd_vel', received, 100)
    clock = test_node.create_publisher(Clock, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    with NodeProcess('omnibase_control', 'scenario_player', params={
            'scenario': str(scenario_file), 'lockstep': True, 'rate': 200.0, 'start_time': 0.0}) as player:
        assert spin_until(test_node, lambda: test_node.count_publishers('cmd_vel') > 0, 20.0)
        assert spin_until(test_node, lambda: 'lockstep: /clock publisher found' in player.output(), 20.0)
        assert spin_until(test_node, lambda: len(received) >= 1, 5.0)  # the command of start_time, announced
        announced = received.messages[0]
        clock.publish(b'\x00\x01\x00\x00\x05\x00')  # a truncated Clock: refused with a warning, nothing sent
        assert spin_until(test_node, lambda: '/clock ignored: clock: the message ends' in player.output(), 5.0)
        for step in range(1, 31):  # physics ticks of 1 ms: 0.001 ... 0.030 s, the end
            clock.publish(Clock(clock=time_from_ns(step * 1_000_000)))
            if step % 5 == 0 and step < 30:  # a control-period tick t: the command of t + 5 ms, before any later tick
                ahead = (step + 5) * 1_000_000
                assert spin_until(test_node, lambda: ahead in [time_to_ns(m.header.stamp) for m in received.messages],
                                  5.0), f'no command stamped {ahead} ns after the tick at {step} ms'
            else:
                spin_until(test_node, lambda: False, 0.01)
        assert player.wait(10.0) == 0, player.output()  # done at the tick of the end, 0.03 s
    stamps = [time_to_ns(m.header.stamp) for m in received.messages[1:]]
    assert time_to_ns(announced.header.stamp) == 0 and announced.twist.linear.x == 0.1
    assert stamps == [5_000_000 * k for k in range(1, 7)]  # only control-period ticks, until the end at 0.03 s
    by_stamp = {time_to_ns(m.header.stamp): m for m in received.messages[1:]}
    assert by_stamp[15_000_000].twist.linear.x == 0.1 and by_stamp[15_000_000].header.frame_id == 'base_link'
    odom = by_stamp[25_000_000]
    assert odom.header.frame_id == 'odom' and (odom.twist.linear.y, odom.twist.angular.z) == (0.2, 0.5)
    final = by_stamp[30_000_000]
    assert (final.twist.linear.x, final.twist.linear.y, final.twist.angular.z) == (0.0, 0.0, 0.0)
    assert 'done at clock time 0.030 s' in player.log_path.read_text()


def test_twist_on_the_wall_clock_waits_for_a_subscriber_and_ends_with_a_zero_command(test_node, tmp_path) -> None:
    path = tmp_path / 'half_second.yaml'
    path.write_text('segments: [{duration: 0.5, linear: [0.3, 0.0], angular: -0.2}]\n')
    received = Collector()
    with NodeProcess('omnibase_control', 'scenario_player', params={
            'scenario': str(path), 'stamped': False, 'rate': 50.0}) as player:
        assert spin_until(test_node, lambda: test_node.count_publishers('cmd_vel') > 0, 20.0)
        spin_until(test_node, lambda: False, 1.0)  # longer than the scenario: it must not have started
        test_node.create_subscription(Twist, 'cmd_vel', received, 100)
        assert spin_until(test_node, lambda: player.process.poll() is not None, 20.0)
        spin_until(test_node, lambda: False, 0.2)
        assert player.wait(1.0) == 0, player.output()
    moving = [m for m in received.messages if m.linear.x == 0.3 and m.angular.z == -0.2]
    # 0.5 s at 50 Hz is 25 ticks, give or take the first one; a loaded machine, or a virtual one its
    # host pauses (here up to 0.1 s at a time), drops wall-clock ticks, which rclpy does not catch up
    assert 5 <= len(moving) <= 27
    assert received.messages[-1].linear.x == 0.0 and received.messages[-1].angular.z == 0.0


@pytest.mark.parametrize('params, words', [
    ({'scenario': 'square', 'stamped': False}, 'odom segments, which need TwistStamped'),
    ({'scenario': 'triangle'}, "'triangle' is neither a file nor a shipped name"),
    ({}, 'scenario: required'),
], ids=['odom-as-twist', 'unknown-name', 'no-scenario'])
def test_bad_set_ups_exit_with_code_2_and_one_line(params, words) -> None:
    with NodeProcess('omnibase_control', 'scenario_player', params=params) as player:
        assert player.wait(20.0) == 2
        assert words in player.output()
