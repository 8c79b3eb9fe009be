"""/tf for the live view where nothing publishes it (the PyPI wheels have no tf2_msgs).

The frames robot_state_publisher and the simulator would broadcast, derived from the messages the
live view receives anyway: odom -> base_link from ``odom`` (its header and child frame, its pose),
read straight from the CDR bytes (rclpy's deserialisation of an Odometry costs 0.2 ms, as much as
all the rest of the live view's work per instant),
and each moving joint of ``robot_description`` at its angle in ``joint_states``, packed as the
simulator packs its own /tf (:class:`omnibase_ros.transforms.TransformMessage`).  One message
goes out per instant, once the odometry and the joint state of the same stamp are both in (in
either order, within the last ``PAIRING_WINDOW`` instants); before a robot_description has come,
the odometry alone gives odom -> base_link.  The base is planar: the odometry's yaw quaternion
(z, w) is taken, its x and y are 0.
"""
from __future__ import annotations

import math
import struct
from collections import OrderedDict
from typing import Any

from omnibase_ros.contract import JOINT_STATES_TOPIC, ODOM_TOPIC
from omnibase_ros.transforms import Joint, TransformMessage, parse_joints

__all__ = ['PAIRING_WINDOW', 'TF_MESSAGE', 'TF_MESSAGE_TEXT', 'DerivedFrames']

PAIRING_WINDOW = 64
"""Instants whose odometry or joint state waits for its partner (a batch of messages, taken topic
after topic, holds several instants of each)."""

TF_MESSAGE = 'tf2_msgs/msg/TFMessage'
TF_MESSAGE_TEXT = 'geometry_msgs/TransformStamped[] transforms\n'
"""tf2_msgs/msg/TFMessage.msg of ROS 2 Jazzy (its dependencies are installed)."""

_Stamp = tuple[int, int]
_Pose = tuple[str, str, float, float, float, float]  # odom frame, base frame, x, y, qz, qw


class DerivedFrames:
    """Pairs odometry and joint states of one stamp into a TFMessage (CDR bytes)."""

    def __init__(self) -> None:
        self._joints: tuple[Joint, ...] = ()
        self._messages: dict[tuple[str, str, tuple[str, ...]], TransformMessage] = {}
        self._poses: OrderedDict[_Stamp, _Pose] = OrderedDict()  # waiting for their joint state
        self._angles: OrderedDict[_Stamp, dict[str, float]] = OrderedDict()  # waiting for their odometry

    def set_description(self, urdf: str) -> None:
        """The URDF of ``robot_description``; ValueError (one line) if its joints cannot be read."""
        self._joints = parse_joints(urdf)
        self._messages.clear()

    def odometry(self, data: bytes) -> bytes | None:
        """Take a nav_msgs/Odometry (CDR); the TFMessage of its instant when complete, else None.

        ValueError naming the field for truncated bytes or a pose that is not finite.
        """
        reader = _CdrReader(data, ODOM_TOPIC)
        stamp = reader.read('iI')
        odom_frame, base_frame = reader.string(), reader.string()
        x, y, _, _, _, qz, qw = reader.read('d', 7)  # pose.pose: position, orientation
        if not all(math.isfinite(v) for v in (x, y, qz, qw)):
            raise ValueError(f'odom pose is not finite: {(x, y, qz, qw)}')
        pose = (odom_frame, base_frame, x, y, qz, qw)
        if not self._joints:
            return self._pack(stamp, pose, {})
        angles = self._angles.pop(stamp, None)
        if angles is None:
            _keep(self._poses, stamp, pose)
            return None
        return self._pack(stamp, pose, angles)

    def joint_state(self, data: bytes) -> bytes | None:
        """Take a sensor_msgs/JointState (CDR); the TFMessage of its instant when complete, else None.

        ValueError for truncated bytes, names and positions of different lengths or angles that are
        not finite.
        """
        reader = _CdrReader(data, JOINT_STATES_TOPIC)
        stamp = reader.read('iI')
        reader.string()  # header.frame_id
        names = [reader.string() for _ in range(reader.count())]
        positions = reader.read('d', reader.count())
        if len(names) != len(positions):
            raise ValueError(f'joint_states has {len(names)} names but {len(positions)} positions')
        if not all(math.isfinite(a) for a in positions):
            raise ValueError(f'joint_states position is not finite: {list(positions)}')
        angles = dict(zip(names, positions))
        pose = self._poses.pop(stamp, None)
        if pose is None:
            _keep(self._angles, stamp, angles)
            return None
        return self._pack(stamp, pose, angles)

    def _pack(self, stamp: _Stamp, pose: _Pose, angles: dict[str, float]) -> bytes:
        (sec, nanosec), (odom_frame, base_frame, x, y, qz, qw) = stamp, pose
        names = tuple(joint.name for joint in self._joints if joint.name in angles)
        key = (odom_frame, base_frame, names)
        message = self._messages.get(key)
        if message is None:
            message = TransformMessage(odom_frame, base_frame, [j for j in self._joints if j.name in names])
            self._messages[key] = message
        return message.pack(sec, nanosec, x, y, qz, qw, [angles[name] for name in names])


def _keep(waiting: OrderedDict, stamp: _Stamp, value: Any) -> None:
    waiting[stamp] = value
    if len(waiting) > PAIRING_WINDOW:
        waiting.popitem(last=False)


class _CdrReader:
    """Fields of a CDR message body in order (the alignment rules of :mod:`omnibase_ros.cdr`)."""

    def __init__(self, data: bytes, topic: str) -> None:
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise ValueError(f'{topic}: {len(data)} bytes that are not plain CDR')
        self._data, self._topic = data, topic
        self._order = '<' if data[1] == 1 else '>'
        self._position = 0  # in the body, after the 4-byte encapsulation header

    def read(self, code: str, count: int = 1) -> tuple:
        """``count`` primitives of one struct code, or each code of ``code`` once (same size)."""
        size = struct.calcsize('<' + code[0])
        self._position += -self._position % size
        layout = f'{self._order}{count}{code}' if len(code) == 1 else self._order + code
        try:
            values = struct.unpack_from(layout, self._data, 4 + self._position)
        except struct.error:
            raise ValueError(f'{self._topic}: truncated message ({len(self._data)} bytes)') from None
        self._position += struct.calcsize(layout)
        return values

    def count(self) -> int:
        """A sequence length, at most what the remaining bytes can hold."""
        (length,) = self.read('I')
        if length > len(self._data):
            raise ValueError(f'{self._topic}: sequence of {length} in a message of {len(self._data)} bytes')
        return length

    def string(self) -> str:
        (length,) = self.read('I')
        start = 4 + self._position
        raw = self._data[start:start + length]
        if length == 0 or len(raw) != length:
            raise ValueError(f'{self._topic}: truncated string ({len(self._data)} bytes)')
        self._position += length
        return raw[:-1].decode(errors='replace')
