"""The live view, seen by a WebSocket client as the Foxglove app sees it.

The installed simulator, controller and live_view run as processes; the test node publishes
cmd_vel and takes odom and joint_states itself.  A WebSocket client offering the app's
subprotocols reads the advertisements, subscribes, and decodes the CDR it gets with a decoder
built from the advertised ros2msg schema (mcap_ros2, not rclpy): odom equals what the simulator
published at the same stamp, and /tf (derived by the live view here, where tf2_msgs is missing)
equals odom and yourdfpy's forward kinematics of the robot_description that came over the same
connection, at the joint angles of the same stamp.
"""
from __future__ import annotations

import io
import json
import socket
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

pytest.importorskip('foxglove')
pytest.importorskip('websockets')
yourdfpy = pytest.importorskip('yourdfpy')

from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_msgs.msg import ControllerState  # noqa: E402
from omnibase_bag import live_layout  # noqa: E402
from omnibase_bag.live_layout import layout_topics  # noqa: E402
from omnibase_bag.live_frames import DerivedFrames  # noqa: E402
from omnibase_bag.live_view import LIVE_TOPICS  # noqa: E402
from omnibase_ros.transforms import TransformMessage  # noqa: E402
from omnibase_model import BaseParameters  # noqa: E402
from omnibase_sim.description import urdf, wheel_joints  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from foxglove_client import FoxgloveClient, live_view_port  # noqa: E402
from ros_harness import ROOT, Collector, NodeProcess, spin_until  # noqa: E402

LAYOUT = ROOT / 'ros2_ws' / 'src' / 'omnibase_bag' / 'docs' / 'live_view_layout.json'
SUITE_TOPICS = {'/' + name.lstrip('/') for name in LIVE_TOPICS.split()}

pytestmark = pytest.mark.filterwarnings('ignore:connect\\(\\) must be used as a context manager:DeprecationWarning')


@pytest.fixture(scope='module')
def suite(rclpy_context):
    processes = [NodeProcess('omnibase_sim', 'simulator'), NodeProcess('omnibase_control', 'controller'),
                 NodeProcess('omnibase_bag', 'live_view', params={'port': 0})]
    try:
        port = live_view_port(processes[2])
        yield port, processes[2]
    finally:
        for process in processes:
            process.stop()


@pytest.fixture
def driven(suite, test_node):
    """The test node publishing a turning command and keeping odom and joint_states by stamp, once the
    controller steps with the command (the live view's own cmd_vel subscription may match first)."""
    command = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    odometry, joints, states = Collector(), Collector(), Collector()
    test_node.create_subscription(Odometry, 'odom', odometry, 1000)
    test_node.create_subscription(JointState, 'joint_states', joints, 1000)
    test_node.create_subscription(ControllerState, 'controller_state', states, 10)

    def publish() -> None:
        msg = TwistStamped()
        msg.header.stamp = test_node.get_clock().now().to_msg()
        msg.twist.linear.x, msg.twist.angular.z = 0.3, 1.0
        command.publish(msg)

    test_node.create_timer(0.05, publish)
    assert spin_until(test_node, lambda: len(odometry) > 5 and len(joints) > 5 and
                      any(m.command.angular.z > 0.0 for m in states.messages), timeout=30.0)
    return test_node, odometry, joints


def _stamp(header) -> tuple[int, int]:
    return header.stamp.sec, header.stamp.nanosec


@pytest.mark.slow
def test_the_suite_topics_are_advertised_with_ros2msg_schemas(driven, suite) -> None:
    port, _ = suite
    client = FoxgloveClient(port)
    try:
        assert client.pump(lambda: SUITE_TOPICS <= set(client.channels)), sorted(client.channels)
        assert client.ws.subprotocol == 'foxglove.sdk.v1'
        for topic in SUITE_TOPICS:
            client.decoder(topic)  # the schema text parses, with every dependency in it
        layout = LAYOUT.read_text()
        assert layout_topics(layout) <= set(client.channels)
        assert {'/odom', '/controller_state', '/energy', '/rolling_forces', '/wheel_torque_cmd',
                '/robot_description'} <= layout_topics(layout)
    finally:
        client.close()


@pytest.mark.slow
def test_odom_and_tf_equal_what_the_simulator_published(driven, suite) -> None:
    port, _ = suite
    node, odometry, joints = driven
    description = Collector()
    node.create_subscription(String, 'robot_description', description,
                             QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    client = FoxgloveClient(port)
    try:
        assert client.pump(lambda: {'/odom', '/tf', '/robot_description'} <= set(client.channels))
        ids = client.subscribe(['/odom', '/tf', '/robot_description'])
        count = lambda topic: len(client.received.get(ids[topic], []))  # noqa: E731
        assert client.pump(lambda: count('/odom') >= 150 and count('/tf') >= 150 and count('/robot_description'),
                           node=node)
        assert spin_until(node, lambda: len(description) > 0, timeout=10.0)
        # the test node's own copies of every stamp the client got (in order: up to the newest)
        newest = max(_stamp(client.decoder('/odom')(client.received[ids['/odom']][-1][1]).header),
                     _stamp(client.decoder('/tf')(client.received[ids['/tf']][-1][1]).transforms[0].header))
        assert spin_until(node, lambda: _stamp(odometry.messages[-1].header) >= newest
                          and _stamp(joints.messages[-1].header) >= newest, timeout=10.0)
    finally:
        client.close()

    text = client.decoder('/robot_description')(client.received[ids['/robot_description']][0][1]).data
    assert text == description.messages[0].data == urdf(BaseParameters())  # latched, replayed to the client
    robot = yourdfpy.URDF.load(io.StringIO(text), load_meshes=False, load_collision_meshes=False)

    published = {_stamp(m.header): m for m in odometry.messages}
    angles = {_stamp(m.header): dict(zip(m.name, m.position)) for m in joints.messages}
    decode = client.decoder('/odom')
    stamps = []
    for _, data in client.received[ids['/odom']]:
        seen = decode(data)
        stamps.append(seen.header.stamp.sec * 10**9 + seen.header.stamp.nanosec)
        sent = published.get(_stamp(seen.header))
        if sent is None:
            continue  # before the test node subscribed
        assert seen.child_frame_id == sent.child_frame_id
        pose, twist = seen.pose.pose, seen.twist.twist
        assert (pose.position.x, pose.position.y, pose.orientation.z, pose.orientation.w) == (
            sent.pose.pose.position.x, sent.pose.pose.position.y, sent.pose.pose.orientation.z,
            sent.pose.pose.orientation.w)
        assert (twist.linear.x, twist.linear.y, twist.angular.z) == (
            sent.twist.twist.linear.x, sent.twist.twist.linear.y, sent.twist.twist.angular.z)
        assert list(seen.pose.covariance) == list(sent.pose.covariance)
    assert np.all(np.diff(stamps) == 10_000_000), 'odom stamps forwarded are not every 10 ms: a gap'

    decode = client.decoder('/tf')
    compared = 0
    for _, data in client.received[ids['/tf']]:
        transforms = decode(data).transforms
        key = _stamp(transforms[0].header)
        if key not in published or key not in angles:
            continue
        base, wheels = transforms[0], transforms[1:]
        sent = published[key].pose.pose
        assert (base.header.frame_id, base.child_frame_id) == ('odom', 'base_link')
        assert (base.transform.translation.x, base.transform.translation.y, base.transform.rotation.z,
                base.transform.rotation.w) == (sent.position.x, sent.position.y, sent.orientation.z,
                                               sent.orientation.w)
        robot.update_cfg(angles[key])
        assert [w.child_frame_id for w in wheels] == [f'wheel_{i}_link' for i in (1, 2, 3)]
        for wheel in wheels:
            expected = robot.get_transform(wheel.child_frame_id, wheel.header.frame_id)
            q = wheel.transform.rotation
            t = wheel.transform.translation
            np.testing.assert_allclose([t.x, t.y, t.z], expected[:3, 3], atol=1e-15)
            quaternion = [q.x, q.y, q.z, q.w]
            assert np.linalg.norm(quaternion) == pytest.approx(1.0, abs=1e-15)
            np.testing.assert_allclose(Rotation.from_quat(quaternion).as_matrix(), expected[:3, :3], atol=1e-12)
        compared += 1
    assert compared >= 50
    assert max(a for m in joints.messages for a in np.abs(m.position)) > 0.5  # the wheels did turn


@pytest.mark.slow
def test_garbage_and_vanishing_clients_are_ignored(driven, suite) -> None:
    port, process = suite
    rude = FoxgloveClient(port)
    assert rude.pump(lambda: '/odom' in rude.channels)
    rude.subscribe(['/odom'])
    rude.ws.send('{"op": "subscribe", "subscriptions": [{"id": "x"')  # truncated JSON
    rude.ws.send(b'\xff\x00\x01garbage')  # unknown binary opcode
    rude.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 9, 'channelId': 10**9}]}))
    assert rude.pump(lambda: bool(rude.received))
    rude.ws.socket.shutdown(socket.SHUT_RDWR)  # gone mid-stream, without a close frame
    rude.ws.socket.close()

    client = FoxgloveClient(port)
    try:
        assert client.pump(lambda: '/odom' in client.channels)
        ids = client.subscribe(['/odom'])
        assert client.pump(lambda: len(client.received.get(ids['/odom'], [])) >= 20)
    finally:
        client.close()
    assert process.running()
    assert 'Traceback' not in process.output()


@pytest.mark.slow
@pytest.mark.parametrize('address', ['127.0.0.1', '192.0.2.1'], ids=['port-in-use', 'not-this-machine'])
def test_an_address_it_cannot_listen_on_ends_it_in_one_line(suite, address: str) -> None:
    port, _ = suite
    with NodeProcess('omnibase_bag', 'live_view', params={'address': address, 'port': port}) as process:
        assert process.wait(30.0) == 2
        output = process.output()
    errors = [line for line in output.splitlines() if 'cannot listen' in line]
    assert len(errors) == 1 and f'{address}:{port}' in errors[0], output
    assert 'Traceback' not in output


def test_layout_file_is_the_generator_output(tmp_path: Path) -> None:
    assert live_layout.main([str(tmp_path / 'layout.json')]) == 0
    assert (tmp_path / 'layout.json').read_text() == LAYOUT.read_text() == live_layout.layout_json()
    topics = layout_topics(LAYOUT.read_text())
    assert layout_topics(live_layout.layout_json('robot1/', '/robot1')) == {'/robot1' + t for t in topics}
    assert '"robot1/odom"' in live_layout.layout_json('robot1/', '/robot1')  # the fixed frame


def _odometry(k: int, x: float) -> bytes:
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 10_000_000, 10**9)
    msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
    msg.pose.pose.position.x, msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = x, 0.6, 0.8
    msg.pose.covariance[0] = 0.5  # fields the frames do not use are skipped, not read
    return serialize_message(msg)


def _joint_state(k: int, angle: float, names: tuple[str, ...] = ('wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'),
                 ) -> bytes:
    msg = JointState(name=list(names), position=[angle, -angle, 2 * angle][:len(names)], velocity=[9.0] * 3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 10_000_000, 10**9)
    msg.header.frame_id = 'not read'
    return serialize_message(msg)


def test_derived_frames_pair_the_instants_of_a_batch_in_either_order() -> None:
    frames = DerivedFrames()
    assert frames.odometry(_odometry(0, 1.0)) == TransformMessage('odom', 'base_link').pack(0, 0, 1.0, 0.0, 0.6, 0.8)
    frames.set_description(urdf(BaseParameters()))
    expected = TransformMessage('odom', 'base_link', wheel_joints(BaseParameters()))
    out = [frames.odometry(_odometry(k, 0.1 * k)) for k in range(1, 6)]  # a batch of odom, then its joints
    out += [frames.joint_state(_joint_state(k, 0.2 * k)) for k in range(1, 6)]
    out += [frames.joint_state(_joint_state(6, 0.2 * 6)), frames.odometry(_odometry(6, 0.1 * 6))]  # other order
    assert out[:5] == [None] * 5 and out[10] is None
    angles = lambda k: [0.2 * k, -0.2 * k, 0.4 * k]  # noqa: E731
    assert out[5:10] + out[11:] == [expected.pack(0, k * 10_000_000, 0.1 * k, 0.0, 0.6, 0.8, angles(k))
                                    for k in range(1, 7)]


_ODOMETRY, _JOINTS = _odometry(1, 0.5), _joint_state(1, 0.5)


@pytest.mark.parametrize(('odometry', 'data', 'field'), [
    pytest.param(True, _odometry(1, float('nan')), 'odom pose is not finite', id='nan-pose'),
    pytest.param(False, _joint_state(1, float('inf')), 'joint_states position is not finite', id='inf-angle'),
    pytest.param(False, serialize_message(JointState(name=['wheel_1_joint'], position=[0.0, 1.0])), 'names but',
                 id='lengths'),
    *[pytest.param(True, _ODOMETRY[:n], 'odom: truncated', id=f'odom-{n}-bytes')
      for n in (5, 13, 20, 40, len(_ODOMETRY) - 8 * 36 - 8 * 6 - 8 * 36 - 8)],
    *[pytest.param(False, _JOINTS[:n], 'joint_states: ', id=f'joints-{n}-bytes') for n in (2, 9, 30, 60, 90)],
    pytest.param(True, b'\x01\x00\x00\x00' + _ODOMETRY[4:], 'not plain CDR', id='cdr-v2-or-garbage'),
    pytest.param(False, _JOINTS[:28] + b'\xff\xff\xff\x7f' + _JOINTS[32:], 'sequence of', id='absurd-count'),
])
def test_derived_frames_refuse_bad_bytes_naming_the_field(odometry: bool, data: bytes, field: str) -> None:
    frames = DerivedFrames()
    frames.set_description(urdf(BaseParameters()))
    with pytest.raises(ValueError, match=field) as error:
        (frames.odometry if odometry else frames.joint_state)(data)
    assert '\n' not in str(error.value)
