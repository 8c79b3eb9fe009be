"""ROS-free model of a holonomic base on three omni wheels (plain Python and numpy).

Equation numbers refer to the paper in ``/work/shared/paper.md`` (with its erratum: M is
computed from its definition).

Modules
-------
exceptions
    :class:`OmnibaseError` (a ValueError), :class:`ParameterError`, :class:`InputError`.
parameters
    :class:`BaseParameters`, the frozen physical parameters (r, L, m_b, I_b, J_r, b, torque limit).
validation
    Boundary checks of arrays (:func:`validate_state`, :func:`validate_input`).
kinematics
    Differential kinematics (1)-(3): R(q), E, G(q) = R^T E^T, wheel/chassis/world rates.
newton
    Newton force balance (4)-(8): M, C, :func:`newton_dynamics`.
lagrange
    Euler-Lagrange with multipliers (9)-(12) as a KKT system, and the reduced form (13)-(15).
port_hamiltonian
    Port-Hamiltonian model (16)-(21), passivity terms and the rolling forces lambda = r F_r.
integrators
    Passive implicit midpoint integrator (one base, and N bases with numpy), RK4 reference.
bond_graph, pid
    Bond-graph formulation and the PID velocity law (written separately).
"""

from .exceptions import InputError, OmnibaseError, ParameterError
from .integrators import BatchMidpointIntegrator, MidpointIntegrator, StepResult, rk4_step
from .kinematics import (
    chassis_to_wheel_rates,
    chassis_to_world,
    input_matrix,
    input_matrix_rate,
    rotation,
    wheel_matrix,
    wheel_matrix_inverse,
    wheel_rates_to_chassis,
    world_to_chassis,
    world_to_wheel_rates,
)
from .lagrange import LagrangeResult, ReducedDynamics, lagrange_kkt, reduced_dynamics
from .newton import NewtonResult, coriolis_matrix, friction_matrix, mass_matrix, newton_dynamics
from .parameters import BaseParameters
from .port_hamiltonian import (
    RollingForces,
    dissipated_power,
    dissipation_matrix,
    hamiltonian,
    hamiltonian_gradient,
    input_matrix_ph,
    interconnection_matrix,
    output,
    rolling_forces,
    state_derivative,
    supplied_power,
)
from .validation import validate_input, validate_state

__all__ = [
    'BaseParameters',
    'BatchMidpointIntegrator',
    'InputError',
    'LagrangeResult',
    'MidpointIntegrator',
    'NewtonResult',
    'OmnibaseError',
    'ParameterError',
    'ReducedDynamics',
    'RollingForces',
    'StepResult',
    'chassis_to_wheel_rates',
    'chassis_to_world',
    'coriolis_matrix',
    'dissipated_power',
    'dissipation_matrix',
    'friction_matrix',
    'hamiltonian',
    'hamiltonian_gradient',
    'input_matrix',
    'input_matrix_ph',
    'input_matrix_rate',
    'interconnection_matrix',
    'lagrange_kkt',
    'mass_matrix',
    'newton_dynamics',
    'output',
    'reduced_dynamics',
    'rk4_step',
    'rolling_forces',
    'rotation',
    'state_derivative',
    'supplied_power',
    'validate_input',
    'validate_state',
    'wheel_matrix',
    'wheel_matrix_inverse',
    'wheel_rates_to_chassis',
    'world_to_chassis',
    'world_to_wheel_rates',
]
