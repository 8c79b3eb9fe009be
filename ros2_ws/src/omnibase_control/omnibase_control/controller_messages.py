"""The controller's messages as CDR bytes: joint_states and odom read, wheel_torque_cmd and
controller_state packed, without rclpy's message objects.

rclpy turns each received message into a Python object field by field (an Odometry with its 72
covariances costs about 50 us here) and each published one back into C; the controller needs a
few numbers of each. Readers take the raw bytes of a subscription with ``raw=True`` and raise
:class:`omnibase_ros.cdr.CdrError` (a ValueError) naming the field for truncated or garbage bytes;
writers pack with :class:`omnibase_ros.cdr.CdrLayout`, as the simulator does.
"""
from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

from omnibase_ros.cdr import ENCAPSULATION, CdrError, CdrLayout, CdrReader

__all__ = ['ControllerStateWriter', 'JointStateBytes', 'OdometryBytes', 'TorqueCommandWriter']

_NS = 1_000_000_000
_POSE = struct.Struct('<7d')  # geometry_msgs/Pose: position x, y, z, orientation x, y, z, w
_ODOMETRY_DOUBLES = 7 + 36 + 6 + 36  # pose, covariance, twist, covariance


class JointState(NamedTuple):
    """The fields of a sensor_msgs/JointState the controller uses."""

    stamp_ns: int
    names: tuple[str, ...]
    velocity: tuple[float, ...]
    position: tuple[float, ...] = ()
    """Empty when the sender has no positions (joint_state_broadcaster sends them; a driver may not)."""


class _Prefix:
    """The strings after the stamp, parsed once while their bytes stay the same."""

    def __init__(self) -> None:
        self._bytes = b''
        self.value: tuple[str, ...] = ()

    def read(self, reader: CdrReader, parse) -> tuple[str, ...]:
        start, cached = reader.offset, self._bytes
        if cached and reader.data[start:start + len(cached)] == cached:
            reader.offset = start + len(cached)  # the same bytes parse the same way
            return self.value
        value = parse(reader)
        self._bytes, self.value = bytes(reader.data[start:reader.offset]), value
        return value


def _joint_names(reader: CdrReader) -> tuple[str, ...]:
    reader.string('header.frame_id')
    return reader.strings('name')


def _odometry_frames(reader: CdrReader) -> tuple[str, ...]:
    return reader.string('header.frame_id'), reader.string('child_frame_id')


class JointStateBytes:
    """Reads sensor_msgs/JointState CDR bytes (the frame id and the names parsed once per change)."""

    def __init__(self) -> None:
        self._prefix = _Prefix()

    def read(self, data: bytes) -> JointState:
        """Stamp, names, velocities and positions; CdrError for bytes that are not a whole JointState."""
        reader = CdrReader(data)
        stamp = reader.stamp_ns()
        names = self._prefix.read(reader, _joint_names)
        position = reader.doubles('position')
        velocity = reader.doubles('velocity')
        reader.doubles('effort')
        return JointState(stamp, names, velocity, position)


class OdometryBytes:
    """Reads the stamp and the orientation of nav_msgs/Odometry CDR bytes."""

    def __init__(self) -> None:
        self._prefix = _Prefix()

    def read(self, data: bytes) -> tuple[int, tuple[float, float, float, float]]:
        """(stamp in ns, orientation x, y, z, w); CdrError for bytes that are not a whole Odometry."""
        reader = CdrReader(data)
        stamp = reader.stamp_ns()
        self._prefix.read(reader, _odometry_frames)
        pose = reader.unpack(_POSE, 'pose.pose', 8)
        if len(data) < reader.offset + (_ODOMETRY_DOUBLES - 7) * 8:
            raise CdrError(f'pose.covariance, twist: the message ends after {len(data)} bytes')
        return stamp, pose[3:]


class TorqueCommandWriter:
    """omnibase_msgs/WheelTorqueCommand as CDR bytes, for one frame id."""

    def __init__(self, frame_id: str) -> None:
        layout = CdrLayout().stamp()
        self._frame = layout.string(frame_id)
        self._struct = layout.values('d', 3).build()

    def pack(self, stamp_ns: int, torque: Sequence[float]) -> bytes:
        """The message stamped ``stamp_ns`` (>= 0) with the three wheel torques (N m)."""
        return self._struct.pack(ENCAPSULATION, *divmod(stamp_ns, _NS), *self._frame, *torque)


class ArrayCommandWriter:
    """std_msgs/Float64MultiArray of the three wheel torques (empty layout), as CDR bytes: what ros2_control's
    ``effort_controllers/JointGroupEffortController`` takes on ``<name>/commands`` (no stamp)."""

    def __init__(self) -> None:
        layout = CdrLayout()
        self._layout = (*layout.count(0), 0)  # layout.dim: no dimensions; layout.data_offset
        layout.values('I')
        self._count = layout.count(3)
        self._struct = layout.values('d', 3).build()

    def pack(self, stamp_ns: int, torque: Sequence[float]) -> bytes:
        """The array of the three wheel torques (N m); ``stamp_ns`` is not carried (the message has no stamp)."""
        return self._struct.pack(ENCAPSULATION, *self._layout, *self._count, *torque)


class ControllerStateWriter:
    """omnibase_msgs/ControllerState as CDR bytes, for one frame id."""

    def __init__(self, frame_id: str) -> None:
        layout = CdrLayout().stamp()
        self._frame = layout.string(frame_id)
        # command (Twist: linear x y z, angular x y z); reference, measured, error, error_integral,
        # error_derivative, torque: float64[3] each; saturated: bool[3]; lyapunov, lyapunov_rate
        self._struct = layout.values('d', 6 + 6 * 3).values('?', 3).values('d', 2).build()

    def pack(self, stamp_ns: int, command: Sequence[float], reference: Sequence[float],
             measured: Sequence[float], error: Sequence[float], integral: Sequence[float],
             derivative: Sequence[float], torque: Sequence[float], saturated: Sequence[bool],
             lyapunov: float, lyapunov_rate: float) -> bytes:
        """The message stamped ``stamp_ns``; ``command`` is the planar (vx, vy, wz), arrays have 3 values."""
        vx, vy, wz = command
        return self._struct.pack(ENCAPSULATION, *divmod(stamp_ns, _NS), *self._frame, vx, vy, 0.0, 0.0, 0.0, wz,
                                 *reference, *measured, *error, *integral, *derivative, *torque,
                                 *(bool(s) for s in saturated), lyapunov, lyapunov_rate)
