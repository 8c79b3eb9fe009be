"""How much the recorder records without loss: messages per second and MB/s, published against recorded.

    source env.sh && python benchmarks/recorder_throughput.py [--seconds 60] [--burst 100000]

Starts the installed recorder (``ros2 run omnibase_bag recorder``) in its own namespace and
publishes from this process:

- burst: small messages (a JointState of three wheels, about 150 bytes serialised) as fast as
  ``--burst-publishers`` Python processes publish them (one topic each: one Python publisher
  alone tops out near 20 000 messages per second); each publisher keeps 10 000 messages
  (reliable) so that the measure is the recorder's, not the publisher's history;
- suite: the suite's real topic mix at its full rates for ``--seconds``: /clock at the 1 kHz
  physics rate, odom, joint_states, energy, rolling_forces, wheel_torque_cmd and controller_state
  at 1 kHz, cmd_vel (TwistStamped) at 50 Hz, each publisher reliable with the suite's depth
  (``omnibase_ros.qos.STREAM_DEPTH``; ``--depth 10`` shows what rclpy's usual depth loses).

- nodes: the installed simulator (physics 1 kHz, state topics at 1 kHz) and controller (1 kHz on
  sim time) for ``--seconds``; the simulator starts paused, is resumed once the recorder listens
  and paused again at the end, so that it has published exactly one /clock per step and one state
  message per step on each state topic (the controller's counts are not known: shown as recorded).

Then it stops the recorder with SIGINT and reads the bag back: the recorded count beside the
published count per topic, and the rates.  Targets (issue 6): no loss in the suite mix for 60 s;
at least 20 000 small messages per second in a burst, no loss.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tests'))

from omnibase_ros.qos import STREAM_DEPTH  # noqa: E402
from ros_harness import NodeProcess, call_until_answered, spin_until  # noqa: E402

NAMESPACE = f'/recbench{os.getpid()}'


def _suite_messages() -> dict[str, tuple[Any, Any, float]]:
    """Topic -> (type, a message of typical size, rate in Hz)."""
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from omnibase_msgs.msg import ControllerState, EnergyState, RollingForces, WheelTorqueCommand
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = 'odom', 'base_link'
    odom.pose.covariance = [0.001] * 36
    odom.twist.covariance = [0.001] * 36
    joints = JointState(name=['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'], position=[0.1] * 3,
                        velocity=[1.0] * 3, effort=[0.2] * 3)
    return {
        '/clock': (Clock, Clock(), 1000.0),
        'odom': (Odometry, odom, 1000.0),
        'joint_states': (JointState, joints, 1000.0),
        'energy': (EnergyState, EnergyState(), 1000.0),
        'rolling_forces': (RollingForces, RollingForces(), 1000.0),
        'wheel_torque_cmd': (WheelTorqueCommand, WheelTorqueCommand(), 1000.0),
        'controller_state': (ControllerState, ControllerState(), 1000.0),
        'cmd_vel': (TwistStamped, TwistStamped(), 50.0),
    }


def _full(topic: str) -> str:
    return topic if topic.startswith('/') else f'{NAMESPACE}/{topic}'


def _record(node: Any, output: Path, topics: list[str], publish: Callable[[], dict[str, int]]) -> dict[str, Any]:
    """Run ``publish`` while the recorder records ``topics``; published and recorded counts, timing."""
    from omnibase_bag.reader import BagReader
    recorder = NodeProcess('omnibase_bag', 'recorder', namespace=NAMESPACE, params={
        'output': str(output), 'topics': ' '.join(topics)})
    try:
        if not spin_until(node, lambda: all(
                any(i.node_name == 'recorder' for i in node.get_subscriptions_info_by_topic(_full(t)))
                for t in topics), 60.0):
            raise SystemExit(f'the recorder did not subscribe:\n{recorder.output()}')
        start = time.monotonic()
        published = publish()
        elapsed = time.monotonic() - start
    finally:
        code = recorder.stop(signal.SIGINT, timeout=60.0)
    if code != 0:
        raise SystemExit(f'recorder exit {code}:\n{recorder.output()}')
    bag = BagReader(output)
    recorded = {name: topic.message_count for name, topic in bag.topics.items()}
    size = sum(len(m.data) for m in bag.messages())
    span = (bag.end_time - bag.start_time) * 1e-9 if bag.message_count > 1 else elapsed
    return {'published': published, 'recorded': recorded, 'seconds': elapsed, 'bytes': size, 'span': span}


def _burst_topics(publishers: int) -> list[str]:
    return [f'joint_states_{k}' for k in range(publishers)]


def _publish_burst(topic: str, count: int) -> None:
    """One burst publisher process: ``count`` JointStates on ``topic`` once the recorder listens."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState
    rclpy.init()
    node = rclpy.create_node('burst_publisher')
    publisher = node.create_publisher(JointState, topic, QoSProfile(depth=10_000))
    msg = JointState(name=['w1', 'w2', 'w3'], position=[0.1] * 3, velocity=[1.0] * 3, effort=[0.2] * 3)
    spin_until(node, lambda: publisher.get_subscription_count() > 0, 60.0)
    print('ready', flush=True)
    sys.stdin.readline()  # go
    for k in range(count):
        msg.header.stamp.nanosec = k
        publisher.publish(msg)
    publisher.wait_for_all_acked(Duration(seconds=60.0))
    node.destroy_node()
    rclpy.try_shutdown()


def _burst(count: int, publishers: int) -> Callable[[], dict[str, int]]:
    """Start the publisher processes (their topics appear, the recorder subscribes); publish on the call."""
    share = count // publishers
    processes = [subprocess.Popen([sys.executable, __file__, '--publisher', _full(topic), str(share)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
                 for topic in _burst_topics(publishers)]

    def publish() -> dict[str, int]:
        for process in processes:
            process.stdout.readline()  # ready
        for process in processes:
            process.stdin.write('go\n')
            process.stdin.flush()
        for process in processes:
            process.wait(300)
        return {_full(topic): share for topic in _burst_topics(publishers)}
    return publish


def _suite(node: Any, seconds: float, depth: int) -> Callable[[], dict[str, int]]:
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile
    suite = _suite_messages()
    publishers = {topic: node.create_publisher(kind, _full(topic), QoSProfile(depth=depth))
                  for topic, (kind, _, _) in suite.items()}

    def publish() -> dict[str, int]:
        counts = {topic: 0 for topic in suite}
        start = time.monotonic()
        tick = 0
        while (now := time.monotonic()) - start < seconds:
            due = start + tick * 1e-3
            if now < due:
                time.sleep(due - now)
            for topic, (_, msg, rate) in suite.items():
                if tick % round(1000.0 / rate) == 0:
                    publishers[topic].publish(msg)
                    counts[topic] += 1
            tick += 1
        for publisher in publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=30.0))
        return {_full(topic): count for topic, count in counts.items()}
    return publish


DRAIN_S = 1.0  # s after the pause for the last messages to reach the recorder (reliable delivery)
SIM_TOPICS = ('/clock', 'odom', 'joint_states', 'energy', 'rolling_forces')
CONTROLLER_TOPICS = ('wheel_torque_cmd', 'controller_state')


def _nodes(node: Any, seconds: float) -> tuple[list[NodeProcess], Callable[[], dict[str, int]]]:
    """The simulator (paused) and controller; the call resumes, runs ``seconds`` and pauses it."""
    from std_srvs.srv import Trigger
    processes = [NodeProcess('omnibase_sim', 'simulator', namespace=NAMESPACE, params={
                     'physics_rate': 1000, 'publish_rate': 1000, 'start_paused': True}),
                 NodeProcess('omnibase_control', 'controller', namespace=NAMESPACE, params={
                     'use_sim_time': True, 'control_rate': 1000.0})]
    clients = {name: node.create_client(Trigger, f'{NAMESPACE}/{name}') for name in ('resume', 'pause')}

    def call(name: str) -> str:
        if not clients[name].wait_for_service(timeout_sec=30.0):
            raise SystemExit(f'no {name} service:\n{processes[0].output()}')
        response = call_until_answered(node, lambda: clients[name].call_async(Trigger.Request()))
        if response is None:
            raise SystemExit(f'{name} did not answer:\n{processes[0].output()}')
        return response.message

    def publish() -> dict[str, int]:
        call('resume')
        time.sleep(seconds)
        steps = round(float(call('pause').split('t = ')[1].split()[0]) * 1000)
        time.sleep(DRAIN_S)
        return {_full(topic): steps for topic in SIM_TOPICS}
    return processes, publish


def _stamped_after_zero(output: Path, topics: list[str]) -> dict[str, int]:
    """Messages per topic stamped after t = 0 (the first state, sent when the simulator is resumed)."""
    from omnibase_bag.message_types import decode
    from omnibase_bag.reader import BagReader
    counts = dict.fromkeys(topics, 0)
    for message in BagReader(output).messages(topics):
        value = decode(message)
        stamp = value.clock if hasattr(value, 'clock') else value.header.stamp
        counts[message.topic] += (stamp.sec, stamp.nanosec) != (0, 0)
    return counts


def _report(label: str, result: dict[str, Any]) -> bool:
    published, recorded = result['published'], result['recorded']
    total_published, total_recorded = sum(published.values()), sum(recorded.get(t, 0) for t in published)
    seconds, span = result['seconds'], result['span']
    print(f'\n{label}: published in {seconds:.1f} s, recorded log times span {span:.1f} s')
    print(f"  {'topic':40s} {'published':>10s} {'recorded':>10s}")
    for topic, count in published.items():
        print(f'  {topic:40s} {count:10d} {recorded.get(topic, 0):10d}')
    print(f'  {"total":40s} {total_published:10d} {total_recorded:10d}   lost {total_published - total_recorded}')
    print(f'  {total_published / seconds:,.0f} messages/s published; recorded {total_recorded / span:,.0f} '
          f'messages/s, {result["bytes"] / span / 1e6:.2f} MB/s of message data')
    return total_recorded == total_published


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0, help='length of the suite-mix run (s)')
    parser.add_argument('--burst', type=int, default=100_000, help='messages in the burst')
    parser.add_argument('--burst-publishers', type=int, default=2, help='publisher processes of the burst')
    parser.add_argument('--depth', type=int, default=STREAM_DEPTH, help="history depth of the suite's publishers")
    parser.add_argument('--skip-burst', action='store_true', help='skip the burst')
    parser.add_argument('--publisher', nargs=2, metavar=('TOPIC', 'COUNT'), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.publisher:
        _publish_burst(args.publisher[0], int(args.publisher[1]))
        return 0
    os.environ.setdefault('ROS_DOMAIN_ID', str(101 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    rclpy.init()
    node = rclpy.create_node('recorder_benchmark')
    lossless = True
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_burst:
            burst = _record(node, Path(tmp) / 'burst', _burst_topics(args.burst_publishers),
                            _burst(args.burst, args.burst_publishers))
            lossless &= _report(f'burst of {args.burst} small messages (JointState) from '
                                f'{args.burst_publishers} publishers', burst)
        suite = _record(node, Path(tmp) / 'suite', list(_suite_messages()), _suite(node, args.seconds, args.depth))
        lossless &= _report(f'suite topic mix at full rates, publishers of depth {args.depth}', suite)
        processes, publish = _nodes(node, args.seconds)
        try:
            topics = [_full(t) for t in SIM_TOPICS + CONTROLLER_TOPICS]
            live = _record(node, Path(tmp) / 'nodes', topics, publish)
        finally:
            for process in processes:
                process.stop()
        live['recorded'].update(_stamped_after_zero(Path(tmp) / 'nodes', [_full(t) for t in SIM_TOPICS]))
        live['published'].update({t: live['recorded'].get(t, 0) for t in topics[len(SIM_TOPICS):]})
        lossless &= _report('simulator (state at 1 kHz) and controller (1 kHz); the controller\'s '
                            'published counts are its recorded ones', live)
    node.destroy_node()
    rclpy.try_shutdown()
    print('\nno loss' if lossless else '\nMESSAGES LOST')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
