r"""Equations of a causal bond graph, read off by walking its bonds (Sec. III-A/B of the paper).

The walk is described in the package docstring (:mod:`omnibase_model.bond_graph`); the result
is :class:`Equations`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import OmnibaseError
from ..validation import as_vector
from .causality import CausalGraph
from .elements import EffortSource, Element, Junction, JunctionKind, Matrix, ModulatedTransformer, ResidualSink, Resistor, Storage

__all__ = ['Equations', 'derive_equations', 'state_storages']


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
    on_junction = {graph.bonds_of(name)[0].other_end(name): name for name in causal.integral}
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
