"""A recorder killed with SIGKILL leaves every message up to its last written chunk readable."""
from __future__ import annotations

import os
import signal
import struct
import subprocess
import time
from pathlib import Path

import pytest

from ros_harness import NodeProcess, executable, spin_until

pytestmark = pytest.mark.slow  # starts processes

pytest.importorskip('rclpy')
rosbag2 = pytest.importorskip('rosbags.rosbag2')

MAX_CHUNK_DURATION = 0.2  # s
COUNT = 1000  # messages, 60 kB: far below a chunk_size (1 MiB), so only chunks closed by their age hold them


def _stream_positions(path: Path) -> list[float]:
    """position[0] of every JointState mcap's own stream reader gets out of the file, until it ends."""
    if not path.exists():
        return []
    from mcap.exceptions import McapError
    from mcap.records import Message
    from mcap.stream_reader import StreamReader
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    positions = []
    with open(path, 'rb') as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Message):
                    positions.append(deserialize_message(record.data, JointState).position[0])
        except (McapError, ValueError, struct.error):
            pass  # the end of a killed recording (or of one being written)
    return positions


def test_sigkill_keeps_every_closed_chunk_and_repair_finishes_the_bag(test_node, tmp_path: Path) -> None:
    from sensor_msgs.msg import JointState
    namespace = f'/bagkill{os.getpid()}'
    output = tmp_path / 'killed'
    mcap_file = output / 'killed_0.mcap'
    recorder = NodeProcess('omnibase_bag', 'recorder', namespace=namespace, params={
        'output': str(output), 'topics': 'joint_states', 'max_chunk_duration': MAX_CHUNK_DURATION})
    publisher = test_node.create_publisher(JointState, f'{namespace}/joint_states', COUNT + 50)  # keeps them all
    try:
        assert spin_until(test_node, lambda: publisher.get_subscription_count() > 0, 30.0), recorder.output()
        for k in range(COUNT + 50):  # message k has position [k]
            publisher.publish(JointState(name=['w'], position=[float(k)]))
            time.sleep(0.002)
            if k == COUNT - 1:  # the first COUNT reach the file while the recorder runs (closed chunks)
                assert spin_until(test_node, lambda: len(_stream_positions(mcap_file)) >= COUNT, 30.0), \
                    f'{len(_stream_positions(mcap_file))} of {COUNT} messages in the file'
        os.killpg(recorder.process.pid, signal.SIGKILL)  # the last ones still in the open chunk
        recorder.process.wait(10)
    finally:
        recorder.stop()
    assert recorder.process.returncode == -signal.SIGKILL
    assert not (output / 'metadata.yaml').exists()
    positions = _stream_positions(mcap_file)
    assert positions == [float(k) for k in range(len(positions))], 'not the published sequence from its start'
    assert len(positions) >= COUNT  # every chunk closed before the kill

    repaired = tmp_path / 'repaired'
    result = subprocess.run([str(executable('omnibase_bag', 'repair')), str(output), '-o', str(repaired)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f'{len(positions)} messages' in result.stdout
    with rosbag2.Reader(repaired) as reader:
        assert reader.message_count == len(positions)
        assert [c.msgtype for c in reader.connections] == ['sensor_msgs/msg/JointState']
