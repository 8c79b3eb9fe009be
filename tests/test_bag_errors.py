"""Bad input ends with one line and a non-zero exit status, never a traceback."""
from __future__ import annotations

import os
import random
import signal
import subprocess
from pathlib import Path

import pytest
import yaml

from ros_harness import executable, spin_until

pytestmark = pytest.mark.slow  # starts processes

pytest.importorskip('rclpy')


def _small_bag(directory: Path) -> Path:
    from omnibase_bag.definitions import DefinitionSource
    from omnibase_bag.writer import BagWriter
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    with BagWriter(directory, chunk_size=2_000) as bag:
        channel = bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState',
                                DefinitionSource().definition('sensor_msgs/msg/JointState'))
        for k in range(200):
            bag.write(channel, k * 10**6, serialize_message(JointState(position=[float(k)])), k * 10**6)
    return bag.path


def _make(kind: str, directory: Path) -> Path:
    if kind == 'bad-metadata':
        bag_dir = directory / kind
        bag_dir.mkdir()
        (bag_dir / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  relative_file_paths: 5\n')
        return bag_dir
    path = directory / f'{kind}.mcap'
    if kind == 'missing':
        return path
    if kind == 'empty':
        path.write_bytes(b'')
    elif kind == 'text':
        path.write_text('rosbag2_bagfile_information: this is not an MCAP file\n')
    elif kind == 'not-ros2':
        from mcap.writer import Writer
        with open(path, 'wb') as stream:
            writer = Writer(stream)
            writer.start(profile='')
            channel = writer.register_channel('/x', 'json', writer.register_schema('x', 'jsonschema', b'{}'))
            writer.add_message(channel, 1, b'{}', 1)
            writer.finish()
    else:
        data = bytearray(_small_bag(directory / 'whole').read_bytes())
        if kind == 'truncated':
            data = data[:len(data) // 2]
        else:
            for offset in random.Random(3).sample(range(300, len(data) // 2), 30):
                data[offset] ^= 0x5A
        path.write_bytes(bytes(data))
    return path


KINDS = ['missing', 'empty', 'text', 'not-ros2', 'truncated', 'corrupt', 'bad-metadata']


def _assert_one_line_error(result: subprocess.CompletedProcess, path: Path) -> None:
    text = result.stdout + result.stderr
    assert result.returncode != 0, text
    assert 'Traceback' not in text, text
    lines = [line for line in text.splitlines() if str(path) in line]
    assert len(lines) == 1, text


def _run(tool: str, *args: object) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable('omnibase_bag', tool)), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


# repair salvages what a truncated, corrupt or foreign MCAP file holds
@pytest.mark.parametrize('tool, kind', [('analyze', kind) for kind in KINDS]
                         + [('repair', kind) for kind in ('missing', 'empty', 'text', 'bad-metadata')])
def test_analyze_and_repair_refuse_bad_files_and_create_nothing(tmp_path: Path, tool: str, kind: str) -> None:
    path = _make(kind, tmp_path)
    _assert_one_line_error(_run(tool, path, '-o', tmp_path / 'out'), path)
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('kind', KINDS)
def test_replay_refuses_bad_files(tmp_path: Path, kind: str) -> None:
    path = _make(kind, tmp_path)
    _assert_one_line_error(_run('replay', path), path)


def test_analyze_refuses_joint_states_without_a_value_per_wheel(tmp_path: Path) -> None:
    path = _small_bag(tmp_path / 'other_robot')  # one joint, no velocity, no effort
    result = _run('analyze', path, '-o', tmp_path / 'out')
    assert result.returncode != 0 and 'Traceback' not in result.stderr, result.stderr
    assert '/joint_states: position does not hold one value per wheel' in result.stderr, result.stderr


def test_recorder_refuses_an_unwritable_or_existing_output(tmp_path: Path) -> None:
    (tmp_path / 'a_file').write_text('')
    (tmp_path / 'taken').mkdir()
    for output, words in ((tmp_path / 'a_file' / 'run', 'cannot create'), (tmp_path / 'taken', 'already exists')):
        result = subprocess.run([str(executable('omnibase_bag', 'recorder')), '--ros-args', '-p',
                                 f'output:={output}'], capture_output=True, text=True, timeout=120)
        assert result.returncode == 2, result.stderr
        assert 'Traceback' not in result.stderr
        assert [line for line in result.stderr.splitlines() if words in line], result.stderr


@pytest.mark.parametrize('name', ['1bad', '/a//b'])
def test_recorder_refuses_an_invalid_topic_name(tmp_path: Path, name: str) -> None:
    result = subprocess.run([str(executable('omnibase_bag', 'recorder')), '--ros-args', '-p',
                             f'output:={tmp_path / "run"}', '-p', f'topics:={name}'],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and 'Traceback' not in result.stderr, result.stderr
    assert [line for line in result.stderr.splitlines() if 'is not a valid topic name' in line], result.stderr


def test_recorder_on_a_full_disk_says_so_and_keeps_what_was_written(test_node, tmp_path: Path) -> None:
    """A file size limit makes the writes fail as a full disk does; SIGXFSZ is ignored as the shell passes it."""
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState
    from omnibase_bag.reader import salvage
    namespace = f'/bagfull{os.getpid()}'
    output = tmp_path / 'full'
    command = (f"trap '' XFSZ; ulimit -f 400; exec {executable('omnibase_bag', 'recorder')} --ros-args "
               f"-r __ns:={namespace} -p output:={output} -p topics:=joint_states -p chunk_size:=20000")
    recorder = subprocess.Popen(['sh', '-c', command], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
    publisher = test_node.create_publisher(JointState, f'{namespace}/joint_states', QoSProfile(depth=100))
    try:
        assert spin_until(test_node, lambda: publisher.get_subscription_count() > 0, 30.0)
        big = JointState(position=[0.5] * 1000)  # 8 kB: the 400 kB limit comes after about 50
        assert spin_until(test_node, lambda: publisher.publish(big) or recorder.poll() is not None, 60.0)
        recorder.wait(30)
    finally:
        if recorder.poll() is None:
            os.killpg(recorder.pid, signal.SIGKILL)
        text = recorder.communicate(timeout=30)[0]
    assert recorder.returncode == 2, text
    assert 'Traceback' not in text
    assert any('File too large' in line and 'kept' in line for line in text.splitlines()), text
    kept = sum(1 for _ in salvage(output / 'full_0.mcap'))
    metadata = yaml.safe_load((output / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert kept > 0 and metadata['message_count'] == kept
