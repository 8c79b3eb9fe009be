"""Reading the controller's input messages: joint states, the odom heading, and which cmd_vel type to take.

Duck-typed on the message fields, so the functions are tested with real messages but need no node.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from omnibase_model.trigonometry import Heading, heading_from_quaternion

__all__ = ['TWIST', 'TWIST_STAMPED', 'JointStateReader', 'choose_cmd_vel_type', 'odometry_heading']

TWIST = 'geometry_msgs/msg/Twist'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'
_UNIT_TOLERANCE = 1e-3  # |x^2 + y^2 + z^2 + w^2 - 1| of an odom orientation


class JointStateReader:
    """Wheel rates Omega_r from the names and velocities of a ``sensor_msgs/JointState``, in the joint order of E.

    The message may list other joints and in any order; the index map is cached per name list.
    ``max_rate`` (rad/s) is the largest wheel rate believed: a larger one refuses the state.
    """

    def __init__(self, joint_names: Sequence[str], max_rate: float) -> None:
        self.joint_names = tuple(joint_names)
        self.max_rate = max_rate
        self._names: tuple[str, ...] = ()
        self._indices: tuple[int, ...] = ()

    def wheel_rates(self, names: Sequence[str], velocity: Sequence[float]) -> tuple[float, float, float]:
        """Omega_r (rad/s) of wheels 1, 2, 3; ValueError naming the field for an unusable message."""
        names = tuple(names)
        if names != self._names:
            self._indices = self._index(names)
            self._names = names
        if len(velocity) != len(names):
            raise ValueError(f'joint_states has {len(velocity)} velocities for {len(names)} joints')
        i, j, k = self._indices
        rates = (velocity[i], velocity[j], velocity[k])
        limit = self.max_rate
        for name, rate in zip(self.joint_names, rates):
            if not -limit <= rate <= limit:  # also NaN
                raise ValueError(f'joint_states velocity of {name} = {rate!r} rad/s is beyond max_joint_rate '
                                 f'= {limit:g} rad/s' if math.isfinite(rate)
                                 else f'joint_states velocity of {name} is {rate!r} (NaN or Inf)')
        return rates

    def wheel_positions(self, names: Sequence[str], position: Sequence[float]) -> tuple[float, float, float] | None:
        """The wheel angles (rad) of the message whose ``wheel_rates`` were just read, or None when it
        carries no positions; ValueError for another length or a non-finite angle."""
        if not position:
            return None
        if len(position) != len(names):
            raise ValueError(f'joint_states has {len(position)} positions for {len(names)} joints')
        i, j, k = self._indices
        angles = (position[i], position[j], position[k])
        for name, angle in zip(self.joint_names, angles):
            if not math.isfinite(angle):
                raise ValueError(f'joint_states position of {name} is {angle!r} (NaN or Inf)')
        return angles

    def _index(self, names: tuple[str, ...]) -> tuple[int, ...]:
        missing = [n for n in self.joint_names if n not in names]
        if missing:
            raise ValueError(f"joint_states lacks {', '.join(missing)} (has: {', '.join(names) or 'no names'})")
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"joint_states names {', '.join(twice)} more than once")
        return tuple(names.index(n) for n in self.joint_names)


class _Quaternion(NamedTuple):
    x: float
    y: float
    z: float
    w: float


def odometry_heading(orientation: Sequence[float]) -> Heading:
    """The heading (cos, sin of the yaw) of the odom orientation (x, y, z, w), without an arctangent;
    ValueError unless it is a finite unit quaternion with a yaw."""
    q = _Quaternion(*orientation)
    norm = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
    if not abs(norm - 1.0) < _UNIT_TOLERANCE:  # also NaN, Inf and overflow
        raise ValueError(f'odom pose.pose.orientation {tuple(q)} is not a unit quaternion')
    try:
        return heading_from_quaternion(*q)
    except ValueError:
        raise ValueError(f'odom pose.pose.orientation {tuple(q)} has no yaw (the x axis is vertical)') from None


def choose_cmd_vel_type(current: str | None, publisher_types: Iterable[str]) -> str | None:
    """The cmd_vel type to subscribe to, given the types its publishers use.

    One of Twist / TwistStamped published: that one. Both: keep ``current`` (TwistStamped if none
    yet). Neither: keep ``current`` (a publisher that left does not change the choice).
    """
    types = set(publisher_types) & {TWIST, TWIST_STAMPED}
    if len(types) == 1:
        return types.pop()
    if types:
        return current or TWIST_STAMPED
    return current

