"""Checks of what arrives from outside, done once at the boundary before anything reaches the state.

Every torque command and every disturbance wrench goes through :func:`validate_torque` or
:func:`validate_wrench`; a value that fails raises :class:`omnibase_model.InputError` (a
ValueError naming the field) and the node drops the message.
"""
from __future__ import annotations

from collections.abc import Sequence

from geometry_msgs.msg import Wrench
from omnibase_model.validation import as_vector

__all__ = ['clip_torque', 'validate_torque', 'validate_wrench']


def validate_torque(values: Sequence[float]) -> list[float]:
    """The three wheel torques (N m) as floats; InputError unless shape (3,) and all finite."""
    return as_vector(values, 'torque', 3).tolist()


def validate_wrench(wrench: Wrench) -> list[float]:
    """The planar part ``[F_x, F_y, tau_z]`` (N, N, N m) of a wrench; InputError unless finite.

    The out-of-plane components cannot act on a base that stays on the ground; they are checked
    (a NaN there means a broken sender) and then ignored.
    """
    values = as_vector([wrench.force.x, wrench.force.y, wrench.torque.z,
                        wrench.force.z, wrench.torque.x, wrench.torque.y], 'wrench', 6)
    return values[:3].tolist()


def clip_torque(torque: Sequence[float], limit: float) -> tuple[list[float], bool]:
    """Each torque clipped to [-limit, limit]; also whether any was clipped."""
    clipped = [min(max(value, -limit), limit) for value in torque]
    return clipped, clipped != list(torque)

