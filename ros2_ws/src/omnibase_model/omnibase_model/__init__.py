r"""ROS-free model of a holonomic base on three omni wheels (plain Python and numpy).

Equation numbers are those of the paper *Concurrent Application of Energy-Based Modeling
Methodologies to Dynamics Analysis and Control: The Case of a Robotic Omnidirectional Base*,
summarised with its erratum in the repository's ``docs/model.md`` (M is computed from its
definition). Which file holds what:

``kinematics.py``
    Differential kinematics (1)-(3): the wheel layout (angle of wheel 1, axis signs; the paper's by
    default), R(q), E, G(q) = R^T E^T, Gdot; inverse kinematics from a chassis-frame twist (E eta)
    and a fixed-frame velocity (G^T qdot), forward kinematics (E^-1).
``newton.py``
    Formulation 1, Newton force balance (4)-(8): M from its definition, C, qddot and the
    traction forces F_r.
``lagrange.py``
    Formulation 2, Euler-Lagrange with multipliers (9)-(12) as one KKT solve giving psiddot and
    lambda, and the reduced model (13)-(15).
``port_hamiltonian.py``
    Formulation 3, port-Hamiltonian model (16)-(21): H, grad H, J(x), g(x), y, friction as a
    dissipation matrix, passivity terms of Sec. III-D and the rolling forces lambda = r F_r.
``bond_graph/``
    Formulation 4, the bond graph of Fig. 2 as data with its causality assignment, and its
    regrouped (Fig. 3) and residual-sink (Fig. 4) forms.
``observables.py``
    The published quantities of one state (eta, Omega_r, H, port powers, lambda, F_r, F) in
    scalar closed form: the simulator's fast path of the port-Hamiltonian functions.
``trigonometry.py``
    Sine and cosine from IEEE basic operations (the same bits on every machine), and the heading
    (cos, sin) of a yaw or of a quaternion without an arctangent.
``derived_constants.py``
    The constants derived from the parameters (diagonal of M, k, the rows of E and E^-1, ...)
    as floats, read by the integrators, the observables and the controller.
``integrators.py``
    The passive implicit midpoint integrator (one base; N bases with numpy), solved without
    iteration so that H_{k+1} - H_k = dt u^T y_m, and an RK4 reference.
``pid.py``
    The control law of Sec. IV: the stateful sampled wheel-velocity PID, its references, the
    Lyapunov function V and the continuous closed loop.
``base_parameters.py``, ``validation.py``, ``exceptions.py``
    The frozen, validated physical parameters; boundary checks of arrays; the error classes
    (:class:`OmnibaseError` is a ValueError).
"""

from .bond_graph import (
    Bond,
    BondGraph,
    CausalGraph,
    EffortSource,
    Element,
    Equations,
    Junction,
    JunctionKind,
    ModulatedTransformer,
    PostureIntegrator,
    RegroupedForm,
    ResidualSink,
    ResidualSinkForm,
    ResidualSinkResult,
    Resistor,
    Storage,
    assign_causality,
    derive_equations,
    figure2_graph,
    figure4_graph,
    state_storages,
)
from .derived_constants import DerivedConstants
from .exceptions import InputError, OmnibaseError, ParameterError, StepRefusedError
from .integrators import BatchMidpointIntegrator, MidpointIntegrator, StepResult, rk4_step
from .observables import Observation, StateReadout
from .kinematics import (
    WheelMount,
    chassis_to_wheel_rates,
    chassis_to_world,
    input_matrix,
    input_matrix_rate,
    inverse_wheel_rows,
    rotation,
    rotation_derivative,
    wheel_matrix,
    wheel_matrix_inverse,
    wheel_mounts,
    wheel_rates_to_chassis,
    wheel_rows,
    world_to_chassis,
    world_to_wheel_rates,
)
from .lagrange import (
    LagrangeResult,
    ReducedDynamics,
    augmented_inertia,
    constraint_matrix,
    lagrange_kkt,
    null_space_basis,
    reduced_dynamics,
)
from .newton import NewtonResult, coriolis_matrix, friction_matrix, mass_matrix, momentum_from_twist, newton_dynamics
from .base_parameters import PAPER_FIRST_WHEEL_ANGLE, BaseParameters
from .pid import (
    MAX_GAINS,
    PidGains,
    PidOutput,
    PidState,
    ScalarWheelVelocityPid,
    WheelVelocityPid,
    closed_loop_derivative,
    lyapunov,
    lyapunov_rate,
    reference_from_chassis,
    reference_from_world,
)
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
from .trigonometry import SIN_COS_WORK_ROWS, Heading, heading, heading_from_quaternion, sin_cos, sin_cos_into
from .validation import STATE_BOUND, as_array, as_vector, validate_input, validate_state, within_bound

__all__ = [
    'BaseParameters',
    'BatchMidpointIntegrator',
    'Bond',
    'BondGraph',
    'CausalGraph',
    'DerivedConstants',
    'EffortSource',
    'Element',
    'Equations',
    'Heading',
    'InputError',
    'Junction',
    'JunctionKind',
    'LagrangeResult',
    'MAX_GAINS',
    'MidpointIntegrator',
    'ModulatedTransformer',
    'NewtonResult',
    'Observation',
    'OmnibaseError',
    'PAPER_FIRST_WHEEL_ANGLE',
    'ParameterError',
    'PidGains',
    'PidOutput',
    'PidState',
    'PostureIntegrator',
    'ReducedDynamics',
    'RegroupedForm',
    'ResidualSink',
    'ResidualSinkForm',
    'ResidualSinkResult',
    'Resistor',
    'RollingForces',
    'SIN_COS_WORK_ROWS',
    'STATE_BOUND',
    'ScalarWheelVelocityPid',
    'StateReadout',
    'StepRefusedError',
    'StepResult',
    'Storage',
    'WheelMount',
    'WheelVelocityPid',
    'as_array',
    'as_vector',
    'assign_causality',
    'augmented_inertia',
    'chassis_to_wheel_rates',
    'chassis_to_world',
    'closed_loop_derivative',
    'constraint_matrix',
    'coriolis_matrix',
    'derive_equations',
    'dissipated_power',
    'dissipation_matrix',
    'figure2_graph',
    'figure4_graph',
    'friction_matrix',
    'hamiltonian',
    'hamiltonian_gradient',
    'heading',
    'heading_from_quaternion',
    'input_matrix',
    'input_matrix_ph',
    'input_matrix_rate',
    'interconnection_matrix',
    'inverse_wheel_rows',
    'lagrange_kkt',
    'lyapunov',
    'lyapunov_rate',
    'mass_matrix',
    'momentum_from_twist',
    'newton_dynamics',
    'null_space_basis',
    'output',
    'reduced_dynamics',
    'reference_from_chassis',
    'reference_from_world',
    'rk4_step',
    'rolling_forces',
    'rotation',
    'rotation_derivative',
    'sin_cos',
    'sin_cos_into',
    'state_derivative',
    'state_storages',
    'supplied_power',
    'validate_input',
    'validate_state',
    'wheel_matrix',
    'wheel_matrix_inverse',
    'wheel_mounts',
    'wheel_rates_to_chassis',
    'wheel_rows',
    'within_bound',
    'world_to_chassis',
    'world_to_wheel_rates',
]
