"""A writer thread: subscriptions queue messages, one thread writes them, the executor never waits."""
from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Sequence

from .definitions import MessageDefinition
from .errors import BagError
from .offered_qos import QosProfile
from .writer import BagWriter

__all__ = ['BackgroundWriter']

_STOP = None
_BATCH = 4096  # messages written per lock hold
_POLL = 0.05  # s between checks of the open chunk's age when no message comes


class BackgroundWriter:
    """Feeds a :class:`BagWriter` from a queue on its own thread.

    :meth:`put` is the only call on the subscriptions' path; :attr:`received` counts its calls.
    After a write error the thread drops what still comes and :attr:`error` tells why;
    ``on_error`` is called once, on the writer thread.
    """

    def __init__(self, writer: BagWriter, on_error: Callable[[str], None]) -> None:
        self.writer = writer
        self.received = 0
        self.error: str | None = None
        self._on_error = on_error
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name='bag_writer', daemon=True)
        self._thread.start()

    def add_topic(self, name: str, type_name: str, definition: MessageDefinition,
                  offered_qos_profiles: Sequence[QosProfile], type_hash: str) -> int:
        """Register a topic before its first message is put; return its channel id."""
        with self._lock:
            return self.writer.add_topic(name, type_name, definition, offered_qos_profiles, type_hash)

    def put(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        """Queue one message for writing."""
        self.received += 1
        self._queue.put((channel_id, log_time, data, publish_time))

    def close(self) -> None:
        """Write everything queued, finish the bag (once); raise BagError if writing failed."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(_STOP)
        self._thread.join()
        with self._lock:
            self.writer.finish()

    def _run(self) -> None:
        while True:
            try:
                batch = [self._queue.get(timeout=_POLL)]
            except queue.Empty:
                batch = []
            while batch and batch[-1] is not _STOP and len(batch) < _BATCH:
                try:
                    batch.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            stop = bool(batch) and batch[-1] is _STOP
            self._write([item for item in batch if item is not _STOP])
            if stop:
                return

    def _write(self, batch: list[tuple[int, int, bytes, int]]) -> None:
        if self.error is not None:
            return
        try:
            with self._lock:
                for channel_id, log_time, data, publish_time in batch:
                    self.writer.write(channel_id, log_time, data, publish_time)
                self.writer.flush_if_due()
        except BagError as error:
            self.error = str(error)
            self._on_error(self.error)
