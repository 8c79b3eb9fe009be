"""Declared parameters: descriptors, start-value checks, run-time refusal with a reason."""
from __future__ import annotations

import math

import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402

from omnibase_ros.parameters import ParameterSpec, ParameterValueError, declare_parameters  # noqa: E402

SPECS = [
    ParameterSpec('rate', float, 100.0, 'loop rate, Hz', minimum=0.0, exclusive_minimum=True, maximum=1e4),
    ParameterSpec('mass', float, 2.0, 'kg', minimum=0.0, exclusive_minimum=True, read_only=True),
    ParameterSpec('gains', list, [1.0, 1.0, 1.0], 'per wheel', minimum=0.0, exclusive_minimum=True,
                  check=lambda v: None if len(v) in (1, 3) else 'needs 1 or 3 values'),
    ParameterSpec('mode', str, 'auto', 'type choice', choices=('auto', 'twist')),
    ParameterSpec('count', int, 3, 'a count', minimum=1, maximum=10),
]


@pytest.fixture
def node(rclpy_context):
    node = rclpy_context.create_node('param_test', automatically_declare_parameters_from_overrides=False)
    yield node
    node.destroy_node()


def test_start_values_and_descriptors(node) -> None:
    changes = []
    values = declare_parameters(node, SPECS, changes.append)
    assert values == {'rate': 100.0, 'mass': 2.0, 'gains': [1.0, 1.0, 1.0], 'mode': 'auto', 'count': 3}
    desc = node.describe_parameter('rate')
    assert desc.floating_point_range[0].from_value == 0.0 and desc.floating_point_range[0].to_value == 1e4
    assert node.describe_parameter('mass').read_only


@pytest.mark.parametrize('name, value, words', [
    ('rate', 0.0, 'out of range'),
    ('rate', -5.0, 'out of range'),
    ('rate', math.nan, 'out of range'),
    ('gains', [1.0, math.nan, 1.0], 'not a finite'),
    ('rate', math.inf, 'out of range'),
    ('rate', 'fast', 'expected float'),
    ('gains', [1.0, -2.0, 1.0], 'out of range'),
    ('gains', [1.0, 2.0], 'needs 1 or 3'),
    ('mode', 'joystick', 'not one of'),
    ('count', 11, 'out of range'),
], ids=['zero', 'negative', 'nan', 'nan-gain', 'inf', 'string', 'negative-gain', 'two-gains', 'bad-choice', 'int-range'])
def test_invalid_runtime_change_is_refused_and_old_value_kept(node, name, value, words) -> None:
    changes = []
    declare_parameters(node, SPECS, changes.append)
    before = node.get_parameter(name).value
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful and words in result.reason and name in result.reason
    assert node.get_parameter(name).value == before
    assert changes == []


def test_integer_accepted_for_double_and_change_reported(node) -> None:
    changes = []
    declare_parameters(node, SPECS, changes.append)
    assert node.set_parameters([Parameter('rate', value=250)])[0].successful
    assert changes == [{'rate': 250.0}] and isinstance(changes[0]['rate'], float)


def test_read_only_parameter_cannot_change(node) -> None:
    declare_parameters(node, SPECS)
    assert not node.set_parameters([Parameter('mass', value=3.0)])[0].successful


def test_invalid_start_value_names_the_parameter(rclpy_context) -> None:
    node = rclpy_context.create_node('param_start_test', parameter_overrides=[Parameter('rate', value=-1.0)])
    try:
        with pytest.raises(Exception, match='rate'):
            declare_parameters(node, SPECS)
    finally:
        node.destroy_node()


def test_coerce_broadcast_free_spec() -> None:
    spec = ParameterSpec('x', float, 1.0, 'x', maximum=math.inf)
    assert spec.coerce(math.inf) == math.inf
    with pytest.raises(ParameterValueError):
        spec.coerce(True)
