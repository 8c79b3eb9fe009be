"""Physical parameters of the three-omni-wheel base (symbols of the paper, SI units)."""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping

from .exceptions import ParameterError

__all__ = ['BaseParameters']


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

    The model applies torques as given: the simulator and the controller saturate them with
    their own ``max_wheel_torque`` parameters.
    """

    wheel_radius: float = 0.040
    base_radius: float = 0.130
    base_mass: float = 11.0
    base_inertia: float = 0.18
    wheel_inertia: float = 3.0e-4
    wheel_friction: float = 0.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ParameterError(field.name, value, 'must be a real number')
            number = float(value)
            if math.isnan(number):
                raise ParameterError(field.name, value, 'is NaN')
            if not math.isfinite(number):
                raise ParameterError(field.name, value, 'must be finite')
            elif field.name == 'wheel_friction':
                if number < 0.0:
                    raise ParameterError(field.name, value, 'must be >= 0')
            elif number <= 0.0:
                raise ParameterError(field.name, value, 'must be > 0')
            object.__setattr__(self, field.name, number)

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
        return 3.0 * self.wheel_inertia / (2.0 * self.wheel_radius**2)

    @property
    def mass_matrix_diagonal(self) -> tuple[float, float, float]:
        r"""Diagonal of the constant M = M_b + G I_r G^T of (7)-(8) (erratum: M33 = I_b + 3 J_r L^2 / r^2).

        .. math:: M = \mathrm{diag}(m_b + k,\; m_b + k,\; I_b + 3 J_r L^2 / r^2)
        """
        k = self.coriolis_coefficient
        yaw = self.base_inertia + 3.0 * self.wheel_inertia * self.base_radius**2 / self.wheel_radius**2
        return (self.base_mass + k, self.base_mass + k, yaw)  # (8), erratum

    @property
    def damping_diagonal(self) -> tuple[float, float, float]:
        r"""Diagonal of the constant friction matrix b G G^T (N s/m, N s/m, N m s/rad; not in the paper).

        .. math:: b\,G G^T = b\,\mathrm{diag}(3/(2 r^2),\; 3/(2 r^2),\; 3 L^2 / r^2)
        """
        b, r = self.wheel_friction, self.wheel_radius
        planar = 1.5 * b / r**2
        return (planar, planar, 3.0 * b * self.base_radius**2 / r**2)
