"""Limits a real base puts on a velocity command before it becomes a wheel-rate reference.

The PID law of :mod:`omnibase_model.pid` saturates torques; these limits act earlier, on the
command ``[vx, vy, wz]`` (m/s, m/s, rad/s) and on the wheel-rate reference:

- :func:`clip_velocity`: the linear speed ``|(vx, vy)|`` and ``|wz|`` are clipped; the linear
  part is scaled as a vector, so its direction is kept.
- :class:`AccelerationLimiter`: the command moves towards its target by at most
  ``max_linear_acceleration * dt`` (as a planar vector) and ``max_angular_acceleration * dt``.
- :func:`scale_to_wheel_speed`: if a wheel reference exceeds ``max_wheel_speed``, all three are
  scaled by the same factor, so the chassis keeps the direction of motion (a wheel-wise clip would
  bend it).

Every limit may be ``math.inf`` (off). No ROS. The numpy functions (:func:`clip_velocity`,
:class:`AccelerationLimiter`, :func:`scale_to_wheel_speed`) are the readable form; :func:`clipped_velocity`,
:func:`limited_step` and :func:`scaled_to_wheel_speed` are the same limits on plain floats for the control
loop, in IEEE operations of a fixed order (the tests hold them within round-off of the numpy form).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

__all__ = ['AccelerationLimiter', 'CommandLimits', 'clip_velocity', 'clipped_velocity', 'limited_step', 'planar_norm',
           'scale_to_wheel_speed', 'scaled_to_wheel_speed']

Triple = tuple[float, float, float]

_SURELY_SHORTER = 0.999
"""|x| + |y| <= this times a limit proves the computed norm of (x, y) within it: no norm needed."""


@dataclasses.dataclass(frozen=True)
class CommandLimits:
    """Limits on the velocity command and the wheel-rate reference (each > 0, ``inf`` = off).

    Attributes
    ----------
    max_linear_velocity : float
        Planar speed ``|(vx, vy)|`` (m/s).
    max_angular_velocity : float
        Yaw rate ``|wz|`` (rad/s).
    max_linear_acceleration : float
        Rate of change of the planar command, as a vector (m/s^2).
    max_angular_acceleration : float
        Rate of change of the yaw-rate command (rad/s^2).
    max_wheel_speed : float
        Largest wheel-rate reference ``|Omega_r*_i|`` (rad/s).
    """

    max_linear_velocity: float = math.inf
    max_angular_velocity: float = math.inf
    max_linear_acceleration: float = math.inf
    max_angular_acceleration: float = math.inf
    max_wheel_speed: float = math.inf

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = float(getattr(self, field.name))
            if not value > 0.0:  # also refuses NaN
                raise ValueError(f'{field.name} = {value!r}: must be > 0 (inf = no limit)')
            object.__setattr__(self, field.name, value)


def _clip_norm(vector: Array, limit: float) -> Array:
    """``vector`` scaled down to Euclidean norm ``limit`` if longer."""
    norm = float(np.linalg.norm(vector))
    return vector * (limit / norm) if norm > limit else vector


def _clip(value: float, limit: float) -> float:
    """``value`` clipped to [-limit, limit] (NaN stays NaN)."""
    return limit if value > limit else -limit if value < -limit else value


def clip_velocity(command: Array, limits: CommandLimits) -> Array:
    """``[vx, vy, wz]`` with the planar speed and the yaw rate clipped to their limits."""
    linear = _clip_norm(np.asarray(command[:2], dtype=float), limits.max_linear_velocity)
    return np.array([linear[0], linear[1], _clip(float(command[2]), limits.max_angular_velocity)])


class AccelerationLimiter:
    """Rate limiter on ``[vx, vy, wz]``: the output follows the target at bounded acceleration.

    The output starts at zero (a base at rest). :meth:`reset` puts it back to a given value.
    """

    def __init__(self) -> None:
        self._output = np.zeros(3)

    @property
    def output(self) -> Array:
        """The last limited command, shape (3,)."""
        return self._output.copy()

    def reset(self, value: Array | None = None) -> None:
        """Set the output to ``value`` (default zero) without limiting."""
        self._output = np.zeros(3) if value is None else np.array(value, dtype=float)

    def update(self, target: Array, dt: float, limits: CommandLimits) -> Array:
        """Move towards ``target`` by at most the acceleration limits times ``dt`` (s); return it."""
        step = np.asarray(target, dtype=float) - self._output
        linear = _clip_norm(step[:2], limits.max_linear_acceleration * dt)
        angular = _clip(float(step[2]), limits.max_angular_acceleration * dt)
        self._output = self._output + np.array([linear[0], linear[1], angular])
        return self._output.copy()


def scale_to_wheel_speed(wheel_rates: Array, max_wheel_speed: float) -> tuple[Array, float]:
    """Scale all three wheel rates by one factor so that none exceeds ``max_wheel_speed``.

    Returns
    -------
    rates : ndarray, shape (3,)
        The scaled rates (rad/s); unchanged when within the limit.
    factor : float
        The common factor applied, in (0, 1].
    """
    largest = float(np.max(np.abs(wheel_rates)))
    factor = max_wheel_speed / largest if largest > max_wheel_speed else 1.0
    return np.asarray(wheel_rates, dtype=float) * factor, factor


def planar_norm(x: float, y: float) -> float:
    """|(x, y)| as sqrt(x x + y y): IEEE operations in a fixed order, the same bits on every machine
    (the reference's ``np.linalg.norm`` sums through BLAS, whose kernel is chosen per CPU)."""
    return math.sqrt(x * x + y * y)


def _clip_planar(x: float, y: float, limit: float) -> tuple[float, float]:
    """(x, y) scaled down to norm ``limit`` if longer, as :func:`_clip_norm` does."""
    if abs(x) + abs(y) <= limit * _SURELY_SHORTER:
        return x, y
    norm = planar_norm(x, y)
    if norm > limit:
        scale = limit / norm
        return x * scale, y * scale
    return x, y


def clipped_velocity(command: Triple, limits: CommandLimits) -> Triple:
    """:func:`clip_velocity` on 3 floats."""
    vx, vy = _clip_planar(command[0], command[1], limits.max_linear_velocity)
    return vx, vy, _clip(command[2], limits.max_angular_velocity)


def limited_step(output: Triple, target: Triple, dt: float, limits: CommandLimits) -> Triple:
    """:meth:`AccelerationLimiter.update` on 3 floats: the new output from the last ``output``."""
    ox, oy, ow = output
    sx, sy = _clip_planar(target[0] - ox, target[1] - oy, limits.max_linear_acceleration * dt)
    return ox + sx, oy + sy, ow + _clip(target[2] - ow, limits.max_angular_acceleration * dt)


def scaled_to_wheel_speed(wheel_rates: Triple, max_wheel_speed: float) -> tuple[Triple, float]:
    """:func:`scale_to_wheel_speed` on 3 floats."""
    r1, r2, r3 = wheel_rates
    largest = max(abs(r1), abs(r2), abs(r3))
    if largest > max_wheel_speed:
        factor = max_wheel_speed / largest
        return (r1 * factor, r2 * factor, r3 * factor), factor
    return wheel_rates, 1.0
