r"""The bond graphs of Fig. 2 (wheels, MTF, chassis) and Fig. 4 (with residual sinks) as data."""

from __future__ import annotations

from ..kinematics import input_matrix, input_matrix_rate
from ..base_parameters import BaseParameters
from .elements import (
    Bond,
    BondGraph,
    EffortSource,
    Element,
    Junction,
    JunctionKind,
    Matrix,
    ModulatedTransformer,
    ModulusFunction,
    ModulusRateFunction,
    PostureIntegrator,
    ResidualSink,
    Resistor,
    Storage,
)

__all__ = ['figure2_graph', 'figure4_graph']

CHASSIS_JUNCTIONS = ('1:x', '1:y', '1:phi')
"""The 1-junctions of the posture rates xdot, ydot, phidot (their order is that of q)."""
WHEELS = (1, 2, 3)
INPUT_NAMES = ('Fex', 'Fey', 'tau_e', 'tau1', 'tau2', 'tau3')
"""Input order u = [F_ex, F_ey, tau_e, tau1, tau2, tau3] (the port-Hamiltonian one, (11))."""


def _wheel_modulus(params: BaseParameters) -> tuple[ModulusFunction, ModulusRateFunction]:
    def modulus(q: Matrix) -> Matrix:
        return input_matrix(params, q[2]).T  # Omega_r = G(q)^T qdot (4)

    def modulus_rate(q: Matrix, qdot: Matrix) -> Matrix:
        return input_matrix_rate(params, q[2], qdot[2]).T  # Gdot^T of (6)

    return modulus, modulus_rate


def _chassis_part(params: BaseParameters) -> tuple[list[Element], list[Bond]]:
    elements: list[Element] = []
    bonds: list[Bond] = []
    inertias = (params.base_mass, params.base_mass, params.base_inertia)
    for axis, junction, inertia, source, index in zip(
        ('x', 'y', 'phi'), CHASSIS_JUNCTIONS, inertias, INPUT_NAMES[:3], range(3)
    ):
        elements += [
            Junction(junction, JunctionKind.ONE),
            Storage(f'I:{axis}', inertia),
            EffortSource(f'Se:{source}', index),
        ]
        bonds += [
            Bond(f'{junction}->I', junction, f'I:{axis}'),
            Bond(f'Se->{junction}', f'Se:{source}', junction),
            Bond(f'MTF->{junction}', 'MTF', junction),
        ]
    return elements, bonds


def _wheel_part(params: BaseParameters, wheel: int) -> tuple[list[Element], list[Bond]]:
    junction = f'1:w{wheel}'
    elements: list[Element] = [
        Junction(junction, JunctionKind.ONE),
        Storage(f'I:J{wheel}', params.wheel_inertia),
        EffortSource(f'Se:tau{wheel}', 2 + wheel),
    ]
    bonds = [Bond(f'Se->{junction}', f'Se:tau{wheel}', junction), Bond(f'{junction}->I', junction, f'I:J{wheel}')]
    if params.wheel_friction > 0.0:
        elements.append(Resistor(f'R:b{wheel}', params.wheel_friction))
        bonds.append(Bond(f'{junction}->R', junction, f'R:b{wheel}'))
    return elements, bonds


def _assemble(
    params: BaseParameters,
    wheel_elements: list[Element],
    wheel_bonds: list[Bond],
    secondary: tuple[str, ...],
    reversible: bool,
) -> BondGraph:
    chassis_elements, chassis_bonds = _chassis_part(params)
    modulus, modulus_rate = _wheel_modulus(params)
    mtf = ModulatedTransformer(
        'MTF',
        primary=tuple(f'MTF->{junction}' for junction in CHASSIS_JUNCTIONS),
        secondary=secondary,
        modulus=modulus,
        modulus_rate=modulus_rate,
        modulated_by='q',
        reversible=reversible,
    )
    return BondGraph(
        elements=(*wheel_elements, mtf, *chassis_elements),
        bonds=(*wheel_bonds, *chassis_bonds),
        integrator=PostureIntegrator('q', CHASSIS_JUNCTIONS),
    )


def figure2_graph(params: BaseParameters, *, reversible_transformer: bool = False) -> BondGraph:
    """The bond graph of Fig. 2 (wheels listed first, then the MTF, then the chassis).

    ``reversible_transformer`` lets the causality assignment invert the MTF (see
    :class:`ModulatedTransformer`); the paper's Fig. 2 does not.
    """
    elements: list[Element] = []
    bonds: list[Bond] = []
    for wheel in WHEELS:
        wheel_elements, wheel_bonds = _wheel_part(params, wheel)
        elements += wheel_elements
        bonds += [*wheel_bonds, Bond(f'1:w{wheel}->MTF', f'1:w{wheel}', 'MTF')]
    secondary = tuple(f'1:w{wheel}->MTF' for wheel in WHEELS)
    return _assemble(params, elements, bonds, secondary, reversible_transformer)


def figure4_graph(params: BaseParameters) -> BondGraph:
    r"""The bond graph of Fig. 4: Fig. 2 with a 0-junction and a residual sink per wheel.

    Between ``1:w<i>`` and the MTF sits ``0:vir<i>``, fed by ``Sr:vir<i>``; its flow balance
    is :math:`f_{vir} = G^T \dot q - \Omega_r`. All six storages end in integral causality:
    order 9 with 3 constraints (:attr:`CausalGraph.constraints`), so still 6 free states.
    """
    elements: list[Element] = []
    bonds: list[Bond] = []
    for wheel in WHEELS:
        wheel_elements, wheel_bonds = _wheel_part(params, wheel)
        zero, sink = f'0:vir{wheel}', f'Sr:vir{wheel}'
        elements += [*wheel_elements, Junction(zero, JunctionKind.ZERO), ResidualSink(sink)]
        bonds += [
            *wheel_bonds,
            Bond(f'1:w{wheel}->{zero}', f'1:w{wheel}', zero),
            Bond(f'{sink}->{zero}', sink, zero),
            Bond(f'{zero}->MTF', zero, 'MTF'),
        ]
    secondary = tuple(f'0:vir{wheel}->MTF' for wheel in WHEELS)
    return _assemble(params, elements, bonds, secondary, reversible=False)
