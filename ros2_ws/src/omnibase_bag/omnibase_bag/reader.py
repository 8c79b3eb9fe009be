"""Reading rosbag2 MCAP bags, with a one-line :class:`BagError` for every file that is not one.

:class:`BagReader` takes a bag directory (``metadata.yaml`` naming the MCAP file, or a directory
holding one ``.mcap`` file) or an ``.mcap`` file.  Opening reads the file once from end to end,
checking chunk CRCs: an empty, truncated, corrupt or non-ROS 2 file (MCAP profile other than
``ros2``, message encoding other than ``cdr``) is refused with a message naming the fault.
:func:`salvage` reads what a killed recorder left: every record up to the first broken one.
"""
from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, NamedTuple

import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.well_known import MessageEncoding, Profile

from .errors import BagError
from .metadata import METADATA_FILE, METADATA_RECORD

__all__ = ['BagMessage', 'BagReader', 'TopicSummary', 'find_mcap_file', 'salvage']

_MAGIC = b'\x89MCAP0\r\n'
_SCHEMA_ENCODINGS = ('ros2msg', 'ros2idl', 'unknown', '')  # rosbag2 writes 'unknown' for a type it cannot name
_RECORD_SIZE_LIMIT = 1 << 31


def _read_errors() -> tuple[type[BaseException], ...]:
    errors: tuple[type[BaseException], ...] = (McapError, ValueError, struct.error, KeyError,
                                               IndexError, RuntimeError, MemoryError)
    try:
        import zstandard
        errors += (zstandard.ZstdError,)
    except ImportError:
        pass
    return errors


_READ_ERRORS = _read_errors()


class BagMessage(NamedTuple):
    """One recorded message: topic, type name, times (ns) and the CDR bytes as received."""

    topic: str
    type: str
    log_time: int
    publish_time: int
    data: bytes


@dataclass(frozen=True)
class TopicSummary:
    """A topic of the bag, with its channel metadata."""

    name: str
    type: str
    message_count: int
    offered_qos_profiles: str
    type_hash: str
    definition: str


def find_mcap_file(path: str | Path) -> Path:
    """The MCAP file of a bag directory (named by ``metadata.yaml``, else its only one) or file."""
    path = Path(path)
    if path.is_file():
        return path
    if not path.is_dir():
        raise BagError(f'{path}: no such bag (neither a bag directory nor an MCAP file)')
    metadata = path / METADATA_FILE
    if metadata.is_file():
        try:
            files = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']['relative_file_paths']
        except (yaml.YAMLError, OSError, TypeError, KeyError) as error:
            raise BagError(f'{metadata}: not a rosbag2 metadata file ({_describe(error)})') from None
        if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
            raise BagError(f'{metadata}: relative_file_paths is not a list of file names')
        if len(files) != 1:
            raise BagError(f'{path}: a bag split into {len(files)} files is not supported')
        return path / Path(files[0]).name
    candidates = sorted(path.glob('*.mcap'))
    if len(candidates) != 1:
        raise BagError(f'{path}: expected one .mcap file in the directory, found {len(candidates)}')
    return candidates[0]


def _open(path: Path) -> BinaryIO:
    try:
        return open(path, 'rb')
    except OSError as error:
        raise BagError(f'{path}: cannot read ({error.strerror or error})') from None


class BagReader:
    """A checked, finished rosbag2 MCAP file; :meth:`messages` iterates it in log-time order."""

    def __init__(self, path: str | Path) -> None:
        self.path = find_mcap_file(path)
        if not self.path.exists():
            raise BagError(f'{self.path}: no such file')
        if self.path.stat().st_size == 0:
            raise BagError(f'{self.path}: empty file')
        scan = _Scan(self.path)
        channels = scan.channels.values()
        self.topics: dict[str, TopicSummary] = {
            channel.topic: _summary(channel, scan.schemas.get(channel.schema_id), scan.counts.get(channel.id, 0))
            for channel in channels}
        self.message_count = sum(scan.counts.values())
        self.start_time = scan.start_time
        self.end_time = scan.end_time
        self.metadata = scan.rosbag2_metadata
        self.records: dict[str, dict[str, str]] = scan.records
        """The MCAP metadata records other than ``rosbag2``, by name (the platform the bag was recorded on)."""

    def messages(self, topics: Iterable[str] | None = None, start_time: int | None = None) -> Iterator[BagMessage]:
        """The messages of ``topics`` (all when None) logged at ``start_time`` or later, in log-time order."""
        wanted = None if topics is None else list(topics)
        with _open(self.path) as stream:
            try:
                reader = SeekingReader(stream, validate_crcs=True, record_size_limit=_RECORD_SIZE_LIMIT)
                for schema, channel, message in reader.iter_messages(topics=wanted, start_time=start_time,
                                                                     log_time_order=True):
                    yield BagMessage(channel.topic, schema.name if schema else '', message.log_time,
                                     message.publish_time, message.data)
            except _READ_ERRORS + (OSError,) as error:
                raise BagError(f'{self.path}: corrupt MCAP file ({_describe(error)})') from None


class _Scan:
    """One pass over every record: header, schemas, channels, counts, time span, rosbag2 record."""

    def __init__(self, path: Path) -> None:
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.start_time: int | None = None
        self.end_time: int | None = None
        self.rosbag2_metadata: dict | None = None
        self.records: dict[str, dict[str, str]] = {}
        with _open(path) as stream:
            if stream.read(len(_MAGIC)) != _MAGIC:
                raise BagError(f'{path}: not an MCAP file')
            stream.seek(0)
            finished = False
            try:
                for record in StreamReader(stream, validate_crcs=True, record_size_limit=_RECORD_SIZE_LIMIT).records:
                    self._take(path, record)
                    finished = isinstance(record, Footer)
            except BagError:
                raise
            except _READ_ERRORS as error:
                if isinstance(error, EndOfFile) or stream.tell() >= path.stat().st_size:
                    raise BagError(f'{path}: truncated MCAP file, the recording did not finish; '
                                   f'{sum(self.counts.values())} messages can be recovered with '
                                   f'`ros2 run omnibase_bag repair {path}`') from None
                raise BagError(f'{path}: corrupt MCAP file ({_describe(error)})') from None
        if not finished:
            raise BagError(f'{path}: truncated MCAP file (no footer)')

    def _take(self, path: Path, record: object) -> None:
        if isinstance(record, Header) and record.profile != Profile.ROS2:
            raise BagError(f"{path}: not a ROS 2 bag (MCAP profile '{record.profile}', expected 'ros2')")
        if isinstance(record, Schema):
            if record.encoding not in _SCHEMA_ENCODINGS:
                raise BagError(f"{path}: not a ROS 2 bag (schema {record.name} has encoding '{record.encoding}')")
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            if record.message_encoding != MessageEncoding.CDR:
                raise BagError(f"{path}: not a ROS 2 bag (topic {record.topic} has message encoding "
                               f"'{record.message_encoding}', expected 'cdr')")
            self.channels[record.id] = record
        elif isinstance(record, Message):
            if record.channel_id not in self.channels:
                raise BagError(f'{path}: corrupt MCAP file (a message on unknown channel {record.channel_id})')
            self.counts[record.channel_id] = self.counts.get(record.channel_id, 0) + 1
            self.start_time = record.log_time if self.start_time is None else min(self.start_time, record.log_time)
            self.end_time = record.log_time if self.end_time is None else max(self.end_time, record.log_time)
        elif isinstance(record, Metadata) and record.name == METADATA_RECORD:
            self.rosbag2_metadata = _parse_metadata(record)
        elif isinstance(record, Metadata):
            self.records[record.name] = dict(record.metadata)


def salvage(path: str | Path, metadata: dict[str, dict[str, str]] | None = None,
            ) -> Iterator[tuple[Schema | None, Channel, Message]]:
    """Every message readable from a possibly truncated MCAP file, in file order.

    Reading stops quietly at the end of the file or at the first record that cannot be read:
    what a recorder killed with SIGKILL left, up to its last complete chunk.  The metadata records
    read (but ``rosbag2``'s, which describes the finished file) are put into ``metadata`` by name;
    the recorder writes its own before the first message.
    """
    path = Path(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with _open(path) as stream:
        if stream.read(len(_MAGIC)) != _MAGIC:
            raise BagError(f'{path}: not an MCAP file')
        stream.seek(0)
        try:
            for record in StreamReader(stream, validate_crcs=True, record_size_limit=_RECORD_SIZE_LIMIT).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata) and record.name != METADATA_RECORD and metadata is not None:
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Message) and record.channel_id in channels:
                    channel = channels[record.channel_id]
                    yield schemas.get(channel.schema_id), channel, record
        except _READ_ERRORS:
            return


def _summary(channel: Channel, schema: Schema | None, count: int) -> TopicSummary:
    return TopicSummary(
        name=channel.topic, type=schema.name if schema else '', message_count=count,
        offered_qos_profiles=channel.metadata.get('offered_qos_profiles', ''),
        type_hash=channel.metadata.get('topic_type_hash', ''),
        definition=schema.data.decode(errors='replace') if schema else '')


def _parse_metadata(record: Metadata) -> dict | None:
    try:
        parsed = yaml.safe_load(record.metadata.get('serialized_metadata', ''))
    except yaml.YAMLError:
        return None
    return parsed if isinstance(parsed, dict) else None


def _describe(error: BaseException) -> str:
    text = str(error).splitlines()[0] if str(error) else ''
    return f'{type(error).__name__}: {text}' if text else type(error).__name__
