r"""The bond graph of the base (Figs. 2-4 of the paper) as data, its causality and its equations.

Files: :mod:`.elements` (elements, bonds, :class:`BondGraph`), :mod:`.figure_graphs` (the graphs of
Figs. 2 and 4), :mod:`.causality` (SCAP, :class:`CausalGraph`), :mod:`.equations` (the walk,
:class:`Equations`), :mod:`.forms` (:class:`RegroupedForm`, Fig. 3, and :class:`ResidualSinkForm`,
Fig. 4).

Fig. 2 has three parts joined by bonds whose power flows from the wheels to the chassis:

- per wheel i, a 1-junction ``1:w<i>`` (flow :math:`\Omega_{ri}`) carrying the motor torque
  ``Se:tau<i>``, the spin inertia ``I:J<i>`` (:math:`J_r`) and, when :math:`b > 0`, the axle
  friction ``R:b<i>``;
- the multiport modulated transformer ``MTF`` of modulus :math:`G(q)^T`:
  :math:`\Omega_r = G(q)^T \dot q` (3) on the flows and :math:`F = G(q)\, r F_r` on the efforts (4);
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
  the MTF as :math:`G I_r G^T` (so :math:`M = M_b + G I_r G^T`, (7)) and, through the rate of
  the modulus, as the modulated gyrator :math:`C = G I_r \dot G^T` (7), whose modulus is
  :math:`C_{12} = 3 J_r \dot\varphi / (2 r^2)` (8); the friction arrives as :math:`b\,G G^T`.
- :class:`ResidualSinkForm` (Fig. 4): a 0-junction with a residual sink ``Sr:vir<i>`` between
  each wheel and the MTF keeps the wheel inertias in integral causality; the residual flow is
  :math:`f_{vir} = G^T \dot q - \Omega_r = A^T \dot\psi` (Sec. III-B, A of (11)), and the sink
  efforts that keep its rate at zero are the Lagrange multipliers :math:`\lambda = r F_r` of
  (10) (Remark 4).

Source: the paper *Concurrent Application of Energy-Based Modeling Methodologies to Dynamics
Analysis and Control: The Case of a Robotic Omnidirectional Base*, Sec. II-B.1, Sec. III-A/B,
Figs. 2-4 (summary: ``docs/model.md``).

BondGraphTools (PyPI, 0.4.6) was not used: it has scalar two-port TF/GY with constant ratios,
no multiport modulated transformer and no causality assignment.
"""

from .causality import CausalGraph, assign_causality
from .elements import (
    Bond,
    BondGraph,
    EffortSource,
    Element,
    Junction,
    JunctionKind,
    ModulatedTransformer,
    PostureIntegrator,
    ResidualSink,
    Resistor,
    Storage,
)
from .equations import Equations, derive_equations, state_storages
from .figure_graphs import figure2_graph, figure4_graph
from .forms import RegroupedForm, ResidualSinkForm, ResidualSinkResult

__all__ = [
    'Bond',
    'BondGraph',
    'CausalGraph',
    'EffortSource',
    'Element',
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
    'figure2_graph',
    'figure4_graph',
    'state_storages',
]
