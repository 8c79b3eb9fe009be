"""Small conversions between the model's floats and ROS message fields (REP 103 units)."""
from __future__ import annotations

import math
from collections.abc import Iterable

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """Rotation about z by ``yaw`` rad."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw (rad, in (-pi, pi]) of a rotation quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def time_from_ns(nanoseconds: int) -> Time:
    """A ``builtin_interfaces/Time`` from integer nanoseconds."""
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def time_to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def all_finite(values: Iterable[float]) -> bool:
    """Whether every value is a finite float (no NaN, no Inf)."""
    return all(math.isfinite(v) for v in values)
