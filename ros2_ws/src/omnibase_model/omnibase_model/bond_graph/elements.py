r"""Elements and bonds of a bond graph, as frozen data (the vocabulary of Figs. 2-4)."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable
from typing import Union

import numpy as np
from numpy.typing import NDArray

from ..exceptions import OmnibaseError

__all__ = [
    'Bond',
    'BondGraph',
    'EffortSource',
    'Element',
    'Junction',
    'JunctionKind',
    'ModulatedTransformer',
    'PostureIntegrator',
    'ResidualSink',
    'Resistor',
    'Storage',
]

Matrix = NDArray[np.float64]
ModulusFunction = Callable[[Matrix], Matrix]
ModulusRateFunction = Callable[[Matrix, Matrix], Matrix]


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

    def other_end(self, name: str) -> str:
        """The element at the end of this bond that is not ``name``."""
        return self.head if self.tail == name else self.tail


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
