"""Physical parameters of the three-omni-wheel base (symbols of the paper, SI units) and its wheel layout."""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping

from .exceptions import ParameterError

__all__ = ['PAPER_FIRST_WHEEL_ANGLE', 'BaseParameters']

PAPER_FIRST_WHEEL_ANGLE = -math.pi / 6.0
"""The paper's angle of wheel 1 from the chassis x axis (rad): -30 degrees, wheels 2 and 3 at 90 and 210."""

_PHYSICAL = ('wheel_radius', 'base_radius', 'base_mass', 'base_inertia', 'wheel_inertia', 'wheel_friction')


@dataclasses.dataclass(frozen=True)
class BaseParameters:
    """Parameters of the base; all SI.

    The defaults describe a small base of the Festo Robotino class: 80 mm omni wheels
    (r = 0.040 m) about 0.13 m from the centre, about 11 kg of chassis, the yaw inertia
    of a uniform disc of radius 0.18 m (1/2 m R^2 = 0.18 kg m^2), and a wheel spin inertia
    of 3e-4 kg m^2 (wheel plus the motor rotor reflected through the gearbox). They are
    order-of-magnitude estimates from the Robotino's published size and mass, not
    identified values; replace them with identified ones for a real robot.

    Attributes
    ----------
    wheel_radius : float
        r, wheel radius (m), > 0.
    base_radius : float
        L, distance from the chassis centre of mass to each wheel (m), > 0.
    base_mass : float
        m_b, chassis mass (kg), > 0.
    base_inertia : float
        I_b, chassis yaw inertia about the centre of mass (kg m^2), > 0.
    wheel_inertia : float
        J_r, spin inertia of each wheel (kg m^2), > 0.
    wheel_friction : float
        b, viscous friction of each wheel axle (N m s/rad), >= 0; the wheel feels the
        torque ``-b * Omega_r``.
    first_wheel_angle : float
        alpha_1, angle of wheel 1's position from the chassis x axis (rad), finite; wheels 2
        and 3 sit 120 and 240 degrees further counter-clockwise. Default -30 degrees, the paper's
        layout (E of (1) exactly).
    wheel_axis_directions : tuple of 3 int
        +1 where a positive joint rate drives wheel i counter-clockwise about the centre (the
        paper's convention), -1 where the joint axis points the other way.

    The model applies torques as given: the simulator and the controller saturate them with
    their own ``max_wheel_torque`` parameters.
    """

    wheel_radius: float = 0.040
    base_radius: float = 0.130
    base_mass: float = 11.0
    base_inertia: float = 0.18
    wheel_inertia: float = 3.0e-4
    wheel_friction: float = 0.0
    first_wheel_angle: float = PAPER_FIRST_WHEEL_ANGLE
    wheel_axis_directions: tuple[int, int, int] = (1, 1, 1)

    def __post_init__(self) -> None:
        angle = self.first_wheel_angle
        if isinstance(angle, bool) or not isinstance(angle, numbers.Real) or not math.isfinite(angle):
            raise ParameterError('first_wheel_angle', angle, 'must be a finite number (rad)')
        object.__setattr__(self, 'first_wheel_angle', float(angle))
        signs = self.wheel_axis_directions
        try:
            entries = tuple(signs)  # type: ignore[arg-type]
        except TypeError:
            entries = ()
        if len(entries) != 3 or any(isinstance(x, bool) or x not in (1, -1) for x in entries):
            raise ParameterError('wheel_axis_directions', signs, 'must be three entries, each +1 or -1')
        object.__setattr__(self, 'wheel_axis_directions', tuple(int(x) for x in entries))
        for name in _PHYSICAL:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ParameterError(name, value, 'must be a real number')
            number = float(value)
            if math.isnan(number):
                raise ParameterError(name, value, 'is NaN')
            if not math.isfinite(number):
                raise ParameterError(name, value, 'must be finite')
            elif name == 'wheel_friction':
                if number < 0.0:
                    raise ParameterError(name, value, 'must be >= 0')
            elif number <= 0.0:
                raise ParameterError(name, value, 'must be > 0')
            object.__setattr__(self, name, number)

    @classmethod
    def from_mapping(cls, values: Mapping[str, float]) -> BaseParameters:
        """Build from a mapping of field names (e.g. ROS parameters); unknown keys are refused.

        Missing keys keep their defaults.
        """
        known = {field.name for field in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ParameterError(unknown[0], values[unknown[0]], f'unknown; known are {sorted(known)}')
        return cls(**values)

    @property
    def coriolis_coefficient(self) -> float:
        r"""k = 3 J_r / (2 r^2) (kg), the wheel inertia seen in translation; C = k phidot [[0,1,0],[-1,0,0],[0,0,0]] (8)."""
        r = self.wheel_radius
        return 3.0 * self.wheel_inertia / (2.0 * (r * r))

    @property
    def mass_matrix_diagonal(self) -> tuple[float, float, float]:
        r"""Diagonal of the constant M = M_b + G I_r G^T of (7)-(8) (erratum: M33 = I_b + 3 J_r L^2 / r^2).

        .. math:: M = \mathrm{diag}(m_b + k,\; m_b + k,\; I_b + 3 J_r L^2 / r^2)
        """
        k = self.coriolis_coefficient
        r, L = self.wheel_radius, self.base_radius
        yaw = self.base_inertia + 3.0 * self.wheel_inertia * (L * L) / (r * r)
        return (self.base_mass + k, self.base_mass + k, yaw)  # (8), erratum

    @property
    def damping_diagonal(self) -> tuple[float, float, float]:
        r"""Diagonal of the constant friction matrix b G G^T (N s/m, N s/m, N m s/rad; not in the paper).

        .. math:: b\,G G^T = b\,\mathrm{diag}(3/(2 r^2),\; 3/(2 r^2),\; 3 L^2 / r^2)
        """
        b, r = self.wheel_friction, self.wheel_radius
        L = self.base_radius
        planar = 1.5 * b / (r * r)
        return (planar, planar, 3.0 * b * (L * L) / (r * r))
