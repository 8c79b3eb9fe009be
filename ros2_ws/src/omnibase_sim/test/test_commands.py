"""The one boundary check every incoming torque command and disturbance goes through."""
from __future__ import annotations

import math

import pytest

from omnibase_model import InputError
from omnibase_sim.commands import clip_torque, validate_torque, validate_wrench

geometry_msgs = pytest.importorskip('geometry_msgs.msg')


@pytest.mark.parametrize('values', [
    [], [0.1, 0.2], [0.1, 0.2, 0.3, 0.4], [[0.1, 0.2, 0.3]],
    [math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, -math.inf], ['a', 0.0, 0.0],
], ids=['empty', 'short', 'long', 'nested', 'nan', 'inf', '-inf', 'text'])
def test_bad_torque_arrays_are_refused_naming_the_field(values) -> None:
    with pytest.raises(InputError, match='torque'):
        validate_torque(values)


def test_good_torque_comes_back_as_floats() -> None:
    torque = validate_torque((1, -0.5, 2.0e-3))
    assert torque == [1.0, -0.5, 2.0e-3] and all(type(v) is float for v in torque)


def test_wrench_keeps_the_planar_part_and_refuses_any_non_finite_component() -> None:
    wrench = geometry_msgs.Wrench()
    wrench.force.x, wrench.force.y, wrench.force.z, wrench.torque.z = 1.0, -2.0, 9.0, 0.5
    assert validate_wrench(wrench) == [1.0, -2.0, 0.5]
    wrench.torque.x = math.nan
    with pytest.raises(InputError, match='wrench'):
        validate_wrench(wrench)


def test_clip_torque() -> None:
    assert clip_torque([3.0, -3.0, 0.5], 1.0) == ([1.0, -1.0, 0.5], True)
    assert clip_torque([1.0, -1.0, 0.5], 1.0) == ([1.0, -1.0, 0.5], False)
    assert clip_torque([1e9, -1e9, 0.0], math.inf) == ([1e9, -1e9, 0.0], False)
