"""The bag reader: what it reads, and the one-line error for every file that is not a ROS 2 bag."""
from __future__ import annotations

import random
from pathlib import Path

import pytest
from mcap.writer import Writer as McapWriter

from omnibase_bag.definitions import MessageDefinition
from omnibase_bag.errors import BagError
from omnibase_bag.reader import BagReader, salvage
from omnibase_bag.writer import BagWriter

DEFINITION = MessageDefinition('ros2msg', 'int32 k\n')


def _bag(directory: Path, count: int = 300) -> Path:
    with BagWriter(directory, chunk_size=1_000) as bag:
        a = bag.add_topic('/a', 'test_msgs/msg/K', DEFINITION)
        b = bag.add_topic('/b', 'test_msgs/msg/K', DEFINITION)
        for i in range(count):
            # /b is logged out of order within each pair: the reader sorts by log time
            bag.write(a, 10 * i + 5, b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'), 0)
            bag.write(b, 10 * i, b'\x00\x01\x00\x00' + (-i).to_bytes(4, 'little', signed=True), 0)
    return bag.path


def test_reads_topics_counts_times_and_messages_in_log_time_order(tmp_path: Path) -> None:
    path = _bag(tmp_path / 'run')
    for source in (tmp_path / 'run', path):
        bag = BagReader(source)
        assert bag.path == path
        assert {name: t.message_count for name, t in bag.topics.items()} == {'/a': 300, '/b': 300}
        assert bag.topics['/a'].type == 'test_msgs/msg/K' and bag.topics['/a'].definition == 'int32 k\n'
        assert (bag.start_time, bag.end_time, bag.message_count) == (0, 2995, 600)
        assert bag.metadata['message_count'] == 600
        times = [m.log_time for m in bag.messages()]
        assert times == sorted(times) and len(times) == 600
        assert [m.topic for m in bag.messages(['/b'])] == ['/b'] * 300


def _non_ros2(path: Path, profile: str = 'ros2', encoding: str = 'cdr') -> None:
    with open(path, 'wb') as stream:
        writer = McapWriter(stream)
        writer.start(profile=profile)
        schema = writer.register_schema('x', 'jsonschema' if encoding == 'json' else 'ros2msg', b'{}')
        channel = writer.register_channel('/x', encoding, schema)
        writer.add_message(channel, 1, b'{}', 1)
        writer.finish()


def _truncated(path: Path) -> None:
    data = _bag(path.parent / 'whole').read_bytes()
    path.write_bytes(data[:len(data) * 2 // 3])


def _corrupt(path: Path) -> None:
    data = bytearray(_bag(path.parent / 'whole').read_bytes())
    rng = random.Random(7)
    for offset in rng.sample(range(200, len(data) // 2), 20):
        data[offset] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize('make, words', [
    (lambda p: p.write_bytes(b''), 'empty file'),
    (lambda p: p.write_bytes(b'PK\x03\x04 a zip, not an mcap file at all'), 'not an MCAP file'),
    (_truncated, 'truncated MCAP file'),
    (_corrupt, 'corrupt MCAP file'),
    (lambda p: _non_ros2(p, profile=''), "not a ROS 2 bag (MCAP profile ''"),
    (lambda p: _non_ros2(p, encoding='json'), 'not a ROS 2 bag (schema x has encoding'),
    (lambda p: _non_ros2(p, encoding='protobuf'), "message encoding 'protobuf'"),
], ids=['empty', 'not-mcap', 'truncated', 'corrupt', 'profile', 'schema-encoding', 'message-encoding'])
def test_bad_files_give_one_line_naming_the_fault(tmp_path: Path, make, words: str) -> None:
    path = tmp_path / 'bad.mcap'
    make(path)
    with pytest.raises(BagError) as caught:
        reader = BagReader(path)
        list(reader.messages())
    message = str(caught.value)
    assert words in message and str(path) in message and '\n' not in message


def test_truncated_file_tells_how_much_can_be_salvaged(tmp_path: Path) -> None:
    path = tmp_path / 'cut.mcap'
    _truncated(path)
    kept = sum(1 for _ in salvage(path))
    with pytest.raises(BagError, match=f'{kept} messages can be recovered'):
        BagReader(path)
    assert 0 < kept < 600


@pytest.mark.parametrize('layout, words', [
    ({}, 'no such bag'),
    ({'notes.txt': 'x'}, 'expected one .mcap file'),
    ({'metadata.yaml': 'rosbag2_bagfile_information: {relative_file_paths: [a.mcap, b.mcap]}'}, 'split into 2'),
    ({'metadata.yaml': ': : not yaml ['}, 'not a rosbag2 metadata file'),
    ({'metadata.yaml': 'rosbag2_bagfile_information: {relative_file_paths: [gone.mcap]}'}, 'no such file'),
], ids=['missing', 'no-mcap', 'split', 'bad-metadata', 'file-gone'])
def test_bad_bag_directories(tmp_path: Path, layout: dict[str, str], words: str) -> None:
    directory = tmp_path / 'bag'
    if layout:
        directory.mkdir()
    for name, text in layout.items():
        (directory / name).write_text(text)
    with pytest.raises(BagError, match=words):
        BagReader(directory)
