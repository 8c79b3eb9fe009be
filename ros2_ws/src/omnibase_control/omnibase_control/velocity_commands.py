"""Velocity commands as the controller keeps them: checked once on arrival, ordered by time.

A :class:`VelocityCommand` is ``[vx, vy, wz]`` in the chassis frame (``base_link``, the REP 105
meaning of ``cmd_vel``) or in the fixed frame (``odom``), with the time it is valid from (the
header stamp of a TwistStamped, the arrival time of a Twist). :class:`CommandBuffer` answers
"which command holds at time t" (the latest stamped <= t), which is what the LOCKSTEP protocol
asks of the controller. No ROS here.
"""
from __future__ import annotations

import bisect
import math
import numbers
from typing import NamedTuple

from .command_limits import planar_norm

__all__ = ['CommandBuffer', 'Refusal', 'VelocityCommand', 'command_problem',
           'velocity_problem']



class VelocityCommand(NamedTuple):
    """A planar velocity command."""

    stamp_ns: int
    """Time the command holds from (ns, on the controller's time line)."""
    frame: str
    """:data:`~omnibase_ros.contract.CHASSIS_FRAME` or :data:`~omnibase_ros.contract.FIXED_FRAME`."""
    velocity: tuple[float, float, float]
    """[vx (m/s), vy (m/s), wz (rad/s)] in ``frame``."""


class Refusal(NamedTuple):
    """Why a command is not used."""

    kind: str
    """'malformed', 'non-finite', 'too fast', 'frame' or 'stale': one warning stream each."""
    reason: str


def _is_real(value: object) -> bool:
    return type(value) is float or (isinstance(value, numbers.Real) and not isinstance(value, bool))


def velocity_problem(velocity: tuple[float, float, float], reject_linear: float,
                     reject_angular: float) -> Refusal | None:
    """Why a command must be ignored (not 3 numbers, NaN/Inf or absurdly large), or None if it is usable.

    ``reject_linear`` (m/s) bounds the planar speed, ``reject_angular`` (rad/s) the yaw rate.
    Values between the velocity limits and these bounds are clipped later, not ignored.
    """
    if not (isinstance(velocity, (tuple, list)) and len(velocity) == 3
            and _is_real(velocity[0]) and _is_real(velocity[1]) and _is_real(velocity[2])):
        return Refusal('malformed', f'velocity {velocity!r} is not 3 numbers')
    try:
        finite = math.isfinite(velocity[0]) and math.isfinite(velocity[1]) and math.isfinite(velocity[2])
    except OverflowError:  # an int beyond float
        finite = False
    if not finite:
        return Refusal('non-finite', f'{list(velocity)} contains NaN or Inf')
    speed = planar_norm(velocity[0], velocity[1])
    if speed > reject_linear:
        return Refusal('too fast', f'linear speed {speed:.3g} m/s is above reject_linear_velocity = '
                                   f'{reject_linear:g} m/s')
    if abs(velocity[2]) > reject_angular:
        return Refusal('too fast', f'yaw rate {velocity[2]:.3g} rad/s is above reject_angular_velocity = '
                                   f'{reject_angular:g} rad/s')
    return None


def command_problem(command: VelocityCommand) -> Refusal | None:
    """Why ``command`` is not a command at all (stamp not an integer, frame not a string), or None."""
    stamp = command.stamp_ns
    if not (type(stamp) is int or (isinstance(stamp, numbers.Integral) and not isinstance(stamp, bool))):
        return Refusal('malformed', f'stamp {command.stamp_ns!r} is not an integer of nanoseconds')
    if not isinstance(command.frame, str):
        return Refusal('malformed', f'frame {command.frame!r} is not a string')
    return None


class CommandBuffer:
    """Commands ordered by ``stamp_ns``; a later arrival with an equal stamp replaces the earlier.

    Holds at most ``capacity`` commands (the oldest go first); :meth:`latest_at` also forgets
    every command older than the one it returns, since time only moves forward.
    """

    def __init__(self, capacity: int = 256) -> None:
        self._capacity = capacity
        self._stamps: list[int] = []
        self._commands: list[VelocityCommand] = []

    def __len__(self) -> int:
        return len(self._commands)

    @property
    def newest_stamp(self) -> int | None:
        """Largest stamp held (ns), or None when empty."""
        return self._stamps[-1] if self._stamps else None

    def clear(self) -> None:
        """Forget every command."""
        self._stamps.clear()
        self._commands.clear()

    def add(self, command: VelocityCommand) -> None:
        """Insert ``command`` at its time."""
        index = bisect.bisect_left(self._stamps, command.stamp_ns)
        if index < len(self._stamps) and self._stamps[index] == command.stamp_ns:
            self._commands[index] = command
        else:
            self._stamps.insert(index, command.stamp_ns)
            self._commands.insert(index, command)
        if len(self._commands) > self._capacity:
            del self._stamps[0], self._commands[0]

    def latest_at(self, now_ns: int) -> VelocityCommand | None:
        """The latest command stamped <= ``now_ns``, or None if there is none."""
        index = bisect.bisect_right(self._stamps, now_ns) - 1
        if index < 0:
            return None
        del self._stamps[:index], self._commands[:index]
        return self._commands[0]
