"""What a new user does first: drive the base with teleop_twist_keyboard, and run two bases.

teleop_twist_keyboard (Jazzy) publishes on relative ``cmd_vel``: geometry_msgs/Twist, or with
``stamped:=true`` a TwistStamped stamped with its own (wall) clock and ``frame_id`` '' by
default; its holonomic keys (with Shift) set linear.y = +-speed (speed 0.5 m/s by default).
The publishers here send exactly that, at a key-repeat rate, to a simulator and a controller run
as a user starts them (real time, controller on sim time); the base must move as commanded.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

from ros_harness import Collector, NodeProcess, call_until_answered, spin_until

pytestmark = pytest.mark.slow  # starts processes

geometry_msgs = pytest.importorskip('geometry_msgs.msg')
nav_msgs = pytest.importorskip('nav_msgs.msg')

TELEOP_SPEED = 0.5  # m/s, teleop_twist_keyboard's default `speed`
KEY_REPEAT_PERIOD = 0.05  # s, a held key
DRIVE_SECONDS = 2.5  # s of sim time: the 0.25 s ramp (2 m/s^2), settling, then the last second measured
TOLERANCE = 0.1  # m/s on the mean of the last second: real-time pacing on a shared machine jitters


def teleop_message(stamped: bool, node, vx: float = 0.0, vy: float = 0.0, wz: float = 0.0):
    """The message teleop_twist_keyboard publishes for a key (its publish loop, Jazzy)."""
    if stamped:
        msg = geometry_msgs.TwistStamped()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = ''
        twist = msg.twist
    else:
        msg = twist = geometry_msgs.Twist()
    twist.linear.x, twist.linear.y, twist.angular.z = vx, vy, wz
    return msg


def drive(node, publishers, commands, odoms, seconds: float) -> None:
    """Hold the keys: publish each base's command at the key-repeat rate for ``seconds``."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for publisher, (stamped, command) in zip(publishers, commands):
            publisher.publish(teleop_message(stamped, node, *command))
        spin_until(node, lambda: False, KEY_REPEAT_PERIOD)


def sim_seconds(odom: Collector) -> float:
    """Stamp of the newest odometry (s of sim time; 0 before the first)."""
    return odom.messages[-1].header.stamp.sec + odom.messages[-1].header.stamp.nanosec * 1e-9 if len(odom) else 0.0


def drive_for_sim_time(node, publishers, commands, odoms, seconds: float, timeout: float = 60.0) -> None:
    """Hold the keys until every base's odometry is ``seconds`` of sim time further on."""
    ends = [sim_seconds(odom) + seconds for odom in odoms]
    deadline = time.monotonic() + timeout
    while not all(sim_seconds(odom) >= end for odom, end in zip(odoms, ends)):
        assert time.monotonic() < deadline, f'sim time stayed at {[sim_seconds(o) for o in odoms]} s'
        drive(node, publishers, commands, odoms, 0.2)


def settled_twist(odom: Collector, seconds: float = 1.0) -> np.ndarray:
    """Mean (vx, vy, wz) in base_link over the last ``seconds`` of sim time."""
    msgs = odom.messages
    t_end = msgs[-1].header.stamp.sec + msgs[-1].header.stamp.nanosec * 1e-9
    tail = [m.twist.twist for m in msgs
            if t_end - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) <= seconds]
    return np.mean([[t.linear.x, t.linear.y, t.angular.z] for t in tail], axis=0)


def start_base(namespace: str | None = None, lockstep: bool = False) -> tuple[NodeProcess, NodeProcess]:
    """A simulator and a controller; in a namespace each base also keeps its own clock."""
    prefix = {'frame_prefix': namespace.strip('/') + '/'} if namespace else {}
    clock = {'/clock': f'{namespace}/clock'} if namespace else {}
    mode = {'lockstep': True} if lockstep else {}
    simulator = NodeProcess('omnibase_sim', 'simulator', namespace=namespace, remaps=clock, params={
        **prefix, **mode, **({'start_paused': True, 'publish_rate': 200, 'real_time_factor': 0.0} if lockstep else {})})
    # In lockstep sim time runs as fast as the loop, and the Twists come at wall-clock times: the
    # command must not time out in sim time between two of them. Free running, what is under test is
    # how the messages are read, not the timeout: on a loaded machine (a CI run beside other work, 4
    # runnable processes on 2 cores) the publishing test process was held for more than the default
    # 0.5 s three times in one run, and the base braked each time.
    held = {'cmd_vel_timeout': 30.0 if lockstep else 5.0}
    controller = NodeProcess('omnibase_control', 'controller', params={'use_sim_time': True, **prefix, **mode,
                                                                        **held},
                             namespace=namespace, remaps=clock)
    return simulator, controller


@pytest.mark.parametrize('stamped', [False, True], ids=['Twist', 'TwistStamped'])
def test_teleop_twist_keyboard_messages_drive_the_base(test_node, stamped: bool) -> None:
    message_type = geometry_msgs.TwistStamped if stamped else geometry_msgs.Twist
    publisher = test_node.create_publisher(message_type, 'cmd_vel', 10)
    odom = Collector()
    test_node.create_subscription(nav_msgs.Odometry, 'odom', odom, 10)
    simulator, controller = start_base()
    with simulator, controller:
        assert spin_until(test_node, lambda: len(odom) > 0 and test_node.count_subscribers('cmd_vel') >= 1, 30.0)
        # Shift+J: strafe left at the default speed (holonomic binding (0, 1, 0, 0) x speed).
        drive_for_sim_time(test_node, [publisher], [(stamped, (0.0, TELEOP_SPEED, 0.0))], [odom], DRIVE_SECONDS)
        vx, vy, wz = settled_twist(odom)
        assert abs(vy - TELEOP_SPEED) < TOLERANCE and abs(vx) < TOLERANCE and abs(wz) < 2 * TOLERANCE
        kind = 'TwistStamped' if stamped else 'Twist'
        assert f'geometry_msgs/msg/{kind}' in controller.output()


def test_two_namespaced_bases_run_side_by_side_without_crosstalk(test_node) -> None:
    """Two bases in /robot1 and /robot2, in lockstep so that machine load cannot blur the check."""
    from std_srvs.srv import Trigger
    commands = {'/robot1': (0.0, 0.4, 0.0), '/robot2': (-0.3, 0.0, 0.5)}
    publishers, odoms, resumes = [], {}, []
    for namespace in commands:
        publishers.append(test_node.create_publisher(geometry_msgs.Twist, f'{namespace}/cmd_vel', 10))
        odoms[namespace] = Collector()
        test_node.create_subscription(nav_msgs.Odometry, f'{namespace}/odom', odoms[namespace], 10)
        resumes.append(test_node.create_client(Trigger, f'{namespace}/resume'))
    bases = [process for namespace in commands for process in start_base(namespace, lockstep=True)]
    try:
        assert spin_until(test_node, lambda: all(c.service_is_ready() for c in resumes) and all(
            p.get_subscription_count() for p in publishers), 40.0)
        drive(test_node, publishers, [(False, c) for c in commands.values()], list(odoms.values()), 0.5)
        for client in resumes:
            assert call_until_answered(test_node, lambda: client.call_async(Trigger.Request())) is not None
        drive_for_sim_time(test_node, publishers, [(False, c) for c in commands.values()], list(odoms.values()),
                           DRIVE_SECONDS)
        for namespace, command in commands.items():
            np.testing.assert_allclose(settled_twist(odoms[namespace]), command, atol=2 * TOLERANCE)
            last = odoms[namespace].messages[-1]
            assert (last.header.frame_id, last.child_frame_id) == (f'{namespace[1:]}/odom', f'{namespace[1:]}/base_link')
        assert test_node.count_publishers('/clock') == 0 and test_node.count_subscribers('/cmd_vel') == 0
    finally:
        for process in bases:
            process.stop()
