r"""The bond graph of the base (Figs. 2-4 of the paper) as data, its causality and its equations.

Fig. 2 has three parts joined by bonds whose power flows from the wheels to the chassis:

- per wheel i, a 1-junction ``1:w<i>`` (flow :math:`\Omega_{ri}`) carrying the motor torque
  ``Se:tau<i>``, the spin inertia ``I:J<i>`` (:math:`J_r`) and, when :math:`b > 0`, the axle
  friction ``R:b<i>``;
- the multiport modulated transformer ``MTF`` of modulus :math:`G(q)^T`:
  :math:`\Omega_r = G(q)^T \dot q` on the flows and :math:`F = G(q)\, r F_r` on the efforts (4);
- per posture coordinate, a 1-junction ``1:x``, ``1:y``, ``1:phi`` (flow :math:`\dot q_j`)
  carrying the chassis storage ``I:x``, ``I:y`` (:math:`m_b`), ``I:phi`` (:math:`I_b`) and the
  external effort ``Se:Fex``, ``Se:Fey``, ``Se:tau_e``;

plus the posture integrator :math:`q = \int \dot q` whose output modulates the MTF.

:func:`assign_causality` runs a sequential causality assignment (SCAP): fixed-causality
sources first, then each storage in integral causality unless that conflicts, then the
resistors, each step propagated through the junction and transformer constraints. On Fig. 2
it leaves the three wheel inertias in derivative causality, order 6 (Remark 1).

Equations come from walking the causal graph (:func:`derive_equations`): every bond flow is
written as a linear form of the flows of the storages in integral causality, every bond effort
as a linear form of their rates, of residual-sink efforts, of those flows and of the inputs,
each junction and the MTF contributing its own relation. The storages then give

.. math:: \mathrm{diag}(m)\,\dot v = e(\dot v, \lambda, v, u).

- :class:`RegroupedForm` (Fig. 3): the derivative-causality inertias reach the chassis through
  the MTF as :math:`G I_r G^T` (so :math:`M = M_b + G I_r G^T`) and, through the rate of the
  modulus, as the modulated gyrator :math:`C = G I_r \dot G^T`, whose modulus is
  :math:`C_{12} = 3 J_r \dot\varphi / (2 r^2)`; the friction arrives as :math:`b\,G G^T`.
- :class:`ResidualSinkForm` (Fig. 4): a 0-junction with a residual sink ``Sr:vir<i>`` between
  each wheel and the MTF keeps the wheel inertias in integral causality; the residual flow is
  :math:`f_{vir} = G^T \dot q - \Omega_r = A^T \dot\psi`, and the sink efforts that keep its
  rate at zero are the Lagrange multipliers :math:`\lambda = r F_r` (Remark 4).

Source: the paper in ``/work/shared/seed`` (Sec. II-B.1, Sec. III-A/B, Figs. 2-4).

BondGraphTools (PyPI, 0.4.6) was not used: it has scalar two-port TF/GY with constant ratios,
no multiport modulated transformer and no causality assignment.
"""

from __future__ import annotations

import dataclasses
import enum
import types
from collections.abc import Callable, Mapping, Sequence
from typing import Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import OmnibaseError
from .kinematics import input_matrix, input_matrix_rate
from .parameters import BaseParameters
from .validation import as_vector

__all__ = [
    'Bond',
    'BondGraph',
    'CausalGraph',
    'EffortSource',
    'Equations',
    'Junction',
    'JunctionKind',
    'ModulatedTransformer',
    'PostureIntegrator',
    'RegroupedForm',
    'ResidualSink',
    'ResidualSinkForm',
    'ResidualSinkResult',
    'Resistor',
    'Storage',
    'assign_causality',
    'derive_equations',
    'state_storages',
    'figure2_graph',
    'figure4_graph',
]

Matrix = NDArray[np.float64]
ModulusFunction = Callable[[Matrix], Matrix]
ModulusRateFunction = Callable[[Matrix, Matrix], Matrix]

CHASSIS_JUNCTIONS = ('1:x', '1:y', '1:phi')
WHEELS = (1, 2, 3)
INPUT_NAMES = ('Fex', 'Fey', 'tau_e', 'tau1', 'tau2', 'tau3')
"""Input order u = [F_ex, F_ey, tau_e, tau1, tau2, tau3] (the port-Hamiltonian one)."""


# --------------------------------------------------------------------------- elements


@dataclasses.dataclass(frozen=True)
class Storage:
    """I element (kinetic storage): momentum ``p = inertia * flow``, ``pdot = effort``."""

    name: str
    inertia: float


@dataclasses.dataclass(frozen=True)
class Resistor:
    """R element: ``effort = resistance * flow`` (viscous friction)."""

    name: str
    resistance: float


@dataclasses.dataclass(frozen=True)
class EffortSource:
    """Se element: its effort is the input ``u[input_index]``."""

    name: str
    input_index: int


@dataclasses.dataclass(frozen=True)
class ResidualSink:
    """Residual sink (Fig. 4): an effort source whose effort is chosen so that its flow vanishes."""

    name: str


class JunctionKind(enum.IntEnum):
    """0-junction: common effort, flows sum to zero; 1-junction: common flow, efforts sum to zero."""

    ZERO = 0
    ONE = 1


@dataclasses.dataclass(frozen=True)
class Junction:
    """0- or 1-junction."""

    name: str
    kind: JunctionKind


@dataclasses.dataclass(frozen=True)
class ModulatedTransformer:
    r"""Multiport MTF between ``primary`` and ``secondary`` bonds (names, in port order).

    .. math:: f_{sec} = T(q)\, f_{pri}, \qquad e_{pri} = T(q)^T e_{sec}

    Power enters through the secondary bonds and leaves through the primary ones. In Fig. 2
    the primary side is the chassis (flows :math:`\dot q`), the secondary the wheels
    (:math:`\Omega_r`) and :math:`T = G(q)^T`. ``modulus_rate(q, qdot)`` is :math:`\dot T`.
    With ``reversible`` the causal orientation may be inverted (secondary flows imposed,
    primary ones computed through :math:`T^{-1}`); Fig. 2 uses the modulus as drawn.
    """

    name: str
    primary: tuple[str, ...]
    secondary: tuple[str, ...]
    modulus: ModulusFunction
    modulus_rate: ModulusRateFunction
    modulated_by: str
    reversible: bool = False


@dataclasses.dataclass(frozen=True)
class PostureIntegrator:
    """Signal integrator ``q = integral of the flows of `junctions``` (modulates the MTF)."""

    name: str
    junctions: tuple[str, ...]


Element = Union[Storage, Resistor, EffortSource, ResidualSink, Junction, ModulatedTransformer]


@dataclasses.dataclass(frozen=True)
class Bond:
    """Power bond; positive power flows from ``tail`` to ``head``."""

    name: str
    tail: str
    head: str


@dataclasses.dataclass(frozen=True)
class BondGraph:
    """Elements, bonds and the posture integrator of one bond graph (validated on creation).

    One-port elements (storages, resistors, sources, sinks) must have exactly one bond, sources
    pointing to their junction, storages and resistors away from it; the MTF's secondary bonds
    point into it and its primary bonds out of it.
    """

    elements: tuple[Element, ...]
    bonds: tuple[Bond, ...]
    integrator: PostureIntegrator

    def __post_init__(self) -> None:
        names = [element.name for element in self.elements]
        if len(set(names)) != len(names):
            raise OmnibaseError('bond graph: element names must be unique')
        if len({bond.name for bond in self.bonds}) != len(self.bonds):
            raise OmnibaseError('bond graph: bond names must be unique')
        for bond in self.bonds:
            for end in (bond.tail, bond.head):
                if end not in names:
                    raise OmnibaseError(f'bond {bond.name!r}: unknown element {end!r}')
        for element in self.elements:
            touching = self.bonds_of(element.name)
            if isinstance(element, (Storage, Resistor, EffortSource, ResidualSink)):
                if len(touching) != 1:
                    raise OmnibaseError(f'{element.name!r}: a one-port needs exactly one bond')
                outward = isinstance(element, (EffortSource, ResidualSink))
                if (touching[0].tail == element.name) != outward:
                    raise OmnibaseError(f'{element.name!r}: bond {touching[0].name!r} points the wrong way')
            elif isinstance(element, ModulatedTransformer):
                self._check_transformer(element)
        junctions = {e.name for e in self.elements if isinstance(e, Junction)}
        if not set(self.integrator.junctions) <= junctions:
            raise OmnibaseError(f'integrator {self.integrator.name!r}: unknown junctions')

    def _check_transformer(self, mtf: ModulatedTransformer) -> None:
        by_name = {bond.name: bond for bond in self.bonds}
        ports = mtf.primary + mtf.secondary
        if sorted(ports) != sorted(bond.name for bond in self.bonds_of(mtf.name)):
            raise OmnibaseError(f'{mtf.name!r}: its ports must be exactly its bonds')
        if any(by_name[name].tail != mtf.name for name in mtf.primary):
            raise OmnibaseError(f'{mtf.name!r}: primary bonds must point out of it')
        if any(by_name[name].head != mtf.name for name in mtf.secondary):
            raise OmnibaseError(f'{mtf.name!r}: secondary bonds must point into it')
        if mtf.modulated_by != self.integrator.name:
            raise OmnibaseError(f'{mtf.name!r}: modulated by unknown signal {mtf.modulated_by!r}')

    def element(self, name: str) -> Element:
        """The element called ``name``."""
        for element in self.elements:
            if element.name == name:
                return element
        raise KeyError(name)

    def bonds_of(self, name: str) -> tuple[Bond, ...]:
        """The bonds touching element ``name``, in graph order."""
        return tuple(bond for bond in self.bonds if name in (bond.tail, bond.head))


def _other_end(bond: Bond, name: str) -> str:
    return bond.head if bond.tail == name else bond.tail


def _wheel_modulus(params: BaseParameters) -> tuple[ModulusFunction, ModulusRateFunction]:
    def modulus(q: Matrix) -> Matrix:
        return input_matrix(params, q[2]).T

    def modulus_rate(q: Matrix, qdot: Matrix) -> Matrix:
        return input_matrix_rate(params, q[2], qdot[2]).T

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


# --------------------------------------------------------------------------- causality


class _Conflict(Exception):
    """A causal assignment violates a junction or transformer constraint."""


class _Assignment:
    """Which end of each bond imposes its flow (the other imposes its effort)."""

    def __init__(self, graph: BondGraph) -> None:
        self.graph = graph
        self.flow_setter: dict[str, str | None] = {bond.name: None for bond in graph.bonds}

    def copy(self) -> _Assignment:
        other = _Assignment.__new__(_Assignment)
        other.graph = self.graph
        other.flow_setter = dict(self.flow_setter)
        return other

    def set(self, bond: Bond, setter: str) -> bool:
        """Set the flow setter of ``bond``; True if it was unassigned, conflict if it differs."""
        current = self.flow_setter[bond.name]
        if current is None:
            self.flow_setter[bond.name] = setter
            return True
        if current != setter:
            raise _Conflict(bond.name)
        return False

    def propagate(self) -> None:
        """Apply the junction and transformer constraints until nothing changes."""
        changed = True
        while changed:
            changed = False
            for element in self.graph.elements:
                if isinstance(element, Junction):
                    changed |= self._junction(element)
                elif isinstance(element, ModulatedTransformer):
                    changed |= self._transformer(element)

    def _junction(self, junction: Junction) -> bool:
        # A 1-junction has exactly one bond whose flow comes from outside; a 0-junction
        # exactly one bond whose effort comes from outside (so whose flow it sets).
        bonds = self.graph.bonds_of(junction.name)

        def strong_setter(bond: Bond) -> str:
            if junction.kind is JunctionKind.ONE:
                return _other_end(bond, junction.name)
            return junction.name

        def weak_setter(bond: Bond) -> str:
            return junction.name if junction.kind is JunctionKind.ONE else _other_end(bond, junction.name)

        strong = [b for b in bonds if self.flow_setter[b.name] == strong_setter(b)]
        free = [b for b in bonds if self.flow_setter[b.name] is None]
        if len(strong) > 1:
            raise _Conflict(junction.name)
        if strong:
            return any([self.set(b, weak_setter(b)) for b in free])
        if len(free) == 1:
            return self.set(free[0], strong_setter(free[0]))
        if not free:
            raise _Conflict(junction.name)
        return False

    def _transformer(self, mtf: ModulatedTransformer) -> bool:
        by_name = {bond.name: bond for bond in self.graph.bonds}
        forward = {name: _other_end(by_name[name], mtf.name) for name in mtf.primary}
        forward.update({name: mtf.name for name in mtf.secondary})
        assigned = {name: self.flow_setter[name] for name in forward if self.flow_setter[name] is not None}
        if not assigned:
            return False
        is_forward = {setter == forward[name] for name, setter in assigned.items()}
        if len(is_forward) > 1 or (is_forward == {False} and not mtf.reversible):
            raise _Conflict(mtf.name)
        if is_forward == {True}:
            wanted = forward
        else:
            wanted = {name: _other_end(by_name[name], setter) for name, setter in forward.items()}
        return any([self.set(by_name[name], setter) for name, setter in wanted.items()])

    def try_set(self, bond: Bond, setter: str) -> _Assignment | None:
        """A propagated copy with ``bond``'s flow set by ``setter``, or None on conflict."""
        trial = self.copy()
        try:
            trial.set(bond, setter)
            trial.propagate()
        except _Conflict:
            return None
        return trial


@dataclasses.dataclass(frozen=True)
class CausalGraph:
    """A bond graph with a complete causal assignment.

    Attributes
    ----------
    graph : BondGraph
    flow_setter : Mapping[str, str]
        Bond name -> the element imposing its flow (the other end imposes its effort).
    integral : tuple[str, ...]
        Storages in integral causality (their momenta are states).
    derivative : tuple[str, ...]
        Storages in derivative causality (no state of their own).
    transformer_forward : bool
        True when the MTF applies its modulus as drawn (primary flows in).
    order : int
        Number of integral-causality storages plus the dimension of the posture integrator.
    """

    graph: BondGraph
    flow_setter: Mapping[str, str]
    integral: tuple[str, ...]
    derivative: tuple[str, ...]
    transformer_forward: bool
    order: int

    @property
    def constraints(self) -> int:
        """Number of residual sinks: algebraic constraints f_vir = 0 on the states (3 in Fig. 4)."""
        return sum(isinstance(e, ResidualSink) for e in self.graph.elements)


def _storages(graph: BondGraph, order: Sequence[str] | None) -> list[Storage]:
    storages = [e for e in graph.elements if isinstance(e, Storage)]
    if order is None:
        return storages
    by_name = {s.name: s for s in storages}
    if sorted(order) != sorted(by_name):
        raise OmnibaseError(f'storage_order must list each storage once: {sorted(by_name)}')
    return [by_name[name] for name in order]


def assign_causality(graph: BondGraph, storage_order: Sequence[str] | None = None) -> CausalGraph:
    """Sequential causality assignment (SCAP).

    1. Each source (Se, residual sink) imposes its effort; propagate.
    2. Each storage still free, in ``storage_order`` (default: graph order), takes integral
       causality (imposes its flow) if that propagates without conflict, else derivative
       causality; propagate.
    3. Each resistor still free takes resistance causality (flow in, effort out) if possible.
    4. Any bond still free (between junctions) takes the first consistent choice.

    Raises
    ------
    OmnibaseError
        If some step has no consistent choice.
    """
    assignment = _Assignment(graph)
    try:
        for element in graph.elements:
            if isinstance(element, (EffortSource, ResidualSink)):
                (bond,) = graph.bonds_of(element.name)
                assignment.set(bond, _other_end(bond, element.name))
        assignment.propagate()
    except _Conflict as exc:
        raise OmnibaseError(f'causality: sources conflict at {exc}') from None

    def settle(bond: Bond, preferred: str, fallback: str, what: str) -> None:
        nonlocal assignment
        if assignment.flow_setter[bond.name] is not None:
            return
        for setter in (preferred, fallback):
            trial = assignment.try_set(bond, setter)
            if trial is not None:
                assignment = trial
                return
        raise OmnibaseError(f'causality: no consistent choice for {what}')

    for storage in _storages(graph, storage_order):
        (bond,) = graph.bonds_of(storage.name)
        settle(bond, storage.name, _other_end(bond, storage.name), storage.name)
    for element in graph.elements:
        if isinstance(element, Resistor):
            (bond,) = graph.bonds_of(element.name)
            settle(bond, _other_end(bond, element.name), element.name, element.name)
    for bond in graph.bonds:
        settle(bond, bond.tail, bond.head, bond.name)

    flow_setter = {name: setter for name, setter in assignment.flow_setter.items() if setter is not None}
    storages = [e for e in graph.elements if isinstance(e, Storage)]
    integral = tuple(s.name for s in storages if flow_setter[graph.bonds_of(s.name)[0].name] == s.name)
    derivative = tuple(s.name for s in storages if s.name not in integral)
    mtf = next(e for e in graph.elements if isinstance(e, ModulatedTransformer))
    forward = flow_setter[mtf.secondary[0]] == mtf.name
    return CausalGraph(
        graph=graph,
        flow_setter=types.MappingProxyType(flow_setter),
        integral=integral,
        derivative=derivative,
        transformer_forward=forward,
        order=len(integral) + len(graph.integrator.junctions),
    )


# --------------------------------------------------------------------------- equations


@dataclasses.dataclass(frozen=True)
class Equations:
    r"""The linear equations read off a causal graph at one state.

    With :math:`v` the flows of the integral-causality storages (``states``, in order),
    :math:`\lambda` the residual-sink efforts (``sinks``) and :math:`u` the inputs,

    .. math::

        W \begin{bmatrix}\dot v\\ \lambda\end{bmatrix} = (G_y + R_s)\, v + B\, u,
        \qquad \Phi\, v = f_{vir}, \qquad
        \Phi \dot v + \dot\Phi v = \dot f_{vir}.

    ``acceleration`` is W; ``gyroscopic`` the terms from rates of the modulus (:math:`-C`);
    ``resistive`` the friction (:math:`-R`); ``input`` is B; ``constraint`` is :math:`\Phi`
    and ``constraint_rate`` is :math:`\dot\Phi`.
    """

    states: tuple[str, ...]
    sinks: tuple[str, ...]
    acceleration: Matrix
    gyroscopic: Matrix
    resistive: Matrix
    input: Matrix
    constraint: Matrix
    constraint_rate: Matrix


class _Forms:
    """Bookkeeping of the linear forms of bond flows and efforts during the walk.

    A flow form is ``[T, Tdot]`` (rows over v): ``f = T v``, ``fdot = T vdot + Tdot v``.
    An effort form is ``[acc (over [vdot, lambda]), gyro (over v), resist (over v), input (over u)]``.
    """

    def __init__(self, n_states: int, n_sinks: int, n_inputs: int) -> None:
        self.n_v = n_states
        self.n_w = n_states + n_sinks
        self.n_u = n_inputs
        self.flow: dict[str, Matrix] = {}
        self.effort: dict[str, Matrix] = {}

    def zero_effort(self) -> Matrix:
        return np.zeros(self.n_w + 2 * self.n_v + self.n_u)

    def state_flow(self, index: int) -> Matrix:
        form = np.zeros(2 * self.n_v)
        form[index] = 1.0
        return form

    def acceleration_effort(self, column: int) -> Matrix:
        form = self.zero_effort()
        form[column] = 1.0
        return form

    def input_effort(self, index: int) -> Matrix:
        form = self.zero_effort()
        form[self.n_w + 2 * self.n_v + index] = 1.0
        return form

    def inertial_effort(self, inertia: float, flow: Matrix) -> Matrix:
        """Effort of a storage in derivative causality: ``inertia * d(flow)/dt``."""
        form = self.zero_effort()
        form[: self.n_v] = inertia * flow[: self.n_v]
        form[self.n_w : self.n_w + self.n_v] = inertia * flow[self.n_v :]
        return form

    def resistive_effort(self, resistance: float, flow: Matrix) -> Matrix:
        form = self.zero_effort()
        form[self.n_w + self.n_v : self.n_w + 2 * self.n_v] = resistance * flow[: self.n_v]
        return form

    def split_effort(self, form: Matrix) -> tuple[Matrix, Matrix, Matrix, Matrix]:
        w, v = self.n_w, self.n_v
        return form[:w], form[w : w + v], form[w + v : w + 2 * v], form[w + 2 * v :]


def _junction_step(junction: Junction, causal: CausalGraph, forms: _Forms) -> bool:
    """Flow and effort relations of one junction; True if a form was added."""
    bonds = causal.graph.bonds_of(junction.name)
    sign = {b.name: (1.0 if b.head == junction.name else -1.0) for b in bonds}
    setter = causal.flow_setter
    if junction.kind is JunctionKind.ONE:
        # common flow from the strong bond; the strong bond's effort balances the others
        strong = next(b for b in bonds if setter[b.name] != junction.name)
        common, summed = forms.flow, forms.effort
    else:
        # common effort from the strong bond; the strong bond's flow balances the others
        strong = next(b for b in bonds if setter[b.name] == junction.name)
        common, summed = forms.effort, forms.flow
    others = [b for b in bonds if b is not strong]
    added = False
    if strong.name in common:
        for bond in others:
            if bond.name not in common:
                common[bond.name] = common[strong.name]
                added = True
    if strong.name not in summed and all(b.name in summed for b in others):
        total = sum(sign[b.name] * summed[b.name] for b in others)
        summed[strong.name] = -sign[strong.name] * total
        added = True
    return added


def _stack(forms: Mapping[str, Matrix], names: Sequence[str]) -> Matrix | None:
    if all(name in forms for name in names):
        return np.array([forms[name] for name in names])
    return None


def _transformer_step(mtf: ModulatedTransformer, causal: CausalGraph, forms: _Forms, q: Matrix, qdot: Matrix) -> bool:
    """Flow and effort relations of the MTF (either orientation); True if forms were added."""
    modulus = np.asarray(mtf.modulus(q), dtype=float)
    rate = np.asarray(mtf.modulus_rate(q, qdot), dtype=float)
    n_v = forms.n_v
    added = False
    if causal.transformer_forward:
        flows_in, flows_out, efforts_in, efforts_out = mtf.primary, mtf.secondary, mtf.secondary, mtf.primary
        flow_map, flow_map_rate, effort_map = modulus, rate, modulus.T
    else:
        inverse = np.linalg.inv(modulus)
        flows_in, flows_out, efforts_in, efforts_out = mtf.secondary, mtf.primary, mtf.primary, mtf.secondary
        flow_map, flow_map_rate, effort_map = inverse, -inverse @ rate @ inverse, inverse.T
    known = _stack(forms.flow, flows_in)
    if known is not None and flows_out[0] not in forms.flow:
        value = flow_map @ known[:, :n_v]
        value_rate = flow_map_rate @ known[:, :n_v] + flow_map @ known[:, n_v:]
        for index, name in enumerate(flows_out):
            forms.flow[name] = np.concatenate([value[index], value_rate[index]])
        added = True
    known = _stack(forms.effort, efforts_in)
    if known is not None and efforts_out[0] not in forms.effort:
        mapped = effort_map @ known
        for index, name in enumerate(efforts_out):
            forms.effort[name] = mapped[index]
        added = True
    return added


def _one_port_step(element: Element, causal: CausalGraph, forms: _Forms, state_index: Mapping[str, int]) -> bool:
    (bond,) = causal.graph.bonds_of(element.name)
    if isinstance(element, EffortSource):
        if bond.name not in forms.effort:
            forms.effort[bond.name] = forms.input_effort(element.input_index)
            return True
    elif isinstance(element, ResidualSink):
        if bond.name not in forms.effort:
            forms.effort[bond.name] = forms.acceleration_effort(forms.n_v + state_index[element.name])
            return True
    elif isinstance(element, Storage) and element.name in state_index:
        if bond.name not in forms.flow:
            forms.flow[bond.name] = forms.state_flow(state_index[element.name])
            return True
    elif isinstance(element, Storage):
        if bond.name in forms.flow and bond.name not in forms.effort:
            forms.effort[bond.name] = forms.inertial_effort(element.inertia, forms.flow[bond.name])
            return True
    elif isinstance(element, Resistor):
        if causal.flow_setter[bond.name] == element.name:
            raise OmnibaseError(f'{element.name!r}: conductance causality is not supported')
        if bond.name in forms.flow and bond.name not in forms.effort:
            forms.effort[bond.name] = forms.resistive_effort(element.resistance, forms.flow[bond.name])
            return True
    return False


def state_storages(causal: CausalGraph) -> tuple[str, ...]:
    """Integral-causality storages ordered: those on the integrator's junctions first (in its
    order), then the others in graph order. Their flows form the vector v."""
    graph = causal.graph
    on_junction = {_other_end(graph.bonds_of(name)[0], name): name for name in causal.integral}
    first = [on_junction[j] for j in graph.integrator.junctions if j in on_junction]
    return (*first, *(name for name in causal.integral if name not in first))


def derive_equations(causal: CausalGraph, q: ArrayLike, qdot: ArrayLike) -> Equations:
    r"""Walk the causal graph and collect its equations at posture ``q`` and rate ``qdot``.

    Flows propagate from the integral-causality storages, through the 1-junctions (common
    flow), the MTF (:math:`f_{sec} = T f_{pri}`, or its inverse) and the 0-junctions (flow
    balance); efforts from the sources, residual sinks, resistors and derivative-causality
    storages, through the 0-junctions (common effort), the MTF (:math:`e_{pri} = T^T e_{sec}`)
    and the 1-junctions (effort balance), into the integral-causality storages.

    Parameters
    ----------
    causal : CausalGraph
    q, qdot : array_like, shape (3,)
        Posture (m, m, rad) and its rate (m/s, m/s, rad/s): the integrator output that
        modulates the MTF, and the rate of that modulation.
    """
    q = as_vector(q, 'q', 3)
    qdot = as_vector(qdot, 'qdot', 3)
    graph = causal.graph
    states = state_storages(causal)
    sinks = tuple(e.name for e in graph.elements if isinstance(e, ResidualSink))
    n_inputs = 1 + max(e.input_index for e in graph.elements if isinstance(e, EffortSource))
    forms = _Forms(len(states), len(sinks), n_inputs)
    index = {name: i for i, name in enumerate(states)}
    index.update({name: i for i, name in enumerate(sinks)})
    progress = True
    while progress:
        progress = False
        for element in graph.elements:
            if isinstance(element, Junction):
                progress |= _junction_step(element, causal, forms)
            elif isinstance(element, ModulatedTransformer):
                progress |= _transformer_step(element, causal, forms, q, qdot)
            else:
                progress |= _one_port_step(element, causal, forms, index)
    missing = sorted(b.name for b in graph.bonds if b.name not in forms.flow or b.name not in forms.effort)
    if missing:
        raise OmnibaseError(f'equations: the walk did not reach bonds {missing} (algebraic loop?)')

    n_v = forms.n_v
    acceleration = np.zeros((n_v, forms.n_w))
    gyroscopic, resistive = np.zeros((n_v, n_v)), np.zeros((n_v, n_v))
    inputs = np.zeros((n_v, n_inputs))
    for row, name in enumerate(states):
        storage = graph.element(name)
        assert isinstance(storage, Storage)
        acc, gyro, resist, inp = forms.split_effort(forms.effort[graph.bonds_of(name)[0].name])
        acceleration[row] = -acc
        acceleration[row, row] += storage.inertia  # d/dt (inertia * flow) = effort
        gyroscopic[row], resistive[row], inputs[row] = gyro, resist, inp
    flows = np.array([forms.flow[graph.bonds_of(name)[0].name] for name in sinks]).reshape(len(sinks), 2 * n_v)
    return Equations(
        states=states,
        sinks=sinks,
        acceleration=acceleration,
        gyroscopic=gyroscopic,
        resistive=resistive,
        input=inputs,
        constraint=flows[:, :n_v],
        constraint_rate=flows[:, n_v:],
    )


def _inputs(tau: ArrayLike, h_e: ArrayLike | None) -> Matrix:
    tau = as_vector(tau, 'tau', 3)
    h_e = np.zeros(3) if h_e is None else as_vector(h_e, 'h_e', 3)
    return np.concatenate([h_e, tau])


class RegroupedForm:
    r"""Fig. 3: the equations of Fig. 2 with the derivative-causality wheel inertias regrouped.

    .. math:: M \ddot q = -C(q, \dot q)\,\dot q - R\,\dot q + G(q)\,\tau + h_e

    with :math:`M = M_b + G I_r G^T`, :math:`C = G I_r \dot G^T` (the modulated gyrator) and
    :math:`R = b\,G G^T`, all read off the causal graph by :func:`derive_equations`.
    """

    def __init__(self, params: BaseParameters) -> None:
        self.params = params
        self.causal = assign_causality(figure2_graph(params))
        chassis = {_other_end(self.causal.graph.bonds_of(name)[0], name) for name in self.causal.integral}
        if chassis != set(CHASSIS_JUNCTIONS):
            raise OmnibaseError('regrouped form: the chassis storages must be the integral-causality ones')

    def equations(self, q: ArrayLike, qdot: ArrayLike) -> Equations:
        """The equations of the causal graph at (q, qdot); v = qdot."""
        return derive_equations(self.causal, q, qdot)

    def inertia(self, q: ArrayLike) -> Matrix:
        """M (3x3): chassis inertias plus the wheel inertias seen through the MTF."""
        return self.equations(q, np.zeros(3)).acceleration

    def gyrator(self, q: ArrayLike, qdot: ArrayLike) -> Matrix:
        """C(q, qdot) (3x3, skew): what the rate of the modulus makes of the wheel inertias."""
        return -self.equations(q, qdot).gyroscopic

    def gyrator_modulus(self, q: ArrayLike, qdot: ArrayLike) -> float:
        r"""Modulus of the MGY between ``1:x`` and ``1:y``: :math:`C_{12} = 3 J_r \dot\varphi / (2 r^2)`."""
        return float(self.gyrator(q, qdot)[0, 1])

    def resistance(self, q: ArrayLike) -> Matrix:
        """R = b G G^T (3x3): the wheel friction seen by the chassis."""
        return -self.equations(q, np.zeros(3)).resistive

    def acceleration(self, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, h_e: ArrayLike | None = None) -> Matrix:
        """qddot (3,) for posture q, rate qdot (fixed frame), wheel torques tau (N m), wrench h_e."""
        u = _inputs(tau, h_e)
        eq = self.equations(q, qdot)
        qdot = np.asarray(qdot, dtype=float)
        rhs = (eq.gyroscopic + eq.resistive) @ qdot + eq.input @ u
        return np.linalg.solve(eq.acceleration, rhs)


@dataclasses.dataclass(frozen=True)
class ResidualSinkResult:
    """Result of :meth:`ResidualSinkForm.solve`.

    Attributes
    ----------
    qddot : ndarray, shape (3,)
        Posture acceleration (m/s^2, m/s^2, rad/s^2).
    wheel_accelerations : ndarray, shape (3,)
        Omegadot_r (rad/s^2).
    multipliers : ndarray, shape (3,)
        Residual-sink efforts, the Lagrange multipliers lambda = r F_r (N m).
    residual_flows : ndarray, shape (3,)
        f_vir = G^T qdot - Omega_r at the given state (rad/s); zero for a rolling state.
    """

    qddot: Matrix
    wheel_accelerations: Matrix
    multipliers: Matrix
    residual_flows: Matrix


class ResidualSinkForm:
    r"""Fig. 4: all storages in integral causality, residual sinks at the 0-junctions.

    The storages give :math:`B\dot\psi\,` = inputs + sink efforts; the sink efforts
    :math:`\lambda` are those that keep the residual flows at zero,
    :math:`\dot f_{vir} = \Phi\ddot\psi + \dot\Phi\dot\psi = 0`, solved together:

    .. math::

        \begin{bmatrix} W_{\dot v} & W_\lambda \\ \Phi & 0 \end{bmatrix}
        \begin{bmatrix} \dot v \\ \lambda \end{bmatrix}
        = \begin{bmatrix} (G_y + R_s) v + B u \\ -\dot\Phi v \end{bmatrix}
    """

    def __init__(self, params: BaseParameters) -> None:
        self.params = params
        self.causal = assign_causality(figure4_graph(params))
        if self.causal.derivative:
            raise OmnibaseError(f'residual-sink form: storages in derivative causality {self.causal.derivative}')

    def solve(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        tau: ArrayLike,
        h_e: ArrayLike | None = None,
        wheel_rates: ArrayLike | None = None,
    ) -> ResidualSinkResult:
        """Accelerations and multipliers; ``wheel_rates`` defaults to the rolling G^T qdot."""
        u = _inputs(tau, h_e)
        eq = derive_equations(self.causal, q, qdot)
        qdot = np.asarray(qdot, dtype=float)
        if wheel_rates is None:
            wheel_rates = input_matrix(self.params, float(np.asarray(q)[2])).T @ qdot
        v = np.concatenate([qdot, as_vector(wheel_rates, 'wheel_rates', 3)])
        n_v, n_s = len(eq.states), len(eq.sinks)
        kkt = np.zeros((n_v + n_s, n_v + n_s))
        kkt[:n_v] = eq.acceleration
        kkt[n_v:, :n_v] = eq.constraint
        rhs = np.concatenate([(eq.gyroscopic + eq.resistive) @ v + eq.input @ u, -eq.constraint_rate @ v])
        solution = np.linalg.solve(kkt, rhs)
        return ResidualSinkResult(
            qddot=solution[:3],
            wheel_accelerations=solution[3:n_v],
            multipliers=solution[n_v:],
            residual_flows=eq.constraint @ v,
        )
