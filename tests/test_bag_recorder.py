"""The recorder node records what is published, as published, readable by independent readers."""
from __future__ import annotations

import itertools
import os
import random
import signal
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from bag_samples import SUITE_TOPICS, assert_same, message_type, random_message
from ros_harness import NodeProcess, spin_until

pytestmark = pytest.mark.slow  # starts processes

pytest.importorskip('rclpy')
rosbag2 = pytest.importorskip('rosbags.rosbag2')
typesys = pytest.importorskip('rosbags.typesys')

_names = itertools.count()
PER_TOPIC = 40


def _namespace() -> str:
    return f'/bagrec{os.getpid()}_{next(_names)}'


def _full_name(namespace: str, topic: str) -> str:
    return topic if topic.startswith('/') else f'{namespace}/{topic}'


def _recorder_subscribed(node: Any, namespace: str, publishers: dict[str, Any]) -> bool:
    """The recorder subscribes to each topic, and each of our publishers has matched it.

    The graph shows the recorder's subscriptions; a publisher sends only to the subscriptions it
    has matched, which may come later.
    """
    def has_recorder(topic: str) -> bool:
        return any(info.node_name == 'recorder' and info.node_namespace == namespace
                   for info in node.get_subscriptions_info_by_topic(topic))
    return all(has_recorder(_full_name(namespace, topic)) and publisher.get_subscription_count()
               for topic, publisher in publishers.items())


def _publish_all(node: Any, namespace: str, late_topic: str, rng: random.Random,
                 recorder: NodeProcess) -> dict[str, list[Any]]:
    """Publish PER_TOPIC random messages on every suite topic, one of them created late."""
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile
    qos = QoSProfile(depth=1000)  # reliable; this test is about fidelity, not about small queues
    publishers = {topic: node.create_publisher(message_type(t), _full_name(namespace, topic), qos)
                  for topic, t in SUITE_TOPICS.items() if topic != late_topic}
    assert spin_until(node, lambda: _recorder_subscribed(node, namespace, publishers), 30.0), \
        recorder.output()
    publishers[late_topic] = node.create_publisher(message_type(SUITE_TOPICS[late_topic]),
                                                   _full_name(namespace, late_topic), qos)
    late = {late_topic: publishers[late_topic]}
    assert spin_until(node, lambda: _recorder_subscribed(node, namespace, late), 30.0), \
        'a topic that appeared after the start was not picked up'
    sent: dict[str, list[Any]] = {topic: [] for topic in publishers}
    for _ in range(PER_TOPIC):
        for topic, publisher in publishers.items():
            msg = random_message(message_type(SUITE_TOPICS[topic]), rng)
            publisher.publish(msg)
            sent[topic].append(msg)
    for publisher in publishers.values():
        assert publisher.wait_for_all_acked(Duration(seconds=20.0))
    return sent


@pytest.fixture(scope='module')
def recording(rclpy_context, tmp_path_factory):
    """Record every suite topic in a fresh namespace; returns (bag dir, namespace, sent, wall span)."""
    namespace = _namespace()
    output = tmp_path_factory.mktemp('recording') / 'run'
    node = rclpy_context.create_node(f'bag_recorder_test_{os.getpid()}')
    topics = ' '.join(SUITE_TOPICS)
    recorder = NodeProcess('omnibase_bag', 'recorder', params={'output': str(output), 'topics': topics},
                           namespace=namespace)
    try:
        start = time.time_ns()
        sent = _publish_all(node, namespace, 'disturbance', random.Random(20240611), recorder)
        end = time.time_ns()
    finally:
        code = recorder.stop(signal.SIGINT)
        node.destroy_node()
    assert code == 0, recorder.output()
    return output, namespace, sent, (start, end)


def test_every_message_is_recorded_and_decodes_to_what_was_published(recording) -> None:
    output, namespace, sent, (start, end) = recording
    store = typesys.get_typestore(typesys.Stores.EMPTY)
    with rosbag2.Reader(output) as reader:
        for connection in reader.connections:  # types only from the bag's own schemas
            store.register(typesys.get_types_from_msg(connection.msgdef.data, connection.msgtype))
        received: dict[str, list[Any]] = {}
        for connection, log_time, raw in reader.messages():
            assert start <= log_time <= end + 10**9
            received.setdefault(connection.topic, []).append(store.deserialize_cdr(raw, connection.msgtype))
        types = {c.topic: c.msgtype for c in reader.connections}
    assert sorted(received) == sorted(_full_name(namespace, topic) for topic in sent)
    for topic, messages in sent.items():
        name = _full_name(namespace, topic)
        assert types[name] == SUITE_TOPICS[topic]
        assert len(received[name]) == len(messages)
        for expected, actual in zip(messages, received[name]):
            assert_same(expected, actual, name)


def test_mcap_ros2_decoder_reads_the_same_values(recording) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    output, namespace, sent, (start, end) = recording
    received: dict[str, list[Any]] = {}
    with open(next(output.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            assert start <= message.publish_time <= message.log_time
            received.setdefault(channel.topic, []).append(decoded)
    for topic, messages in sent.items():
        for expected, actual in zip(messages, received[_full_name(namespace, topic)], strict=True):
            assert_same(expected, actual)


def test_metadata_counts_and_offered_qos(recording) -> None:
    output, namespace, sent, _ = recording
    info = yaml.safe_load((output / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert info['message_count'] == sum(len(m) for m in sent.values())
    for topic, messages in sent.items():
        entry = topics[_full_name(namespace, topic)]
        assert entry['message_count'] == len(messages)
        assert entry['topic_metadata']['type'] == SUITE_TOPICS[topic]
        assert entry['topic_metadata']['type_description_hash'].startswith('RIHS01_')
        offers = entry['topic_metadata']['offered_qos_profiles']
        assert [(o['reliability'], o['durability']) for o in offers] == [('reliable', 'volatile')]


def test_log_times_follow_the_sim_clock(test_node, tmp_path: Path) -> None:
    """With use_sim_time the log time of every message is a /clock time the recorder had seen."""
    from rclpy.duration import Duration
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    namespace = _namespace()
    recorder = NodeProcess('omnibase_bag', 'recorder', namespace=namespace, params={
        'output': str(tmp_path / 'sim'), 'topics': 'joint_states', 'use_sim_time': True})
    clock_pub = test_node.create_publisher(Clock, '/clock', 10)
    joint_pub = test_node.create_publisher(JointState, f'{namespace}/joint_states', 100)
    clock_times = [100 * 10**9 + k * 10**6 for k in range(200)]
    try:
        assert spin_until(test_node, lambda: _recorder_subscribed(test_node, namespace, {'joint_states': joint_pub})
                          and clock_pub.get_subscription_count() > 0, 30.0), recorder.output()
        for k, t in enumerate(clock_times):
            clock_pub.publish(Clock(clock=_time(t)))
            msg = JointState(name=['k'], position=[float(k)])
            joint_pub.publish(msg)
            spin_until(test_node, lambda: False, 0.002)
        assert joint_pub.wait_for_all_acked(Duration(seconds=20.0))
    finally:
        assert recorder.stop(signal.SIGINT) == 0, recorder.output()
    with rosbag2.Reader(tmp_path / 'sim') as reader:
        log_times = [t for _, t, _ in reader.messages()]
    assert len(log_times) == len(clock_times)
    assert set(log_times) <= {0, *clock_times}
    assert log_times == sorted(log_times) and log_times[-1] >= clock_times[len(clock_times) // 2]


def _time(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)
