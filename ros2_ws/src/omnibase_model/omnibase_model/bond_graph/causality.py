r"""Sequential causality assignment (SCAP) on a bond graph; on Fig. 2 it gives order 6 (Remark 1)."""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping, Sequence

from ..exceptions import OmnibaseError
from .elements import (
    Bond,
    BondGraph,
    EffortSource,
    Junction,
    JunctionKind,
    ModulatedTransformer,
    ResidualSink,
    Resistor,
    Storage,
)

__all__ = ['CausalGraph', 'assign_causality']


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
                return bond.other_end(junction.name)
            return junction.name

        def weak_setter(bond: Bond) -> str:
            return junction.name if junction.kind is JunctionKind.ONE else bond.other_end(junction.name)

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
        forward = {name: by_name[name].other_end(mtf.name) for name in mtf.primary}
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
            wanted = {name: by_name[name].other_end(setter) for name, setter in forward.items()}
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
                assignment.set(bond, bond.other_end(element.name))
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
        settle(bond, storage.name, bond.other_end(storage.name), storage.name)
    for element in graph.elements:
        if isinstance(element, Resistor):
            (bond,) = graph.bonds_of(element.name)
            settle(bond, bond.other_end(element.name), element.name, element.name)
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
