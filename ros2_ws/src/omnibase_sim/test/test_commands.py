"""The boundary checks every incoming torque command, disturbance and reset goes through."""
from __future__ import annotations

import math
import re

import pytest

from omnibase_model import InputError
from omnibase_sim.input_checks import InputBounds, clip_torque, validate_reset, validate_torque, validate_wrench

geometry_msgs = pytest.importorskip('geometry_msgs.msg')

BOUNDS = InputBounds(max_disturbance_force=100.0, max_disturbance_torque=10.0, max_reset_position=50.0,
                     max_reset_speed=2.0, max_reset_yaw_rate=3.0)


@pytest.mark.parametrize('values', [
    [], [0.1, 0.2], [0.1, 0.2, 0.3, 0.4], [[0.1, 0.2, 0.3]],
    [math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, -math.inf], ['a', 0.0, 0.0],
], ids=['empty', 'short', 'long', 'nested', 'nan', 'inf', '-inf', 'text'])
def test_bad_torque_arrays_are_refused_naming_the_field(values) -> None:
    for given in (values, tuple(values)):  # a tuple is what the CDR reader gives (the path without numpy)
        with pytest.raises(InputError, match='torque'):
            validate_torque(given)


def test_good_torque_comes_back_as_floats() -> None:
    for given in ((1, -0.5, 2.0e-3), (1.0, -0.5, 2.0e-3)):
        torque = validate_torque(given)
        assert torque == [1.0, -0.5, 2.0e-3] and all(type(v) is float for v in torque)


def test_wrench_keeps_the_planar_part_and_refuses_any_non_finite_component() -> None:
    wrench = geometry_msgs.Wrench()
    wrench.force.x, wrench.force.y, wrench.force.z, wrench.torque.z = 1.0, -2.0, 9.0, 0.5
    assert validate_wrench(wrench, BOUNDS) == [1.0, -2.0, 0.5]
    wrench.torque.x = math.nan
    with pytest.raises(InputError, match='wrench'):
        validate_wrench(wrench, BOUNDS)


@pytest.mark.parametrize('field, value, words', [
    ('force.x', 1e308, 'wrench.force'), ('force.y', -3.4e38, 'wrench.force'), ('force.z', 1e19, 'wrench.force'),
    ('torque.z', 10.5, 'wrench.torque'), ('torque.x', -1e308, 'wrench.torque'),
], ids=['fx-1e308', 'fy-3.4e38', 'fz-1e19', 'tz-just-over', 'tx-1e308'])
def test_wrench_beyond_the_bounds_is_refused_naming_the_field_and_the_parameter(field, value, words) -> None:
    wrench = geometry_msgs.Wrench()
    part, axis = field.split('.')
    setattr(getattr(wrench, part), axis, value)
    with pytest.raises(InputError, match=words) as refused:
        validate_wrench(wrench, BOUNDS)
    assert 'max_disturbance_' + part in str(refused.value)


def test_wrench_norm_is_bounded_not_each_component() -> None:
    wrench = geometry_msgs.Wrench()
    wrench.force.x = wrench.force.y = 71.0  # each below 100 N, |F| = 100.4 N
    with pytest.raises(InputError, match='max_disturbance_force'):
        validate_wrench(wrench, BOUNDS)
    wrench.force.x = wrench.force.y = 70.0  # |F| = 98.99 N
    wrench.torque.z = -5e-324  # a denormal is a valid, tiny torque
    assert validate_wrench(wrench, BOUNDS) == [70.0, 70.0, -5e-324]


def _twist(vx: float = 0.0, vy: float = 0.0, wz: float = 0.0, vz: float = 0.0):
    twist = geometry_msgs.Twist()
    twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.z = vx, vy, vz, wz
    return twist


def test_reset_within_the_bounds_comes_back_as_pose_and_planar_twist() -> None:
    assert validate_reset((50.0, -50.0, -math.pi), _twist(1.2, -1.6, 3.0), BOUNDS) == \
        ([50.0, -50.0, -math.pi], [1.2, -1.6, 3.0])


@pytest.mark.parametrize('pose, twist, words', [
    ((1e308, 0.0, 0.0), _twist(), 'pose.x'),
    ((0.0, -50.5, 0.0), _twist(), 'pose.y'),
    ((0.0, 0.0, 3.2), _twist(), 'pose.yaw'),
    ((math.nan, 0.0, 0.0), _twist(), 'pose'),
    ((0.0, 0.0, 0.0), _twist(1.5, 1.5), 'twist.linear'),
    ((0.0, 0.0, 0.0), _twist(wz=-1e19), 'twist.angular'),
    ((0.0, 0.0, 0.0), _twist(vz=math.inf), 'twist'),
    ((0.0, 0.0, 0.0), _twist(vz=1e308), 'twist.linear'),
], ids=['x-1e308', 'y-just-over', 'yaw-over-pi', 'x-nan', 'speed-norm', 'yaw-rate-1e19', 'vz-inf', 'vz-1e308'])
def test_reset_beyond_the_bounds_is_refused_naming_the_field(pose, twist, words) -> None:
    with pytest.raises(InputError, match=words.replace('.', r'\.')):
        validate_reset(pose, twist, BOUNDS)


def test_clip_torque() -> None:
    assert clip_torque([3.0, -3.0, 0.5], 1.0) == ([1.0, -1.0, 0.5], True)
    assert clip_torque([1.0, -1.0, 0.5], 1.0) == ([1.0, -1.0, 0.5], False)
    assert clip_torque([1e9, -1e9, 0.0], math.inf) == ([1e9, -1e9, 0.0], False)


@pytest.mark.parametrize('values, field', [
    ((), 'data'), ((0.1, 0.2), 'data'), ((0.1, 0.2, 0.3, 0.4), 'data'),
    ((math.nan, 0.0, 0.0), 'data[0]'), ((0.0, math.inf, 0.0), 'data[1]'), ((0.0, 0.0, -math.inf), 'data[2]'),
], ids=['empty', 'two', 'four', 'nan', 'inf', '-inf'])
def test_bad_effort_arrays_are_refused_naming_the_field(values, field) -> None:
    from omnibase_sim.input_checks import validate_effort_array
    with pytest.raises(InputError, match=re.escape(f"'{field}'")):
        validate_effort_array(values)


def test_good_effort_array_comes_back_as_three_floats_and_large_ones_are_clipped_as_torque_commands_are() -> None:
    from omnibase_sim.input_checks import validate_effort_array
    assert validate_effort_array((0.5, -1e-9, 3.0)) == [0.5, -1e-9, 3.0]
    huge = validate_effort_array((1e308, -1e308, 0.0))  # finite: clipped to the motor limit, as a WheelTorqueCommand
    assert clip_torque(huge, 2.0) == ([2.0, -2.0, 0.0], True)
