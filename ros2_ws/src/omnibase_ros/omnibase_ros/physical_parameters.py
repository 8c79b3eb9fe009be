"""The physical parameters of the base as ROS parameters, declared once for every node that reads them.

Defaults are those of :class:`omnibase_model.BaseParameters`; the ranges are what the model
integrates without overflow (the simulator) and what V and the gain check evaluate (the
controller). All are read-only: they fix the discrete model.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from omnibase_model import BaseParameters

from .parameters import ParameterSpec

__all__ = ['PHYSICAL_NAMES', 'PHYSICAL_PARAMETERS', 'base_parameters']

_MODEL = BaseParameters()


def _directions(value: list[float]) -> str | None:
    return None if len(value) == 3 and all(v in (1.0, -1.0) for v in value) else 'must be three entries, each 1 or -1'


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
    _physical('first_wheel_angle', 'alpha_1, angle of wheel 1 from the chassis x axis (rad); wheels 2 and 3 '
              'sit 120 and 240 degrees further counter-clockwise; -pi/6 is the paper\'s layout', -math.pi, math.pi),
    ParameterSpec('wheel_axis_directions', list, [float(s) for s in _MODEL.wheel_axis_directions],
                  'per wheel, +1 if a positive joint rate drives the chassis counter-clockwise about its '
                  'centre (the paper), -1 if the joint axis points the other way', check=_directions,
                  read_only=True),
)
"""The fields of :class:`omnibase_model.BaseParameters`, in its order."""

PHYSICAL_NAMES: tuple[str, ...] = tuple(spec.name for spec in PHYSICAL_PARAMETERS)


def base_parameters(values: Mapping[str, Any]) -> BaseParameters:
    """BaseParameters from a node's parameter values (other names are ignored; a name missing, as in
    the parameters of a run recorded before it existed, takes its default)."""
    return BaseParameters.from_mapping({spec.name: values.get(spec.name, spec.default) for spec in PHYSICAL_PARAMETERS})
