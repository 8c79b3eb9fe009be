"""cmd_vel and /clock as CDR bytes: Twist and TwistStamped packed and read, Clock read.

The scenario player publishes a command and the controller takes one every control period; as
message objects each costs a Python object per field (TwistStamped, Header, Time, Twist and two
Vector3) on both sides, several times the control step.  Readers take the bytes of a ``raw=True``
subscription and raise :class:`omnibase_ros.cdr.CdrError` (a ValueError) naming the field for
truncated or garbage bytes; writers pack with :class:`omnibase_ros.cdr.CdrLayout`.  Only the
planar components (linear.x, linear.y, angular.z) are read: the others cannot apply to the base.
"""
from __future__ import annotations

import struct
from typing import NamedTuple

from omnibase_ros.cdr import ENCAPSULATION, CdrLayout, CdrReader

__all__ = ['CommandTwist', 'TwistWriter', 'read_clock', 'read_twist', 'read_twist_stamped']

_NS = 1_000_000_000
_TWIST = struct.Struct('<6d')  # geometry_msgs/Twist: linear x y z, angular x y z
_BARE_TWIST = CdrLayout().values('d', 6).build()


class CommandTwist(NamedTuple):
    """The fields of a cmd_vel (geometry_msgs/TwistStamped or Twist) the controller uses."""

    stamp_ns: int | None
    """header.stamp (ns); None for a Twist"""
    frame_id: str
    """header.frame_id; empty for a Twist"""
    velocity: tuple[float, float, float]
    """(linear.x, linear.y, angular.z)"""


def _planar(twist: tuple[float, ...]) -> tuple[float, float, float]:
    return twist[0], twist[1], twist[5]


def read_twist(data: bytes) -> CommandTwist:
    """The planar velocity of geometry_msgs/Twist CDR bytes (no stamp, no frame)."""
    return CommandTwist(None, '', _planar(CdrReader(data).unpack(_TWIST, 'twist', 8)))


def read_twist_stamped(data: bytes) -> CommandTwist:
    """Stamp, frame id and planar velocity of geometry_msgs/TwistStamped CDR bytes."""
    reader = CdrReader(data)
    stamp = reader.stamp_ns()
    frame_id = reader.string('header.frame_id')
    return CommandTwist(stamp, frame_id, _planar(reader.unpack(_TWIST, 'twist', 8)))


def read_clock(data: bytes) -> int:
    """The time (ns) of rosgraph_msgs/Clock CDR bytes."""
    return CdrReader(data).stamp_ns('clock')


class TwistWriter:
    """geometry_msgs/TwistStamped (or Twist, ``stamped=False``) as CDR bytes; one struct per frame id."""

    def __init__(self, stamped: bool) -> None:
        self._stamped = stamped
        self._frames: dict[str, tuple[struct.Struct, tuple[int, bytes]]] = {}

    def pack(self, stamp_ns: int, frame_id: str, velocity: tuple[float, float, float]) -> bytes:
        """The command (vx, vy, wz) stamped ``stamp_ns`` (>= 0) in ``frame_id`` (TwistStamped only)."""
        vx, vy, wz = velocity
        if not self._stamped:
            return _BARE_TWIST.pack(ENCAPSULATION, vx, vy, 0.0, 0.0, 0.0, wz)
        layout = self._frames.get(frame_id)
        if layout is None:
            cdr = CdrLayout().stamp()
            frame = cdr.string(frame_id)
            layout = self._frames[frame_id] = (cdr.values('d', 6).build(), frame)
        packer, frame = layout
        return packer.pack(ENCAPSULATION, *divmod(stamp_ns, _NS), *frame, vx, vy, 0.0, 0.0, 0.0, wz)
