"""Reading the controller's input messages: joint states, twists, and which cmd_vel type to take.

Duck-typed on the message fields, so the functions are tested with real messages but need no node.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ['TWIST', 'TWIST_STAMPED', 'JointStateReader', 'choose_cmd_vel_type', 'planar_twist']

TWIST = 'geometry_msgs/msg/Twist'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'


class JointStateReader:
    """Wheel rates Omega_r from ``sensor_msgs/JointState`` messages, in the joint order of E.

    The message may list other joints and in any order; the index map is cached per name list.
    """

    def __init__(self, joint_names: Sequence[str]) -> None:
        self.joint_names = tuple(joint_names)
        self._names: tuple[str, ...] = ()
        self._indices: list[int] = []

    def wheel_rates(self, msg) -> NDArray[np.float64]:
        """Omega_r (rad/s), shape (3,); ValueError with the reason for an unusable message."""
        names = tuple(msg.name)
        if names != self._names:
            missing = [n for n in self.joint_names if n not in names]
            if missing:
                raise ValueError(f"joint_states lacks {', '.join(missing)} (has: {', '.join(names) or 'no names'})")
            self._names, self._indices = names, [names.index(n) for n in self.joint_names]
        if len(msg.velocity) != len(names):
            raise ValueError(f'joint_states has {len(msg.velocity)} velocities for {len(names)} joints')
        rates = np.array([msg.velocity[i] for i in self._indices], dtype=float)
        if not np.all(np.isfinite(rates)):
            raise ValueError(f'joint_states wheel velocities {rates.tolist()} contain NaN or Inf')
        return rates


def planar_twist(twist) -> tuple[float, float, float]:
    """[linear.x, linear.y, angular.z] of a ``geometry_msgs/Twist``; the other components do not apply."""
    return (float(twist.linear.x), float(twist.linear.y), float(twist.angular.z))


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

