"""Checks of what arrives from outside, done once at the boundary before anything reaches the state.

Every torque command, disturbance wrench and reset request goes through :func:`validate_torque`
(:func:`validate_effort_array` for a std_msgs/Float64MultiArray), :func:`validate_wrench` or
:func:`validate_reset`; a value that fails raises
:class:`omnibase_model.InputError` (a ValueError naming the field) and the node drops the message
or refuses the request.  Finite but absurd values are refused against the physical bounds of
:class:`InputBounds` (the node's ``max_*`` parameters); torques beyond the motor limit are clipped.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from geometry_msgs.msg import Twist, Wrench
from omnibase_model import InputError
from omnibase_model.validation import as_vector

__all__ = ['MAX_YAW', 'InputBounds', 'clip_torque', 'validate_effort_array', 'validate_reset', 'validate_torque',
           'validate_wrench']


class InputBounds(NamedTuple):
    """The largest inputs the simulator takes (the parameters of the same names)."""

    max_disturbance_force: float
    """|F| of a disturbance (N)."""
    max_disturbance_torque: float
    """|tau| of a disturbance (N m)."""
    max_reset_position: float
    """|x| and |y| a reset may set (m)."""
    max_reset_speed: float
    """|v| of the chassis velocity a reset may set (m/s), out-of-plane component included."""
    max_reset_yaw_rate: float
    """|omega| a reset may set (rad/s), roll and pitch rates included."""


MAX_YAW = math.pi
"""|yaw| (rad) of a start pose (``initial_yaw``) or a reset."""


def validate_torque(values: Sequence[float]) -> list[float]:
    """The three wheel torques (N m) as floats; InputError unless shape (3,) and all finite."""
    if type(values) is tuple and len(values) == 3 and all(type(v) is float and math.isfinite(v) for v in values):
        return list(values)  # what the CDR reader gives, once per command: no numpy
    return as_vector(values, 'torque', 3).tolist()


def validate_effort_array(values: Sequence[float]) -> list[float]:
    """The three wheel torques (N m) of a Float64MultiArray's ``data``, in joint order; InputError naming
    ``data`` unless exactly 3 entries, all finite."""
    if len(values) != 3:
        raise InputError('data', f'needs 3 entries (wheel 1, 2, 3 torques), got {len(values)}')
    for i, value in enumerate(values):
        if not math.isfinite(value):
            raise InputError(f'data[{i}]', f'{value} is not finite')
    return [float(v) for v in values]


def _bounded(name: str, magnitude: float, bound: float, parameter: str, unit: str) -> None:
    if not magnitude <= bound:
        raise InputError(name, f'|{name}| = {magnitude:g} {unit} is beyond {parameter} = {bound:g} {unit}')


def validate_wrench(wrench: Wrench, bounds: InputBounds) -> list[float]:
    """The planar part ``[F_x, F_y, tau_z]`` (N, N, N m) of a wrench; InputError unless finite and bounded.

    The out-of-plane components cannot act on a base that stays on the ground; they are checked
    (a NaN or a huge value there means a broken sender) and then ignored.
    """
    force, torque = wrench.force, wrench.torque
    fx, fy, tz, fz, tx, ty = as_vector([force.x, force.y, torque.z, force.z, torque.x, torque.y],
                                       'wrench', 6).tolist()
    _bounded('wrench.force', math.hypot(fx, fy, fz), bounds.max_disturbance_force, 'max_disturbance_force', 'N')
    _bounded('wrench.torque', math.hypot(tx, ty, tz), bounds.max_disturbance_torque,
             'max_disturbance_torque', 'N m')
    return [fx, fy, tz]


def validate_reset(pose: Sequence[float], twist: Twist,
                   bounds: InputBounds) -> tuple[list[float], list[float]]:
    """Pose ``[x, y, yaw]`` and chassis velocity ``[v_x, v_y, omega]`` of a reset; InputError unless in bounds.

    The out-of-plane twist components are bounded with the planar ones (a huge value there
    means a broken sender) and then ignored.
    """
    pose = as_vector(pose, 'pose', 3).tolist()
    linear, angular = twist.linear, twist.angular
    vx, vy, wz, vz, wx, wy = as_vector([linear.x, linear.y, angular.z, linear.z, angular.x, angular.y],
                                       'twist', 6).tolist()
    _bounded('pose.x', abs(pose[0]), bounds.max_reset_position, 'max_reset_position', 'm')
    _bounded('pose.y', abs(pose[1]), bounds.max_reset_position, 'max_reset_position', 'm')
    _bounded('pose.yaw', abs(pose[2]), MAX_YAW, 'pi', 'rad')
    _bounded('twist.linear', math.hypot(vx, vy, vz), bounds.max_reset_speed, 'max_reset_speed', 'm/s')
    _bounded('twist.angular', math.hypot(wx, wy, wz), bounds.max_reset_yaw_rate, 'max_reset_yaw_rate', 'rad/s')
    return pose, [vx, vy, wz]


def clip_torque(torque: Sequence[float], limit: float) -> tuple[list[float], bool]:
    """Each torque clipped to [-limit, limit]; also whether any was clipped."""
    clipped = [min(max(value, -limit), limit) for value in torque]
    return clipped, clipped != list(torque)
