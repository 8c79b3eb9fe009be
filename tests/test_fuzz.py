"""Hostile input for the installed simulator and controller, running free (issue 15).

One simulator and one controller (on sim time) run for the whole module.  Each case is one family
of input: a topic (thousands of seeded random messages mixing the value classes below, typed and
as raw, truncated or garbage CDR), the simulator's services, or the runtime parameters of one
node.  After each family: both processes alive, no traceback in their output, the odometry finite,
and a valid cmd_vel tracked within 2 % a few seconds later.  A family that leaves a node dead or
broken has both restarted before the next one, so that each family's result is its own.
"""
from __future__ import annotations

import math
import os
import random
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from ros_harness import Collector, NodeProcess, call_until_answered, spin_until

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import Twist, TwistStamped, WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_msgs.msg import WheelTorqueCommand  # noqa: E402
from omnibase_msgs.srv import ResetState, StepSimulation  # noqa: E402
from omnibase_ros.qos import STREAM_DEPTH  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rclpy._rclpy_pybind11 import RCLError  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

pytestmark = pytest.mark.slow

MESSAGES_PER_TOPIC = 2000
SEED = 15
DENORMAL = 2.2250738585072014e-308 / 7
ABSURD = (math.nan, math.inf, -math.inf, 1e308, -1e308, 3.4e38, -3.4e38, 1e19, -1e19)
"""Values no input or parameter of a base may take (finite-but-absurd included)."""
TINY = (5e-324, -5e-324, DENORMAL, -0.0, 0.0)
COMMAND = (0.3, -0.2, 0.5)
"""The valid cmd_vel tracked after each family: v_x, v_y (m/s), omega (rad/s) in base_link."""
TRACKING = 0.02
TRACKING_TIMEOUT_S = 8.0
WINDOW_S = 0.3
JOINTS = ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']
NOT_FUZZED = {'use_sim_time', 'start_type_description_service'}  # rclpy's own, not the nodes'
SENT: dict[str, int] = {}
"""Messages, requests and parameter values sent per family (printed at the end)."""


class Base:
    """The simulator and the controller under test, and the test's own node beside them."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self.namespace = f'/fuzz{os.getpid()}'
        self.odom = Collector()
        node.create_subscription(Odometry, f'{self.namespace}/odom', self._on_odom, STREAM_DEPTH)
        self.processes: dict[str, NodeProcess] = {}
        self.broken = True  # nothing started yet
        self.recovery_s: dict[str, float] = {}

    def _on_odom(self, msg: Odometry) -> None:
        if msg.pose.covariance[0] != 0.0:  # the simulator's, not the rogue publisher's (no covariance)
            self.odom(msg)

    def topic(self, name: str) -> str:
        return f'{self.namespace}/{name}'

    def start(self) -> None:
        """(Re)start both nodes and wait until the controller drives the base."""
        self.stop()
        self.processes = {
            'simulator': NodeProcess('omnibase_sim', 'simulator', namespace=self.namespace),
            'controller': NodeProcess('omnibase_control', 'controller', namespace=self.namespace,
                                      params={'use_sim_time': True}),
        }
        assert self.track(), 'the freshly started nodes do not track cmd_vel'
        self.broken = False

    def stop(self) -> None:
        for process in self.processes.values():
            process.stop()

    def check(self, family: str, since: int) -> None:
        """Alive, no traceback, finite odometry since message ``since``, cmd_vel tracked again."""
        for role, process in self.processes.items():
            assert process.running(), f'{family}: the {role} exited with {process.process.returncode}'
            assert 'Traceback' not in process.output(), f'{family}: {role} printed a traceback'
        start = time.monotonic()
        assert self.track(), f'{family}: cmd_vel {COMMAND} not tracked within {100 * TRACKING:g} % ' \
                             f'{TRACKING_TIMEOUT_S} s later'
        self.recovery_s[family] = time.monotonic() - start
        # Every odometry message since the family began, however many DDS delivered while the test
        # node was busy sending (tracking again guarantees there are some).
        odom = self.odom.messages[since:]
        assert odom and all(math.isfinite(v) for msg in odom for v in _odom_values(msg)), \
            f'{family}: odometry not finite'

    def track(self) -> bool:
        """Publish COMMAND at 20 Hz until the odometry of the last WINDOW_S s averages within TRACKING.

        Each velocity component's mean over the window must be within TRACKING of its command.
        """
        publisher = self.node.create_publisher(Twist, self.topic('cmd_vel'), 10)
        command = Twist()
        command.linear.x, command.linear.y, command.angular.z = COMMAND
        deadline = time.monotonic() + TRACKING_TIMEOUT_S + 20.0  # + discovery after a restart
        published = [0.0]
        window: list[Any] = []
        first = len(self.odom)  # judge only the odometry that came after the command started

        def tracked() -> bool:
            now = time.monotonic()
            if now - published[0] > 0.05:
                publisher.publish(command)
                published[0] = now
            if not publisher.get_subscription_count():
                return False
            recent = self.odom.messages[max(first, len(self.odom) - 100):]
            window[:] = [m for m in recent if _age_s(m, recent[-1]) <= WINDOW_S]
            if len(window) < 10:
                return False
            means = [sum(_odom_values(m)[3 + i] for m in window) / len(window) for i in range(3)]
            return all(abs(mean - want) <= TRACKING * abs(want) for mean, want in zip(means, COMMAND))

        try:
            return spin_until(self.node, tracked, deadline - time.monotonic())
        finally:
            self.node.destroy_publisher(publisher)


def _odom_values(msg: Odometry) -> list[float]:
    pose, twist = msg.pose.pose, msg.twist.twist
    return [pose.position.x, pose.position.y, pose.orientation.z, twist.linear.x, twist.linear.y, twist.angular.z]


def _age_s(msg: Odometry, latest: Odometry) -> float:
    def seconds(m: Odometry) -> float:
        return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
    return seconds(latest) - seconds(msg)


@pytest.fixture(scope='module')
def base(rclpy_context) -> Iterator[Base]:
    node = rclpy_context.create_node(f'fuzz_{os.getpid()}')
    nodes = Base(node)
    yield nodes
    nodes.stop()
    node.destroy_node()
    print('\nfuzz: sent per family: ' + ', '.join(f'{k} {v}' for k, v in SENT.items()))
    print('fuzz: seconds to track cmd_vel again after each family: '
          + ', '.join(f'{k} {v:.2f}' for k, v in nodes.recovery_s.items()))


# --- value classes --------------------------------------------------------------------------------

def _value(rng: random.Random) -> float:
    """Half the time a plausible value, else one of the hostile classes."""
    if rng.random() < 0.5:
        return rng.uniform(-1.0, 1.0)
    return rng.choice(ABSURD + TINY)


def _values(rng: random.Random, length: int | None = None) -> list[float]:
    return [_value(rng) for _ in range(rng.choice((0, 1, 2, 3, 3, 3, 4, 7)) if length is None else length)]


def _text(rng: random.Random, good: tuple[str, ...]) -> str:
    return rng.choice(good + ('', 'garbage', 'ödom/ø', 'x' * 300, ' ', '/odom'))


def _stamp(rng: random.Random, header: Any) -> None:
    header.stamp.sec = rng.choice((0, 1, 2**31 - 1, -2**31, -1, int(time.time())))
    header.stamp.nanosec = rng.choice((0, 999_999_999, rng.randrange(10**9)))


def _twist_fields(rng: random.Random, twist: Any) -> None:
    twist.linear.x, twist.linear.y, twist.linear.z = _values(rng, 3)
    twist.angular.x, twist.angular.y, twist.angular.z = _values(rng, 3)


def _twist(rng: random.Random) -> Twist:
    msg = Twist()
    _twist_fields(rng, msg)
    return msg


def _twist_stamped(rng: random.Random) -> TwistStamped:
    msg = TwistStamped()
    _stamp(rng, msg.header)
    msg.header.frame_id = _text(rng, ('odom', 'base_link'))
    _twist_fields(rng, msg.twist)
    return msg


def _torque(rng: random.Random) -> WheelTorqueCommand:
    msg = WheelTorqueCommand()
    _stamp(rng, msg.header)
    msg.torque = _values(rng)
    return msg


def _wrench(rng: random.Random) -> WrenchStamped:
    msg = WrenchStamped()
    _stamp(rng, msg.header)
    msg.header.frame_id = _text(rng, ('odom',))
    force, torque = msg.wrench.force, msg.wrench.torque
    force.x, force.y, force.z, torque.x, torque.y, torque.z = _values(rng, 6)
    return msg


def _joint_state(rng: random.Random) -> JointState:
    msg = JointState()
    _stamp(rng, msg.header)
    msg.name = rng.choice((JOINTS, JOINTS[:2], JOINTS + ['extra'], [JOINTS[0]] * 3, ['', '', ''], [],
                           JOINTS[::-1]))
    msg.position, msg.velocity, msg.effort = _values(rng), _values(rng), _values(rng)
    return msg


def _odometry(rng: random.Random) -> Odometry:
    msg = Odometry()
    _stamp(rng, msg.header)
    msg.header.frame_id = _text(rng, ('odom',))
    msg.child_frame_id = _text(rng, ('base_link',))
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = _values(rng, 3)
    q = pose.orientation
    q.x, q.y, q.z, q.w = rng.choice(([0.0, 0.0, 0.0, 0.0], _values(rng, 4), [0.0, 0.0, 0.0, 1.0]))
    _twist_fields(rng, msg.twist.twist)
    return msg


def _raw(rng: random.Random, msg: Any) -> bytes:
    """The message's CDR truncated, or garbage with and without a valid encapsulation header."""
    data = serialize_message(msg)
    kind = rng.randrange(3)
    if kind == 0:
        return data[:rng.randrange(len(data))]
    garbage = bytes(rng.randrange(256) for _ in range(rng.randrange(64)))
    return (b'\x00\x01\x00\x00' + garbage) if kind == 1 else garbage


TOPICS: dict[str, tuple[str, type, Callable[[random.Random], Any]]] = {
    'cmd_vel_twist': ('cmd_vel', Twist, _twist),
    'cmd_vel_twist_stamped': ('cmd_vel', TwistStamped, _twist_stamped),
    'wheel_torque_cmd': ('wheel_torque_cmd', WheelTorqueCommand, _torque),
    'disturbance': ('disturbance', WrenchStamped, _wrench),
    'rogue_joint_states': ('joint_states', JointState, _joint_state),
    'rogue_odom': ('odom', Odometry, _odometry),
}


@pytest.fixture
def healthy(base: Base) -> Iterator[Base]:
    """The nodes, restarted when the previous family left them dead or broken."""
    if base.broken:
        base.start()
    base.broken = True  # until this family's check passes
    yield base


def _check(base: Base, family: str, since: int) -> None:
    base.check(family, since)
    base.broken = False


# --- topics ---------------------------------------------------------------------------------------

@pytest.mark.parametrize('family', list(TOPICS))
def test_topic_fuzz(healthy: Base, family: str) -> None:
    topic, kind, make = TOPICS[family]
    rng = random.Random(f'{SEED}-{family}')
    publisher = healthy.node.create_publisher(kind, healthy.topic(topic), STREAM_DEPTH)
    assert spin_until(healthy.node, lambda: publisher.get_subscription_count() > 0, 30.0), f'nobody reads {topic}'
    since = len(healthy.odom)
    unsent = 0
    for k in range(MESSAGES_PER_TOPIC):
        msg = make(rng)
        try:
            publisher.publish(_raw(rng, msg) if rng.random() < 0.1 else msg)
        except RCLError:  # raw bytes the sending middleware refuses (no valid encapsulation)
            unsent += 1
        if k % 20 == 19:  # about 2 kHz, and our subscriptions keep up
            rclpy.spin_once(healthy.node, timeout_sec=0.01)
    SENT[family] = MESSAGES_PER_TOPIC - unsent
    healthy.node.destroy_publisher(publisher)
    _check(healthy, family, since)


# --- the simulator's services -----------------------------------------------------------------------

def test_simulator_service_fuzz(healthy: Base) -> None:
    rng = random.Random(f'{SEED}-services')
    clients = {name: healthy.node.create_client(kind, healthy.topic(name)) for name, kind in
               (('reset', ResetState), ('step', StepSimulation), ('pause', Trigger), ('resume', Trigger))}
    for client in clients.values():
        assert client.wait_for_service(timeout_sec=30.0)
    since = len(healthy.odom)
    requests = 0
    for _ in range(400):
        name = rng.choice(list(clients))
        request = clients[name].srv_type.Request()
        if name == 'reset':
            request.x, request.y, request.yaw = _values(rng, 3)
            _twist_fields(rng, request.twist)
            twist = request.twist
            fields = (request.x, request.y, request.yaw, twist.linear.x, twist.linear.y, twist.linear.z,
                      twist.angular.x, twist.angular.y, twist.angular.z)
            absurd = any(not abs(v) < 1e19 for v in fields)
        elif name == 'step':
            request.steps = rng.choice((0, 1, 10, 100_001, 2**31, 2**32 - 1))
            absurd = request.steps > 100_000
        else:
            absurd = False
        response = call_until_answered(healthy.node, lambda: clients[name].call_async(request), 10.0, 1)
        requests += 1
        assert response is not None, f'{name} did not answer'
        if absurd:
            assert not response.success and response.message, (name, request, response)
    resume = call_until_answered(healthy.node, lambda: clients['resume'].call_async(Trigger.Request()))
    assert resume is not None and resume.success
    SENT['simulator_services'] = requests
    _check(healthy, 'simulator_services', since)


# --- runtime parameters -----------------------------------------------------------------------------

PARAMETER_VALUES: tuple[Any, ...] = ABSURD + TINY + (
    -1, 0, 2**63 - 1, -2**63, True, False, 'garbage', '', 'ödom', 'x' * 10_000, [], [math.nan], [1e308] * 3,
    [5e-324] * 6, [1.0] * 1000, [1, 2, 3], ['a', 'b'], [True], b'\x00\xff')


@pytest.mark.parametrize('role', ['simulator', 'controller'])
def test_parameter_fuzz(healthy: Base, role: str) -> None:
    client = AsyncParameterClient(healthy.node, f'{healthy.namespace}/{role}')
    assert client.wait_for_services(timeout_sec=30.0)
    listed = call_until_answered(healthy.node, lambda: client.list_parameters())
    names = [n for n in listed.result.names if n not in NOT_FUZZED]
    described = call_until_answered(healthy.node, lambda: client.describe_parameters(names))
    runtime = [d for d in described.descriptors if not d.read_only]
    original = call_until_answered(healthy.node, lambda: client.get_parameters([d.name for d in runtime]))
    since = len(healthy.odom)
    tried, accepted = 0, []
    for descriptor, value_msg in zip(runtime, original.values):
        restore = [Parameter.from_parameter_msg(_msg(descriptor.name, value_msg))]
        for value in PARAMETER_VALUES:
            parameter = _parameter(descriptor.name, value)
            if parameter is None:
                continue
            answer = call_until_answered(healthy.node, lambda: client.set_parameters([parameter]), 10.0, 1)
            tried += 1
            assert answer is not None, f'{role} did not answer set_parameters {descriptor.name}'
            result = answer.results[0]
            if _absurd_for(descriptor, value):
                assert not result.successful and result.reason, (role, descriptor.name, value)
            elif result.successful:  # in range (a denormal timeout, real_time_factor 0): set back at once
                accepted.append(f'{descriptor.name}={value!r}'[:60])
                answer = call_until_answered(healthy.node, lambda: client.set_parameters(restore))
                assert answer is not None and answer.results[0].successful, (descriptor.name, answer)
    SENT[f'{role}_parameters'] = tried
    print(f'\n{role}: {tried} values tried on {len(runtime)} runtime parameters, {len(accepted)} in range '
          f'accepted (each set back at once): {accepted}')
    _check(healthy, f'{role}_parameters', since)


def _parameter(name: str, value: Any) -> Parameter | None:
    try:
        return Parameter(name, value=value)
    except TypeError:  # no parameter type holds it (a list of mixed types)
        return None


def _msg(name: str, value: Any) -> Any:
    from rcl_interfaces.msg import Parameter as ParameterMsg
    return ParameterMsg(name=name, value=value)


def _absurd_for(descriptor: Any, value: Any) -> bool:
    """Values every numeric parameter must refuse: non-finite, or beyond any physical range."""
    numeric = descriptor.type in (ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER)
    arrays = descriptor.type == ParameterType.PARAMETER_DOUBLE_ARRAY
    if numeric:
        return (isinstance(value, float) and not abs(value) < 1e19) or isinstance(value, (str, bytes, list))
    if arrays:
        return isinstance(value, list) and any(isinstance(v, float) and not abs(v) < 1e19 for v in value)
    return False
