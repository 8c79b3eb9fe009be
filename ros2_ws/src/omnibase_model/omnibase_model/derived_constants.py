r"""The constants derived from :class:`BaseParameters`, computed once for the scalar fast paths.

The integrators, the state readout and the wheel controller run on plain floats; they read
these values instead of recomputing them. E and E^-1 are the rows the numpy reference is built
from (:func:`~omnibase_model.kinematics.wheel_rows`, :func:`~omnibase_model.kinematics.inverse_wheel_rows`);
the diagonal of M and the coefficients of C and b G G^T are the closed forms of (8), which the
tests hold against :func:`~omnibase_model.newton.mass_matrix` and :func:`~omnibase_model.newton.coriolis_matrix`.
"""
from __future__ import annotations

import dataclasses

from .base_parameters import BaseParameters
from .kinematics import inverse_wheel_rows, wheel_rows

__all__ = ['DerivedConstants']

Triple = tuple[float, float, float]
Rows = tuple[Triple, Triple, Triple]


@dataclasses.dataclass(frozen=True, slots=True)
class DerivedConstants:
    """Parameter-only constants of the model (SI units); build with :meth:`of`."""

    wheel_radius: float
    """r (m)."""
    base_radius: float
    """L (m)."""
    wheel_inertia: float
    """J_r (kg m^2)."""
    wheel_friction: float
    """b (N m s/rad)."""
    m11: float
    """M11 = M22 = m_b + k (kg) (8)."""
    m33: float
    """M33 = I_b + 3 J_r L^2 / r^2 (kg m^2) (8), erratum."""
    inv_m11: float
    """1 / M11."""
    inv_m33: float
    """1 / M33."""
    two_m11: float
    """2 M11 (p_{k+1} = 2 M11 v_m - p_k in the midpoint step)."""
    half_inv_m33: float
    """1 / (2 M33) (the midpoint yaw rate (p3_k + p3_{k+1}) / (2 M33))."""
    coriolis: float
    """k = 3 J_r / (2 r^2) (kg), C = k phidot [[0, 1, 0], [-1, 0, 0], [0, 0, 0]] (8)."""
    damping_xy: float
    """c_xy = 3 b / (2 r^2), planar diagonal entry of b G G^T (N s/m)."""
    damping_phi: float
    """c_phi = 3 b L^2 / r^2, yaw diagonal entry of b G G^T (N m s/rad)."""
    inv_r: float
    """1 / r (1/m)."""
    wheel_rows: Rows
    """Rows of E (1)."""
    inverse_rows: Rows
    """Rows of E^-1 (1)."""

    @classmethod
    def of(cls, params: BaseParameters) -> DerivedConstants:
        """The constants of ``params``."""
        r, L = params.wheel_radius, params.base_radius
        m11, _, m33 = params.mass_matrix_diagonal  # (8), erratum
        c_xy, _, c_phi = params.damping_diagonal
        return cls(
            wheel_radius=r,
            base_radius=L,
            wheel_inertia=params.wheel_inertia,
            wheel_friction=params.wheel_friction,
            m11=m11,
            m33=m33,
            inv_m11=1.0 / m11,
            inv_m33=1.0 / m33,
            two_m11=2.0 * m11,
            half_inv_m33=0.5 / m33,
            coriolis=params.coriolis_coefficient,  # (8)
            damping_xy=c_xy,
            damping_phi=c_phi,
            inv_r=1.0 / r,
            wheel_rows=wheel_rows(params),  # E (1)
            inverse_rows=inverse_wheel_rows(params),  # E^-1 of (1)
        )
