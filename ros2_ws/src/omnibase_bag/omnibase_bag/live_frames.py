"""/tf for the live view where nothing publishes it (the PyPI wheels have no tf2_msgs).

The frames robot_state_publisher and the simulator would broadcast, derived from the messages the
live view receives anyway: odom -> base_link from ``odom`` (its header and child frame, its pose),
and each moving joint of ``robot_description`` at its angle in ``joint_states``, packed as the
simulator packs its own /tf (:class:`omnibase_ros.transforms.TransformMessage`).  One message
goes out per instant, once the odometry and the joint state of the same stamp are both in (in
either order, within the last ``PAIRING_WINDOW`` instants); before a robot_description has come,
the odometry alone gives odom -> base_link.  The base is planar: the odometry's yaw quaternion
(z, w) is taken, its x and y are 0.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from typing import Any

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

    def odometry(self, msg: Any) -> bytes | None:
        """Take a nav_msgs/Odometry; the TFMessage of its instant when complete, else None.

        ValueError naming the field for a pose that is not finite.
        """
        position, orientation = msg.pose.pose.position, msg.pose.pose.orientation
        values = (position.x, position.y, orientation.z, orientation.w)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'odom pose is not finite: {values}')
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        pose = (msg.header.frame_id, msg.child_frame_id, *values)
        if not self._joints:
            return self._pack(stamp, pose, {})
        angles = self._angles.pop(stamp, None)
        if angles is None:
            _keep(self._poses, stamp, pose)
            return None
        return self._pack(stamp, pose, angles)

    def joint_state(self, msg: Any) -> bytes | None:
        """Take a sensor_msgs/JointState; the TFMessage of its instant when complete, else None.

        ValueError for names and positions of different lengths or angles that are not finite.
        """
        if len(msg.name) != len(msg.position):
            raise ValueError(f'joint_states has {len(msg.name)} names but {len(msg.position)} positions')
        angles = dict(zip(msg.name, (float(p) for p in msg.position)))
        if not all(math.isfinite(a) for a in angles.values()):
            raise ValueError(f'joint_states position is not finite: {list(msg.position)}')
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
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
