"""Plain CDR of messages whose strings and sequence lengths are fixed: one ``struct`` each.

rclpy copies a message object into its C form field by field before the middleware serialises
it; for the simulator's state messages (an Odometry carries 72 covariances) that costs more
than the physics.  For one node their strings (frame ids, joint names) and sequence lengths
never change, so a whole message is one :class:`struct.Struct`, packed with the constant parts
and the values of the instant, and published as bytes.

Encoding (what rmw_fastrtps writes): the 4-byte encapsulation header of little-endian plain
CDR, then the fields in declaration order, each primitive aligned to its size from the start of
the body; a string is a uint32 length counting its NUL, its bytes and the NUL; a sequence is a
uint32 count and the elements; a fixed array is the elements alone.
"""
from __future__ import annotations

import struct

__all__ = ['ENCAPSULATION', 'CdrError', 'CdrLayout', 'CdrReader']

ENCAPSULATION = b'\x00\x01\x00\x00'
"""CDR_LE: plain CDR, little endian, no options."""


class CdrError(ValueError):
    """Bytes that are not the plain little-endian CDR of the expected message (truncated, garbage)."""


class CdrLayout:
    """The fields of one message body in order; :meth:`build` gives the struct of the message.

    The struct's first argument is :data:`ENCAPSULATION`; string and count arguments are the
    tuples that :meth:`string` and :meth:`count` return.
    """

    def __init__(self) -> None:
        self._codes = ['<4s']
        self._size = 0  # bytes of the body so far (alignment counts from the body's start)

    def values(self, code: str, count: int = 1) -> CdrLayout:
        """``count`` primitives of struct code ``code`` (``i``, ``I``, ``d``)."""
        size = struct.calcsize('<' + code)
        padding = -self._size % size
        if padding:
            self._codes.append(f'{padding}x')
        self._codes.append(f'{count}{code}')
        self._size += padding + count * size
        return self

    def stamp(self) -> CdrLayout:
        """A builtin_interfaces/Time: int32 sec, uint32 nanosec."""
        return self.values('i').values('I')

    def string(self, text: str) -> tuple[int, bytes]:
        """A string field; returns its arguments (length with the NUL, the bytes with the NUL)."""
        data = text.encode() + b'\0'
        self.values('I')
        self._codes.append(f'{len(data)}s')
        self._size += len(data)
        return len(data), data

    def count(self, length: int) -> tuple[int]:
        """The uint32 count of a sequence; returns its argument."""
        self.values('I')
        return (length,)

    def build(self) -> struct.Struct:
        """The struct of the message laid out so far."""
        return struct.Struct(''.join(self._codes))


_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')


class CdrReader:
    """Reads the fields of one little-endian plain CDR message in order, bounds-checked.

    Every method raises :class:`CdrError` naming the field when the bytes end early or a count or
    length cannot be right; nothing else escapes.  ``offset`` counts from the start of ``data``
    (the body starts after the 4-byte encapsulation header).
    """

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[:2] != ENCAPSULATION[:2]:
            raise CdrError(f'not little-endian plain CDR (header {bytes(data[:4]).hex() or "missing"})')
        self.data = data
        self.offset = 4

    def _align(self, size: int) -> None:
        self.offset += -(self.offset - 4) % size

    def unpack(self, layout: struct.Struct, field: str, align: int) -> tuple:
        """The values of the fixed-size ``layout`` (little-endian codes) aligned to ``align`` bytes."""
        self._align(align)
        end = self.offset + layout.size
        if end > len(self.data):
            raise CdrError(f'{field}: the message ends after {len(self.data)} bytes')
        values = layout.unpack_from(self.data, self.offset)
        self.offset = end
        return values

    def stamp_ns(self, field: str = 'header.stamp') -> int:
        """A builtin_interfaces/Time in nanoseconds."""
        sec, nanosec = self.unpack(_STAMP, field, 4)
        if nanosec >= 1_000_000_000:
            raise CdrError(f'{field}: nanosec {nanosec} is not below 1e9')
        return sec * 1_000_000_000 + nanosec

    def count(self, field: str, element_size: int) -> int:
        """The uint32 count of a sequence, checked against the bytes left."""
        (count,) = self.unpack(_U32, field, 4)
        if count * element_size > len(self.data) - self.offset:
            raise CdrError(f'{field}: {count} elements do not fit in the {len(self.data)} bytes of the message')
        return count

    def string(self, field: str) -> str:
        """A string (uint32 length with the NUL, the bytes, the NUL)."""
        length = self.count(field, 1)
        start, end = self.offset, self.offset + length
        if length == 0 or self.data[end - 1] != 0:
            raise CdrError(f'{field}: the string is not NUL-terminated')
        self.offset = end
        try:
            return bytes(self.data[start:end - 1]).decode()
        except UnicodeDecodeError:
            raise CdrError(f'{field}: the string is not UTF-8') from None

    def strings(self, field: str) -> tuple[str, ...]:
        """A sequence of strings."""
        return tuple(self.string(f'{field}[{i}]') for i in range(self.count(field, 4)))

    def doubles(self, field: str) -> tuple[float, ...]:
        """A sequence of float64."""
        count = self.count(field, 8)
        return self.unpack(struct.Struct(f'<{count}d'), field, 8) if count else ()
