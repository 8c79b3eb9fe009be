"""The whole-change check of declare_parameters: it sees every value after a change, refuses with its
reason, and neither it nor the change callback can raise out to rclpy."""
from __future__ import annotations

import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402

from omnibase_ros.parameters import ParameterSpec, declare_parameters  # noqa: E402

SPECS = [ParameterSpec('low', float, 1.0, 'lower', minimum=0.0, maximum=100.0),
         ParameterSpec('high', float, 2.0, 'upper', minimum=0.0, maximum=100.0)]


def ordered(values) -> str | None:
    return None if values['low'] < values['high'] else f"low {values['low']} must stay below high {values['high']}"


@pytest.fixture
def node(rclpy_context):
    node = rclpy_context.create_node('change_check_test', automatically_declare_parameters_from_overrides=False)
    yield node
    node.destroy_node()


def test_a_change_is_checked_against_the_values_after_it(node) -> None:
    changes = []
    values = declare_parameters(node, SPECS, changes.append, ordered)
    refused = node.set_parameters_atomically([Parameter('low', value=5.0)])
    assert not refused.successful and 'low 5.0 must stay below high 2.0' in refused.reason
    accepted = node.set_parameters_atomically([Parameter('low', value=5.0), Parameter('high', value=9.0)])
    assert accepted.successful and values == {'low': 5.0, 'high': 9.0}
    assert node.set_parameters_atomically([Parameter('high', value=6.0)]).successful  # 5 < 6 with the new low
    assert changes == [{'low': 5.0, 'high': 9.0}, {'high': 6.0}]


def test_no_callback_raises(node) -> None:
    def broken_check(values):
        raise ZeroDivisionError('boom')

    def broken_apply(changes):
        raise RuntimeError('apply failed')

    values = declare_parameters(node, SPECS, broken_apply, broken_check)
    refused = node.set_parameters_atomically([Parameter('low', value=0.5)])
    assert not refused.successful and 'the check failed (ZeroDivisionError: boom)' in refused.reason
    assert values['low'] == 1.0
