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

__all__ = ['ENCAPSULATION', 'CdrLayout']

ENCAPSULATION = b'\x00\x01\x00\x00'
"""CDR_LE: plain CDR, little endian, no options."""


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
