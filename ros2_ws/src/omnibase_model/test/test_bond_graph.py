"""The bond graph of Figs. 2-4: causality, and its equations against Newton and the KKT system."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import bond_graph as bg
from omnibase_model.exceptions import InputError, OmnibaseError
from omnibase_model.kinematics import input_matrix, input_matrix_rate, world_to_wheel_rates
from omnibase_model.lagrange import lagrange_kkt
from omnibase_model.newton import coriolis_matrix, friction_matrix, mass_matrix, newton_dynamics
from omnibase_model.base_parameters import BaseParameters

WHEEL_INERTIAS = ('I:J1', 'I:J2', 'I:J3')
CHASSIS_INERTIAS = ('I:x', 'I:y', 'I:phi')
N_CASES = 1_040  # random parameter sets, each with a random state and input, per friction setting


def random_params(rng: np.random.Generator, friction: bool) -> BaseParameters:
    return BaseParameters(
        wheel_radius=rng.uniform(0.02, 0.15),
        base_radius=rng.uniform(0.08, 0.5),
        base_mass=rng.uniform(0.5, 60.0),
        base_inertia=rng.uniform(0.005, 5.0),
        wheel_inertia=10.0 ** rng.uniform(-6, -1),
        wheel_friction=10.0 ** rng.uniform(-4, 0) if friction else 0.0,
    )


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    q = np.concatenate([rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi, 1) * 3])
    qdot = rng.normal(scale=[1.0, 1.0, 4.0])
    tau = rng.normal(scale=0.5, size=3)
    h_e = rng.normal(scale=[5.0, 5.0, 1.0])
    return q, qdot, tau, h_e


def assert_close_rel(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-10) -> None:
    """Relative agreement measured on the vector norm (entries may cross zero)."""
    assert np.linalg.norm(actual - expected) <= rtol * np.linalg.norm(expected), (actual, expected)


@pytest.fixture(params=[False, True], ids=['frictionless', 'friction'])
def friction(request: pytest.FixtureRequest) -> bool:
    return request.param


# --------------------------------------------------------------------------- causality


def test_figure2_causality_puts_the_wheel_inertias_in_derivative_causality() -> None:
    causal = bg.assign_causality(bg.figure2_graph(BaseParameters(wheel_friction=0.01)))
    assert set(causal.derivative) == set(WHEEL_INERTIAS)
    assert set(causal.integral) == set(CHASSIS_INERTIAS)
    assert causal.order == 6
    assert causal.transformer_forward


@pytest.mark.parametrize(
    'storage_order',
    [None, WHEEL_INERTIAS + CHASSIS_INERTIAS, CHASSIS_INERTIAS + WHEEL_INERTIAS],
    ids=['graph-order', 'wheels-first', 'chassis-first'],
)
def test_figure2_result_does_not_depend_on_storage_order(storage_order: tuple[str, ...] | None) -> None:
    causal = bg.assign_causality(bg.figure2_graph(BaseParameters()), storage_order)
    assert set(causal.derivative) == set(WHEEL_INERTIAS) and causal.order == 6


def test_figure2_causal_strokes() -> None:
    """Every junction has exactly one strong bond; sources impose effort; friction gets flow."""
    causal = bg.assign_causality(bg.figure2_graph(BaseParameters(wheel_friction=0.01)))
    graph = causal.graph
    for element in graph.elements:
        bonds = graph.bonds_of(element.name)
        if isinstance(element, bg.Junction):
            from_outside = [b for b in bonds if causal.flow_setter[b.name] != element.name]
            assert len(from_outside) == 1, element.name
        elif isinstance(element, (bg.EffortSource, bg.Resistor)):
            assert causal.flow_setter[bonds[0].name] != element.name, element.name
    # the wheel junctions take their flow from the MTF: Omega_r = G^T qdot
    for wheel in (1, 2, 3):
        assert causal.flow_setter[f'1:w{wheel}->MTF'] == 'MTF'


def test_reversible_transformer_lets_storage_order_decide() -> None:
    """With an invertible MTF the assignment follows the order: still 3 + 3 = 6."""
    graph = bg.figure2_graph(BaseParameters(), reversible_transformer=True)
    wheels_first = bg.assign_causality(graph, WHEEL_INERTIAS + CHASSIS_INERTIAS)
    assert set(wheels_first.derivative) == set(CHASSIS_INERTIAS) and not wheels_first.transformer_forward
    chassis_first = bg.assign_causality(graph, CHASSIS_INERTIAS + WHEEL_INERTIAS)
    assert set(chassis_first.derivative) == set(WHEEL_INERTIAS) and chassis_first.transformer_forward
    assert wheels_first.order == chassis_first.order == 6


def test_reversed_causality_gives_the_same_dynamics() -> None:
    """Wheel states, chassis in derivative causality: the walk inverts the MTF; same qddot."""
    rng = np.random.default_rng(7)
    params = random_params(rng, friction=True)
    causal = bg.assign_causality(bg.figure2_graph(params, reversible_transformer=True), WHEEL_INERTIAS + CHASSIS_INERTIAS)
    for _ in range(20):
        q, qdot, tau, h_e = random_case(rng)
        eq = bg.derive_equations(causal, q, qdot)
        assert eq.states == WHEEL_INERTIAS
        omega = _wheel_rates(params, q, qdot)
        u = np.concatenate([h_e, tau])
        omegadot = np.linalg.solve(eq.acceleration, (eq.gyroscopic + eq.resistive) @ omega + eq.input @ u)
        newton = newton_dynamics(params, q, qdot, tau, h_e)
        expected = _wheel_accelerations(params, q, qdot, newton.qddot)
        assert_close_rel(omegadot, expected)


def _wheel_rates(params: BaseParameters, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    return world_to_wheel_rates(params, q[2], qdot)


def _wheel_accelerations(params: BaseParameters, q: np.ndarray, qdot: np.ndarray, qddot: np.ndarray) -> np.ndarray:
    return input_matrix(params, q[2]).T @ qddot + input_matrix_rate(params, q[2], qdot[2]).T @ qdot  # (6)


def test_figure4_residual_sinks_keep_every_storage_integral() -> None:
    causal = bg.assign_causality(bg.figure4_graph(BaseParameters(wheel_friction=0.02)))
    assert causal.derivative == ()
    assert set(causal.integral) == set(WHEEL_INERTIAS + CHASSIS_INERTIAS)
    assert causal.constraints == 3
    assert causal.order - causal.constraints == 6


def test_friction_elements_only_when_b_positive() -> None:
    def resistors(params: BaseParameters) -> list[str]:
        return [e.name for e in bg.figure2_graph(params).elements if isinstance(e, bg.Resistor)]

    assert resistors(BaseParameters(wheel_friction=0.0)) == []
    assert resistors(BaseParameters(wheel_friction=0.1)) == ['R:b1', 'R:b2', 'R:b3']


def test_graph_validation() -> None:
    graph = bg.figure2_graph(BaseParameters())
    with pytest.raises(OmnibaseError, match='one bond'):
        bg.BondGraph(graph.elements + (bg.Storage('I:extra', 1.0),), graph.bonds, graph.integrator)
    flipped = tuple(bg.Bond(b.name, b.head, b.tail) if b.name == '1:x->I' else b for b in graph.bonds)
    with pytest.raises(OmnibaseError, match='wrong way'):
        bg.BondGraph(graph.elements, flipped, graph.integrator)


def test_bad_state_is_refused() -> None:
    form = bg.RegroupedForm(BaseParameters())
    with pytest.raises(InputError, match="'qdot'"):
        form.acceleration(np.zeros(3), [0.0, np.nan, 0.0], np.zeros(3))
    with pytest.raises(InputError, match="'tau'"):
        form.acceleration(np.zeros(3), np.zeros(3), np.zeros(2))


# --------------------------------------------------------------------------- equations


def many_cases(seed: int, friction: bool, form_class: type, count: int = N_CASES) -> Iterator[tuple[BaseParameters, Any, tuple[np.ndarray, ...]]]:
    """``count`` random parameter sets, each with its form and a random (q, qdot, tau, h_e)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        params = random_params(rng, friction)
        yield params, form_class(params), random_case(rng)


def test_regrouped_inertia_is_the_mass_matrix(friction: bool) -> None:
    for params, form, (q, _, _, _) in many_cases(1, friction, bg.RegroupedForm, 50):
        assert_allclose(form.inertia(q), mass_matrix(params), rtol=1e-12, atol=1e-14 * mass_matrix(params).max())
        assert_allclose(form.resistance(q), friction_matrix(params), rtol=1e-12, atol=1e-12 * np.abs(friction_matrix(params)).max())


def test_regrouped_gyrator_is_the_coriolis_matrix(friction: bool) -> None:
    for params, form, (q, qdot, _, _) in many_cases(2, friction, bg.RegroupedForm, 50):
        C = coriolis_matrix(params, qdot[2])
        scale = abs(C[0, 1])
        assert_allclose(form.gyrator(q, qdot), C, rtol=1e-10, atol=1e-12 * scale)
        assert form.gyrator_modulus(q, qdot) == pytest.approx(C[0, 1], rel=1e-10)
        # and the closed form of (8): 3 J_r phidot / (2 r^2), skew
        assert form.gyrator_modulus(q, qdot) == pytest.approx(1.5 * params.wheel_inertia * qdot[2] / params.wheel_radius**2, rel=1e-10)
        assert_allclose(form.gyrator(q, qdot), -form.gyrator(q, qdot).T, atol=1e-12 * scale)


def test_regrouped_form_reproduces_newton(friction: bool) -> None:
    for params, form, case in many_cases(3, friction, bg.RegroupedForm):
        assert_close_rel(form.acceleration(*case), newton_dynamics(params, *case).qddot)


def test_residual_sink_form_reproduces_kkt_and_traction_forces(friction: bool) -> None:
    for params, form, (q, qdot, tau, h_e) in many_cases(4, friction, bg.ResidualSinkForm):
        result = form.solve(q, qdot, tau, h_e)
        kkt = lagrange_kkt(params, q, qdot, tau, h_e)
        newton = newton_dynamics(params, q, qdot, tau, h_e)
        assert_close_rel(result.qddot, newton.qddot)
        assert_close_rel(result.qddot, kkt.psiddot[:3])
        assert_close_rel(result.wheel_accelerations, kkt.psiddot[3:])
        assert_close_rel(result.multipliers, kkt.multipliers)
        assert_close_rel(result.multipliers, params.wheel_radius * newton.traction_forces)
        assert np.max(np.abs(result.residual_flows)) <= 1e-12 * np.max(np.abs(_wheel_rates(params, q, qdot)))


def test_residual_flow_is_the_constraint_of_the_lagrangian() -> None:
    """f_vir = G^T qdot - Omega_r = A^T psidot for wheel rates off the constraint."""
    rng = np.random.default_rng(5)
    params = random_params(rng, friction=True)
    form = bg.ResidualSinkForm(params)
    q, qdot, tau, h_e = random_case(rng)
    omega = rng.normal(size=3)
    result = form.solve(q, qdot, tau, h_e, wheel_rates=omega)
    assert_allclose(result.residual_flows, _wheel_rates(params, q, qdot) - omega, rtol=1e-12, atol=1e-12)


def test_external_wrench_defaults_to_zero() -> None:
    params = BaseParameters(wheel_friction=0.01)
    q, qdot, tau = np.array([0.0, 0.0, 0.4]), np.array([0.2, -0.1, 1.0]), np.array([0.1, 0.2, -0.1])
    expected = newton_dynamics(params, q, qdot, tau, np.zeros(3)).qddot
    assert_close_rel(bg.RegroupedForm(params).acceleration(q, qdot, tau), expected)
    assert_close_rel(bg.ResidualSinkForm(params).solve(q, qdot, tau).qddot, expected)
