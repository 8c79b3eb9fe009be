"""The bag writer, read back by independent readers: mcap's own reader and rosbags."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader

from omnibase_bag.definitions import MessageDefinition
from omnibase_bag.errors import BagError
from omnibase_bag.offered_qos import QosProfile
from omnibase_bag.reader import salvage
from omnibase_bag.writer import BagWriter

POINT = MessageDefinition('ros2msg', 'float64 x\nfloat64 y\n')
OFFER = QosProfile(history='unknown', depth=0)


def _cdr_point(x: float, y: float) -> bytes:
    import struct
    return b'\x00\x01\x00\x00' + struct.pack('<dd', x, y)


def _write_sample(directory: Path, count: int = 50, **options) -> list[tuple[str, int, bytes, int]]:
    """Two topics of one type and one of another; returns (topic, log, data, publish) in write order."""
    written = []
    with BagWriter(directory, **options) as bag:
        a = bag.add_topic('/a', 'test_msgs/msg/Point', POINT, [OFFER], 'RIHS01_aa')
        b = bag.add_topic('/ns/b', 'test_msgs/msg/Point', POINT, [OFFER, QosProfile()], 'RIHS01_aa')
        c = bag.add_topic('/c', 'test_msgs/msg/Other', MessageDefinition('ros2msg', 'int8 k\n'), [], '')
        for i in range(count):
            for channel, topic in ((a, '/a'), (b, '/ns/b')):
                data = _cdr_point(i, -i)
                bag.write(channel, 1_000 + 10 * i, data, 900 + 10 * i)
                written.append((topic, 1_000 + 10 * i, data, 900 + 10 * i))
        bag.write(c, 5_000, b'\x00\x01\x00\x00\x07', 5_000)
        written.append(('/c', 5_000, b'\x00\x01\x00\x00\x07', 5_000))
    return written


def test_mcap_layout_as_rosbag2_writes_it(tmp_path: Path) -> None:
    written = _write_sample(tmp_path / 'run')
    path = tmp_path / 'run' / 'run_0.mcap'
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert sorted(s.name for s in summary.schemas.values()) == ['test_msgs/msg/Other', 'test_msgs/msg/Point']
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {s.data for s in summary.schemas.values()} == {b'float64 x\nfloat64 y\n', b'int8 k\n'}
        channels = {c.topic: c for c in summary.channels.values()}
        assert {c.message_encoding for c in channels.values()} == {'cdr'}
        assert channels['/a'].metadata['topic_type_hash'] == 'RIHS01_aa'
        assert yaml.safe_load(channels['/ns/b'].metadata['offered_qos_profiles'])[1]['reliability'] == 'reliable'
        assert channels['/c'].metadata['offered_qos_profiles'] == ''
        assert summary.statistics.message_count == len(written) == 101
        assert summary.statistics.channel_message_counts[channels['/a'].id] == 50
        assert summary.chunk_indexes and all(ci.message_index_offsets for ci in summary.chunk_indexes)
        read = [(channel.topic, m.log_time, m.data, m.publish_time) for _, channel, m in reader.iter_messages()]
        assert read == written
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    stored = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    assert records['rosbag2']['ROS_DISTRO'] == stored['ros_distro']
    on_disk = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert stored == on_disk
    assert on_disk['version'] == 9 and on_disk['storage_identifier'] == 'mcap'
    assert on_disk['relative_file_paths'] == ['run_0.mcap'] and on_disk['files'][0]['message_count'] == 101
    assert on_disk['starting_time']['nanoseconds_since_epoch'] == 1_000
    assert on_disk['duration']['nanoseconds'] == 5_000 - 1_000
    counts = {t['topic_metadata']['name']: t['message_count'] for t in on_disk['topics_with_message_count']}
    assert counts == {'/a': 50, '/ns/b': 50, '/c': 1}


def test_rosbags_reads_the_bag_directory(tmp_path: Path) -> None:
    rosbag2 = pytest.importorskip('rosbags.rosbag2')
    written = _write_sample(tmp_path / 'run')
    with rosbag2.Reader(tmp_path / 'run') as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {'/a': 50, '/ns/b': 50, '/c': 1}
        assert {c.topic: c.msgtype for c in reader.connections}['/c'] == 'test_msgs/msg/Other'
        read = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    assert sorted(read) == sorted((topic, log, data) for topic, log, data, _ in written)


def test_metadata_records_reach_mcap_rosbag2_and_a_killed_file(tmp_path: Path) -> None:
    """Records given at the start: mcap's reader lists them, metadata.yaml carries them as custom_data,
    a copy of the file taken before the first chunk closed (a killed recorder) still holds them, and
    repair copies them into the new bag."""
    from omnibase_bag.reader import BagReader
    from omnibase_bag.repair import repair
    platform = {'cpu': 'Test CPU', 'openblas_core': 'Zen', 'python': '3.12.3'}
    bag = BagWriter(tmp_path / 'run', metadata={'omnibase_platform': platform})
    channel = bag.add_topic('/a', 'test_msgs/msg/Point', POINT)
    bag.write(channel, 1, _cdr_point(1, 2), 1)
    bag.flush()
    shutil.copy(bag.path, tmp_path / 'killed.mcap')
    bag.finish()
    with open(bag.path, 'rb') as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert records['omnibase_platform'] == platform
    custom = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['custom_data']
    assert custom == {f'omnibase_platform.{key}': value for key, value in platform.items()}
    assert BagReader(tmp_path / 'run').records == {'omnibase_platform': platform}
    kept: dict = {}
    assert len(list(salvage(tmp_path / 'killed.mcap', kept))) == 1 and kept == {'omnibase_platform': platform}
    repair(tmp_path / 'killed.mcap', tmp_path / 'repaired')
    assert BagReader(tmp_path / 'repaired').records == {'omnibase_platform': platform}


def test_finish_twice_is_safe_and_writing_after_it_is_refused(tmp_path: Path) -> None:
    bag = BagWriter(tmp_path / 'run')
    channel = bag.add_topic('/a', 'test_msgs/msg/Point', POINT)
    bag.write(channel, 1, _cdr_point(1, 2), 1)
    bag.finish()
    size = (tmp_path / 'run' / 'run_0.mcap').stat().st_size
    bag.finish()
    assert (tmp_path / 'run' / 'run_0.mcap').stat().st_size == size
    with pytest.raises(BagError, match='already finished'):
        bag.write(channel, 2, _cdr_point(1, 2), 2)


def test_existing_or_unwritable_output_is_refused(tmp_path: Path) -> None:
    (tmp_path / 'taken').mkdir()
    with pytest.raises(BagError, match='already exists'):
        BagWriter(tmp_path / 'taken')
    (tmp_path / 'a_file').write_text('')
    with pytest.raises(BagError, match='cannot create'):
        BagWriter(tmp_path / 'a_file' / 'run')


def test_closed_chunks_survive_a_kill(tmp_path: Path) -> None:
    """Chunks close by size and by age; a copy taken before finish() (a killed process) keeps them."""
    bag = BagWriter(tmp_path / 'run', chunk_size=2_000, max_chunk_duration=0.05)
    channel = bag.add_topic('/a', 'test_msgs/msg/Point', POINT)
    for i in range(200):  # 51 bytes per message: a chunk every 40
        bag.write(channel, i, _cdr_point(i, 0), i)
    time.sleep(0.06)
    bag.flush_if_due()
    bag.write(channel, 200, _cdr_point(200, 0), 200)  # in the open chunk: lost with the process
    killed = tmp_path / 'killed.mcap'
    shutil.copy(bag.path, killed)
    kept = [message.data for _, _, message in salvage(killed)]
    assert kept == [_cdr_point(i, 0) for i in range(200)] and bag.message_count == 200
    chunks = 0
    with open(killed, 'rb') as stream:  # mcap's own stream reader sees the same chunks, then the end
        with pytest.raises(EndOfFile):
            for record in StreamReader(stream, emit_chunks=True, validate_crcs=True).records:
                chunks += isinstance(record, Chunk)
    assert chunks >= 5
    bag.finish()


def test_a_full_disk_stops_the_writer_and_keeps_the_closed_chunks(tmp_path: Path) -> None:
    """The file size limit (RLIMIT_FSIZE) makes writes fail as a full disk does."""
    script = textwrap.dedent(f'''
        import resource, signal
        from omnibase_bag.definitions import MessageDefinition
        from omnibase_bag.errors import BagError
        from omnibase_bag.writer import BagWriter
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
        bag = BagWriter({str(tmp_path / 'run')!r}, chunk_size=10_000)
        channel = bag.add_topic('/a', 'test_msgs/msg/Blob', MessageDefinition('ros2msg', 'uint8[] data\\n'))
        try:
            for i in range(100_000):
                bag.write(channel, i, b'\\x00\\x01\\x00\\x00' + i.to_bytes(4, 'little') * 25, i)
        except BagError as error:
            print('WRITE', i, error)
        try:
            bag.finish()
        except BagError as error:
            print('FINISH', error)
    ''')
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=60,
                            env={**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)})
    assert result.returncode == 0, result.stderr
    write_line, finish_line = result.stdout.splitlines()
    assert 'too large' in write_line.lower() and 'kept' in write_line
    kept = sum(1 for _ in salvage(tmp_path / 'run' / 'run_0.mcap'))
    metadata = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert 1000 < kept < 100_000 and metadata['message_count'] == kept
    assert f'{kept} messages kept' in finish_line
