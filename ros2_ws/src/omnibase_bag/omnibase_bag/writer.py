"""A rosbag2 bag directory with one MCAP file, written as ``ros2 bag record -s mcap`` writes it.

The MCAP file has profile ``ros2``, one schema per message type (name ``pkg/msg/Type``, encoding
``ros2msg``, the text of :mod:`omnibase_bag.definitions`), one channel per topic (message encoding
``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``), chunks with message indexes,
and on :meth:`BagWriter.finish` the ``rosbag2`` metadata record, statistics and the summary; the
directory gets ``metadata.yaml``.  Metadata records given when the writer is made (the recorder's
:data:`~omnibase_bag.platform_info.PLATFORM_RECORD`) go right after the header, so that a killed
recording keeps them, and into ``metadata.yaml``'s ``custom_data`` as ``<record>.<key>``.

Chunks are closed when they exceed ``chunk_size`` bytes or when their first message is older
than ``max_chunk_duration`` seconds (call :meth:`BagWriter.flush_if_due` now and then), and each
closed chunk is handed to the operating system at once: a process killed without warning leaves
every message of the closed chunks readable (:mod:`omnibase_bag.reader` salvages them).

A write that fails (disk full, file size limit) stops the writer with a :class:`BagError`; what
was written stays, and :meth:`finish` still writes ``metadata.yaml`` with the messages of the
chunks that reached the file.
"""
from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mcap.exceptions import UnsupportedCompressionError
from mcap.well_known import MessageEncoding, Profile
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as McapWriter

from .definitions import MessageDefinition
from .errors import BagError
from .metadata import METADATA_RECORD, TopicRecord, bag_information, metadata_record, ros_distro, write_metadata_file
from .offered_qos import QosProfile, dump_profiles

__all__ = ['COMPRESSIONS', 'BagWriter']

COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}
_MESSAGE_RECORD_OVERHEAD = 31  # opcode, length, channel id, sequence, log and publish time
_NEVER = 2**62  # chunk size given to the mcap writer: this class closes the chunks itself


class BagWriter:
    """Writes one bag directory; a context manager whose :meth:`finish` is safe to call twice."""

    def __init__(self, directory: str | Path, chunk_size: int = 1 << 20, max_chunk_duration: float = 0.5,
                 compression: str = 'none', distro: str | None = None,
                 metadata: Mapping[str, Mapping[str, str]] | None = None) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f"compression '{compression}' is not one of {', '.join(COMPRESSIONS)}")
        self.directory = Path(directory)
        self.path = self.directory / f'{self.directory.name}_0.mcap'
        self._chunk_size = chunk_size
        self._max_chunk_duration = max_chunk_duration
        self._distro = distro or ros_distro()
        self._metadata = {name: {key: str(value) for key, value in values.items()} for name, values in (metadata or {}).items()}
        try:
            self.directory.mkdir(parents=True)
            self._file = open(self.path, 'xb')
            self._mcap = McapWriter(self._file, chunk_size=_NEVER, compression=COMPRESSIONS[compression])
            self._mcap.start(profile=Profile.ROS2, library=f'omnibase_bag; {LIBRARY_IDENTIFIER}')
            for name, values in self._metadata.items():
                self._mcap.add_metadata(name, dict(values))
            self._file.flush()
        except FileExistsError:
            raise BagError(f'{self.directory}: the output already exists; choose another name') from None
        except OSError as error:
            raise BagError(f'{self.directory}: cannot create the bag: {error.strerror or error}') from None
        except UnsupportedCompressionError as error:
            raise BagError(f'{self.directory}: {error} (its Python package is not installed)') from None
        self._schemas: dict[str, int] = {}
        self._topics: dict[int, TopicRecord] = {}
        self._pending: dict[int, int] = {}
        self._pending_span: tuple[int, int] | None = None
        self._span: tuple[int, int] | None = None
        self._chunk_bytes = 0
        self._chunk_opened = 0.0
        self._error: str | None = None
        self._finished = False

    @property
    def topics(self) -> list[TopicRecord]:
        """The topics, with the counts of the messages already in closed chunks."""
        return list(self._topics.values())

    @property
    def message_count(self) -> int:
        """Messages in closed chunks (the ones a killed process would keep)."""
        return sum(topic.message_count for topic in self._topics.values())

    @property
    def error(self) -> str | None:
        """Why writing stopped, or None."""
        return self._error

    def add_topic(self, name: str, type_name: str, definition: MessageDefinition,
                  offered_qos_profiles: Sequence[QosProfile] = (), type_hash: str = '') -> int:
        """Register a topic (and its type's schema, once per type); return its channel id."""
        self._check_open()
        try:
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._mcap.register_schema(type_name, definition.encoding, definition.text.encode())
                self._schemas[type_name] = schema_id
            metadata = {'offered_qos_profiles': dump_profiles(offered_qos_profiles), 'topic_type_hash': type_hash}
            channel_id = self._mcap.register_channel(name, MessageEncoding.CDR, schema_id, metadata)
        except OSError as error:
            raise self._stop(error) from None
        self._topics[channel_id] = TopicRecord(name, type_name, tuple(offered_qos_profiles), type_hash)
        return channel_id

    def write(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        """Add one serialized message (times in nanoseconds) to the open chunk."""
        self._check_open()
        try:
            self._mcap.add_message(channel_id, log_time, data, publish_time)
        except OSError as error:
            raise self._stop(error) from None
        self._pending[channel_id] = self._pending.get(channel_id, 0) + 1
        self._pending_span = _widen(self._pending_span, log_time, log_time)
        if self._chunk_bytes == 0:
            self._chunk_opened = time.monotonic()
        self._chunk_bytes += len(data) + _MESSAGE_RECORD_OVERHEAD
        if self._chunk_bytes >= self._chunk_size:
            self.flush()

    def flush_if_due(self) -> None:
        """Close the open chunk if its first message is older than ``max_chunk_duration``."""
        if self._pending_span and time.monotonic() - self._chunk_opened >= self._max_chunk_duration:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand everything written so far to the operating system."""
        self._check_open()
        self._close_chunk()

    def _close_chunk(self) -> None:
        if self._pending_span is None:
            return
        try:
            self._mcap.flush()
        except OSError as error:
            raise self._stop(error) from None
        for channel_id, count in self._pending.items():
            self._topics[channel_id].message_count += count
        self._span = _widen(self._span, *self._pending_span)
        self._pending.clear()
        self._pending_span = None
        self._chunk_bytes = 0

    def finish(self) -> None:
        """Close the last chunk, write the ``rosbag2`` record, the summary and ``metadata.yaml``.

        After a failed write the MCAP file is left as it is (its closed chunks stay readable) and
        ``metadata.yaml`` counts the messages of those chunks; the failure is raised again.
        """
        if self._finished:
            return
        self._finished = True
        try:
            if self._error is None:
                self._close_chunk()
                self._mcap.add_metadata(METADATA_RECORD, metadata_record(self._information()))
                self._mcap.finish()
        except OSError as error:
            self._error = _reason(error)
        except BagError:
            pass  # _close_chunk recorded the reason
        finally:
            try:
                self._file.close()
            except OSError:
                pass
        try:
            write_metadata_file(self.directory, self._information())
        except OSError as error:
            self._error = self._error or f'metadata.yaml: {_reason(error)}'
        if self._error is not None:
            raise BagError(f'{self.path}: {self._error}; {self.message_count} messages kept')

    def _information(self) -> dict[str, Any]:
        start, end = self._span or (None, None)
        custom = {f'{name}.{key}': value for name, values in self._metadata.items() for key, value in values.items()}
        return bag_information(self.path.name, self.topics, start, end, self._distro, custom)

    def _check_open(self) -> None:
        if self._finished:
            raise BagError(f'{self.path}: the bag is already finished')
        if self._error is not None:
            raise BagError(f'{self.path}: writing stopped: {self._error}')

    def _stop(self, error: OSError) -> BagError:
        self._error = _reason(error)
        return BagError(f'{self.path}: writing stopped: {self._error}; '
                        f'{self.message_count} messages in complete chunks are kept')

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.finish()


def _widen(span: tuple[int, int] | None, low: int, high: int) -> tuple[int, int]:
    return (low, high) if span is None else (min(span[0], low), max(span[1], high))


def _reason(error: OSError) -> str:
    return error.strerror or str(error)
