"""The physical parameters of the base as ROS parameters, declared once for every node that reads them.

Defaults are those of :class:`omnibase_model.BaseParameters`; the ranges are what the model
integrates without overflow (the simulator) and what V and the gain check evaluate (the
controller). All are read-only: they fix the discrete model.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from omnibase_model import BaseParameters

from .parameters import ParameterSpec

__all__ = ['PHYSICAL_NAMES', 'PHYSICAL_PARAMETERS', 'base_parameters']

_MODEL = BaseParameters()


def _physical(name: str, description: str, minimum: float, maximum: float) -> ParameterSpec:
    return ParameterSpec(name, float, getattr(_MODEL, name), description, minimum=minimum, maximum=maximum,
                         read_only=True)


PHYSICAL_PARAMETERS: tuple[ParameterSpec, ...] = (
    _physical('wheel_radius', 'r, wheel radius (m)', 1e-3, 1.0),
    _physical('base_radius', 'L, distance from the centre of mass to each wheel (m)', 1e-3, 10.0),
    _physical('base_mass', 'm_b, chassis mass (kg)', 1e-3, 1e4),
    _physical('base_inertia', 'I_b, chassis yaw inertia (kg m^2)', 1e-6, 1e4),
    _physical('wheel_inertia', 'J_r, spin inertia of each wheel (kg m^2)', 1e-9, 100.0),
    _physical('wheel_friction', 'b, viscous friction of each wheel axle (N m s/rad); the wheel feels -b Omega_r',
              0.0, 100.0),
)
"""The fields of :class:`omnibase_model.BaseParameters`, in its order."""

PHYSICAL_NAMES: tuple[str, ...] = tuple(spec.name for spec in PHYSICAL_PARAMETERS)


def base_parameters(values: Mapping[str, Any]) -> BaseParameters:
    """BaseParameters from a node's parameter values (other names are ignored)."""
    return BaseParameters.from_mapping({name: values[name] for name in PHYSICAL_NAMES})
