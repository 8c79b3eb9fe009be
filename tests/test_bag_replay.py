"""Replay of a bag: recorded timing scaled by the rate, offset, selection, remapping, loop, /clock, lockstep."""
from __future__ import annotations

import itertools
import os
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ros_harness import Collector, NodeProcess, spin_until

pytestmark = pytest.mark.slow  # starts processes

pytest.importorskip('rclpy')

_names = itertools.count()
START = 5 * 10**9  # ns, log time of the first message
PERIOD = 10**7  # ns, 100 Hz
COUNT = 100
RECORDED_CLOCK = 1000 * 10**9  # the recorded /clock says 1000 s: the replay's own /clock says bag time


def _stamp_ns(stamp: Any) -> int:
    return stamp.sec * 10**9 + stamp.nanosec


def _write_bag(directory: Path, namespace: str) -> Path:
    """joint_states at 100 Hz (position [k]), TwistStamped cmd_vel at 10 Hz (stamped as logged), /clock."""
    from geometry_msgs.msg import Twist, TwistStamped
    from omnibase_bag.definitions import DefinitionSource
    from omnibase_bag.writer import BagWriter
    from omnibase_ros.conversions import time_from_ns
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    definitions = DefinitionSource()
    with BagWriter(directory) as bag:
        def topic(name: str, type_name: str) -> int:
            return bag.add_topic(name, type_name, definitions.definition(type_name))
        joints = topic(f'{namespace}/joint_states', 'sensor_msgs/msg/JointState')
        commands = topic(f'{namespace}/cmd_vel', 'geometry_msgs/msg/TwistStamped')
        unstamped = topic(f'{namespace}/twist', 'geometry_msgs/msg/Twist')
        clock = topic('/clock', 'rosgraph_msgs/msg/Clock')
        for k in range(COUNT):
            t = START + k * PERIOD
            bag.write(joints, t, serialize_message(JointState(position=[float(k)])), t)
            bag.write(clock, t, serialize_message(Clock(clock=time_from_ns(RECORDED_CLOCK + t))), t)
            if k % 10 == 0:
                command = TwistStamped()
                command.header.stamp = time_from_ns(t)
                command.twist.linear.x = float(k)
                bag.write(commands, t, serialize_message(command), t)
                bag.write(unstamped, t, serialize_message(Twist()), t)
    return directory


@pytest.fixture
def bag(tmp_path: Path) -> tuple[Path, str]:
    namespace = f'/bagplay{os.getpid()}_{next(_names)}'
    return _write_bag(tmp_path / 'bag', namespace), namespace


def _replay(bag_dir: Path, remaps: dict[str, str] | None = None, **params: Any) -> NodeProcess:
    return NodeProcess('omnibase_bag', 'replay', args=[str(bag_dir)], params=params, remaps=remaps)


class _Published(Collector):
    """Collector that notes when the replay published each message: its source timestamp (ns).

    The publisher's middleware stamps the sample as it is written, so these are the replay's own
    publish times, whatever DDS delivery did afterwards (a first message held back while the
    endpoints matched, say).
    """

    def __init__(self) -> None:
        super().__init__()
        self.published_ns: list[int] = []

    def __call__(self, msg: Any, info: dict) -> None:
        super().__call__(msg)
        self.published_ns.append(info['source_timestamp'])


def _wait_exit(node: Any, process: NodeProcess, timeout: float = 60.0) -> tuple[int, str]:
    """Spin until ``process`` ends; its exit code and output."""
    assert spin_until(node, lambda: process.process.poll() is not None, timeout), process.output()
    output = process.output()
    return process.stop(), output


def test_plays_every_message_in_order_at_the_rate(test_node, bag) -> None:
    from sensor_msgs.msg import JointState
    bag_dir, namespace = bag
    received = _Published()
    test_node.create_subscription(JointState, f'{namespace}/joint_states', received, 1000)
    rate = 2.0
    replay = _replay(bag_dir, topics=f'{namespace}/joint_states', rate=rate, wait_for_subscribers=True)
    code, output = _wait_exit(test_node, replay)
    assert code == 0, output
    spin_until(test_node, lambda: len(received) == COUNT, 10.0)
    assert [m.position[0] for m in received.messages] == [float(k) for k in range(COUNT)]
    # at the rate: the replay's publish times are spaced by the recorded period over the rate (the
    # median gap, which one message published late, and the catch-up after it, do not move)
    gaps = np.diff(received.published_ns)
    assert np.all(gaps >= 0) and np.median(gaps) == pytest.approx(PERIOD / rate, rel=0.05)


def test_start_offset_selection_and_remapping(test_node, bag) -> None:
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import JointState
    bag_dir, namespace = bag
    remapped, commands = Collector(), Collector()
    test_node.create_subscription(JointState, f'{namespace}/renamed', remapped, 1000)
    test_node.create_subscription(TwistStamped, f'{namespace}/cmd_vel', commands, 1000)
    replay = _replay(bag_dir, remaps={f'{namespace}/joint_states': f'{namespace}/renamed'},
                     topics=f'{namespace}/joint_states', start_offset=0.5, rate=5.0, wait_for_subscribers=True)
    code, output = _wait_exit(test_node, replay)
    assert code == 0, output
    spin_until(test_node, lambda: len(remapped) == COUNT // 2, 10.0)
    assert [m.position[0] for m in remapped.messages] == [float(k) for k in range(COUNT // 2, COUNT)]
    assert len(commands) == 0


def test_loop_plays_again_until_stopped(test_node, bag) -> None:
    from sensor_msgs.msg import JointState
    bag_dir, namespace = bag
    received = Collector()
    test_node.create_subscription(JointState, f'{namespace}/joint_states', received, 1000)
    replay = _replay(bag_dir, topics=f'{namespace}/joint_states', rate=10.0, loop=True, wait_for_subscribers=True)
    try:
        assert spin_until(test_node, lambda: len(received) >= 2 * COUNT + 10, 60.0), replay.output()
    finally:
        assert replay.stop(signal.SIGINT) == 0
    positions = [m.position[0] for m in received.messages[:2 * COUNT]]
    assert positions == [float(k) for k in range(COUNT)] * 2


def test_clock_publishes_bag_time_instead_of_the_recorded_clock(test_node, bag) -> None:
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    bag_dir, namespace = bag
    clocks = Collector()
    test_node.create_subscription(Clock, '/clock', clocks, 1000)
    test_node.create_subscription(JointState, f'{namespace}/joint_states', Collector(), 1000)
    replay = _replay(bag_dir, topics=f'/clock {namespace}/joint_states', clock=100.0, wait_for_subscribers=True)
    code, output = _wait_exit(test_node, replay)
    assert code == 0, output
    times = [_stamp_ns(m.clock) for m in clocks.messages]
    assert len(times) >= 20
    assert times == sorted(times)
    assert all(START <= t <= START + (COUNT - 1) * PERIOD for t in times), [t for t in times if not START <= t <= START + (COUNT - 1) * PERIOD]


def test_lockstep_announces_then_answers_each_clock_with_the_command_valid_then(test_node, bag) -> None:
    from geometry_msgs.msg import TwistStamped
    from omnibase_ros.conversions import time_from_ns
    from rosgraph_msgs.msg import Clock
    bag_dir, namespace = bag
    commands = Collector()
    test_node.create_subscription(TwistStamped, f'{namespace}/cmd_vel', commands, 1000)
    clock_pub = test_node.create_publisher(Clock, '/clock', 10)
    replay = _replay(bag_dir, topics=f'{namespace}/cmd_vel', lockstep=True)
    assert spin_until(test_node, lambda: clock_pub.get_subscription_count() > 0
                      and test_node.count_publishers(f'{namespace}/cmd_vel') > 0, 30.0), replay.output()
    last_stamp = START + 90 * PERIOD  # of the last recorded command: the replay ends there
    ticks = [START - PERIOD] + [START + k * PERIOD // 2 for k in range(2 * 90 + 1)]
    assert spin_until(test_node, lambda: len(commands) == 1, 20.0), 'the first command was not announced'
    for i, t in enumerate(ticks):
        clock_pub.publish(Clock(clock=time_from_ns(t)))
        expected = 1 + sum(1 for tick in ticks[:i + 1] if tick >= START)
        assert spin_until(test_node, lambda: len(commands) >= expected, 20.0), replay.output()
    code, output = _wait_exit(test_node, replay)
    assert code == 0, output
    for msg in commands.messages:
        stamp = _stamp_ns(msg.header.stamp)
        valid = START + (stamp - START) // (10 * PERIOD) * 10 * PERIOD
        assert msg.twist.linear.x == (valid - START) / PERIOD, f'wrong command at {stamp}'
    stamps = [_stamp_ns(m.header.stamp) for m in commands.messages]
    assert stamps == [START] + [t for t in ticks if START <= t <= last_stamp]


def test_lockstep_refuses_unstamped_topics(test_node, bag) -> None:
    bag_dir, namespace = bag
    replay = _replay(bag_dir, topics=f'{namespace}/twist', lockstep=True)
    code, output = _wait_exit(test_node, replay)
    assert code == 2 and 'needs stamped messages' in output, output


def test_a_start_offset_past_the_end_is_refused_also_when_looping(test_node, bag) -> None:
    bag_dir, namespace = bag
    replay = _replay(bag_dir, start_offset=1000.0, loop=True)
    code, output = _wait_exit(test_node, replay)
    assert code == 2 and 'is past the end of the bag' in output and 'Traceback' not in output, output
