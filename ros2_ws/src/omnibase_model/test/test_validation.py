"""Boundary checks: ParameterError names the field, InputError names the argument."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from omnibase_model import (
    BaseParameters,
    BatchMidpointIntegrator,
    InputError,
    MidpointIntegrator,
    OmnibaseError,
    ParameterError,
    lagrange_kkt,
    newton_dynamics,
    state_derivative,
    validate_input,
    validate_state,
)

LAYOUT = ('first_wheel_angle', 'wheel_axis_directions')
FIELDS = [field.name for field in dataclasses.fields(BaseParameters) if field.name not in LAYOUT]
BAD_VALUES = {
    'nan': math.nan,
    'inf': math.inf,
    'zero': 0.0,
    'negative': -1.0,
    'bool': True,
    'str': '0.1',
    'none': None,
}
ALLOWED = {('wheel_friction', 'zero')}


@pytest.mark.parametrize('field', FIELDS)
@pytest.mark.parametrize('bad', list(BAD_VALUES), ids=list(BAD_VALUES))
def test_parameter_error_names_the_field(field: str, bad: str) -> None:
    if (field, bad) in ALLOWED:
        params = BaseParameters(**{field: BAD_VALUES[bad]})
        assert getattr(params, field) == BAD_VALUES[bad]
        return
    with pytest.raises(ParameterError, match=field) as info:
        BaseParameters(**{field: BAD_VALUES[bad]})
    assert info.value.field == field
    assert isinstance(info.value, OmnibaseError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize('field, bad', [
    ('first_wheel_angle', math.nan), ('first_wheel_angle', math.inf), ('first_wheel_angle', True),
    ('first_wheel_angle', '0.1'), ('first_wheel_angle', None), ('wheel_axis_directions', (1, 1)),
    ('wheel_axis_directions', (1, 1, 0)), ('wheel_axis_directions', (1, 1, 1.5)),
    ('wheel_axis_directions', (True, 1, 1)),
    ('wheel_axis_directions', 'abc'), ('wheel_axis_directions', 1), ('wheel_axis_directions', (1, 1, math.nan))])
def test_layout_errors_name_the_field(field: str, bad: object) -> None:
    with pytest.raises(ParameterError, match=field) as info:
        BaseParameters(**{field: bad})
    assert info.value.field == field


def test_layout_values_are_kept() -> None:
    params = BaseParameters(first_wheel_angle=-2.5, wheel_axis_directions=(-1, 1.0, -1))
    assert (params.first_wheel_angle, params.wheel_axis_directions) == (-2.5, (-1, 1, -1))


def test_from_mapping() -> None:
    params = BaseParameters.from_mapping({'wheel_radius': 0.05, 'wheel_friction': 0.01})
    assert params.wheel_radius == 0.05 and params.wheel_friction == 0.01
    assert params.base_mass == BaseParameters().base_mass
    with pytest.raises(ParameterError, match='wheel_radiu'):
        BaseParameters.from_mapping({'wheel_radiu': 0.05})
    with pytest.raises(ParameterError, match='base_mass'):
        BaseParameters.from_mapping({'base_mass': -2.0})


def test_parameters_are_frozen_floats() -> None:
    params = BaseParameters(base_mass=np.float32(3), wheel_radius=1)
    assert type(params.base_mass) is float and type(params.wheel_radius) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.base_mass = 2.0  # type: ignore[misc]


GOOD = dict(q=[0.0, 0.0, 0.0], qdot=[0.0, 0.0, 0.0], tau=[0.0, 0.0, 0.0], h_e=[0.0, 0.0, 0.0])


@pytest.mark.parametrize('function', [newton_dynamics, lagrange_kkt], ids=['newton', 'kkt'])
@pytest.mark.parametrize('argument', list(GOOD))
@pytest.mark.parametrize('bad', [[0.0, 0.0], [0.0, math.nan, 0.0], [math.inf, 0, 0], [[0, 0, 0]], 'abc'],
                         ids=['short', 'nan', 'inf', '2d', 'text'])
def test_input_error_names_the_argument(function, argument: str, bad) -> None:
    kwargs = {**GOOD, argument: bad}
    with pytest.raises(InputError, match=f"'{argument}'"):
        function(BaseParameters(), **kwargs)


def test_state_and_input_helpers() -> None:
    assert validate_state(np.arange(9.0)) == list(np.arange(9.0))
    assert validate_input(range(6)) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    with pytest.raises(InputError, match="'state'"):
        validate_state(np.zeros(6))
    with pytest.raises(InputError, match="'u'"):
        validate_input([0, 0, 0, 0, 0, math.nan])
    with pytest.raises(InputError, match="'x'"):
        state_derivative(BaseParameters(), np.zeros(5), np.zeros(6))
    with pytest.raises(InputError, match="'theta'"):
        MidpointIntegrator(BaseParameters(), 0.01).step_array(np.zeros(6), [0, math.inf, 0], np.zeros(6))


def test_integrator_arguments() -> None:
    for dt in (0.0, -1e-3, math.nan, math.inf, True, '0.01'):
        with pytest.raises(ParameterError, match='dt'):
            MidpointIntegrator(BaseParameters(), dt)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="'states'"):
        BatchMidpointIntegrator(BaseParameters(), 0.01, np.zeros((4, 8)))
    batch = BatchMidpointIntegrator(BaseParameters(), 0.01, np.zeros((4, 9)), threads=1)
    with pytest.raises(InputError, match="'u'"):
        batch.step(np.zeros((4, 5)))
    with pytest.raises(InputError, match="'states'"):
        batch.set_states(np.full((4, 9), math.nan))
    with pytest.raises(ParameterError, match='threads'):
        BatchMidpointIntegrator(BaseParameters(), 0.01, np.zeros((4, 9)), threads=0)


def test_within_bound_agrees_with_numpy_on_every_value_class() -> None:
    from omnibase_model.validation import STATE_BOUND, within_bound
    rng = np.random.default_rng(15)
    classes = [math.nan, math.inf, -math.inf, 1e308, -3.4e38, 1e19, 5e-324, -0.0, 0.3, STATE_BOUND / 2]
    for _ in range(2000):
        state = rng.choice(classes, size=9, p=[0.02] * 6 + [0.1, 0.1, 0.58, 0.1]).tolist()
        reference = bool(np.all(np.isfinite(state)) and math.hypot(*state) < STATE_BOUND)
        assert within_bound(state) == reference, state
    assert not within_bound([0.0] * 9, math.nan) and not within_bound([1e49] * 9, 1e50)
    assert not within_bound([0.0] * 9, 0.0, math.inf) and not within_bound([0.0] * 9, -1e60, 1e60)  # no cancellation
    assert within_bound([STATE_BOUND / 4] * 9, 0.0) and not within_bound([STATE_BOUND / 2.9] * 9, 0.0)  # norm, not sum
