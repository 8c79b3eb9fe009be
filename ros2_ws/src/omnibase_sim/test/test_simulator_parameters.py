"""The simulator's parameter table: topics, inputs, watchdog, joint-state hardware, and what lockstep refuses."""
from __future__ import annotations

import math

import pytest

pytest.importorskip('rclpy')

from omnibase_ros.parameters import ParameterValueError  # noqa: E402
from omnibase_ros.contract import torque_topic  # noqa: E402
from omnibase_sim.simulator_parameters import SIMULATOR_PARAMETERS, lockstep_conflict, topic_name_problem  # noqa: E402

SPECS = {spec.name: spec for spec in SIMULATOR_PARAMETERS}
DEFAULTS = {spec.name: spec.default for spec in SIMULATOR_PARAMETERS}


def test_the_new_parameters_default_to_todays_behaviour() -> None:
    assert {name: DEFAULTS[name] for name in (
        'odom_topic', 'torque_input', 'torque_topic', 'command_timeout_action', 'encoder_resolution',
        'joint_state_noise', 'joint_state_delay', 'joint_state_drop')} == {
        'odom_topic': 'odom', 'torque_input': 'wheel_torque_cmd', 'torque_topic': '',
        'command_timeout_action': 'coast', 'encoder_resolution': 0, 'joint_state_noise': 0.0,
        'joint_state_delay': 0.0, 'joint_state_drop': 0.0}
    assert SPECS['torque_input'].choices == ('wheel_torque_cmd', 'float64_array')
    assert torque_topic(DEFAULTS['torque_input'], DEFAULTS['torque_topic']) == 'wheel_torque_cmd'
    assert torque_topic('float64_array', '') == 'effort_controller/commands'
    assert torque_topic('float64_array', 'x/commands') == 'x/commands'
    assert lockstep_conflict({**DEFAULTS, 'lockstep': True}) is None
    assert not any(SPECS[name].read_only for name in ('command_timeout_action', 'brake_damping'))
    assert all(SPECS[name].read_only for name in ('odom_topic', 'torque_input', 'torque_topic', 'encoder_resolution',
                                                   'joint_state_noise', 'noise_seed', 'joint_state_delay',
                                                   'joint_state_drop'))


@pytest.mark.parametrize('name', ['odom', 'ground_truth/odom', '/robot1/odom', '~/odom', '{node}/odom', 'a_1/b2'])
def test_topic_names_ros_takes_are_taken(name) -> None:
    assert topic_name_problem(name) is None
    assert SPECS['odom_topic'].coerce(name) == name
    assert SPECS['torque_topic'].coerce(name) == name


@pytest.mark.parametrize('name, words', [
    ('', 'empty'), ('1odom', 'number'), ('odom/', 'forward slash'), ('a//b', "repeated '/'"), ('x y', 'characters'),
    ('ödom', 'characters'), ('{foo}/odom', 'unknown substitution'),
])
def test_topic_names_ros_refuses_are_refused_with_the_reason(name, words) -> None:
    with pytest.raises(ParameterValueError, match=f'odom_topic: .*{words}'):
        SPECS['odom_topic'].coerce(name)
    if name:  # an empty torque_topic is the input's default
        with pytest.raises(ParameterValueError, match=f'torque_topic: .*{words}'):
            SPECS['torque_topic'].coerce(name)
    assert SPECS['torque_topic'].coerce('') == ''


@pytest.mark.parametrize('name, value, words', [
    ('torque_input', 'float64', 'not one of'), ('command_timeout_action', 'hold', 'not one of'),
    ('brake_damping', 0.0, 'must be >'), ('brake_damping', 1e19, 'out of range'), ('brake_damping', math.nan, 'finite'),
    ('encoder_resolution', -1, 'out of range'), ('encoder_resolution', 0.5, 'expected int'),
    ('joint_state_noise', -0.1, 'out of range'), ('joint_state_noise', math.inf, 'finite'),
    ('noise_seed', -1, 'out of range'), ('joint_state_delay', -1e-3, 'out of range'),
    ('joint_state_delay', 1.5, 'out of range'), ('joint_state_drop', 1.0, 'not below 1'),
    ('joint_state_drop', -0.1, 'out of range'), ('joint_state_drop', math.nan, 'finite'),
])
def test_invalid_values_are_refused_with_a_reason(name, value, words) -> None:
    with pytest.raises(ParameterValueError, match=f'{name}: .*{words}'):
        SPECS[name].coerce(value)


@pytest.mark.parametrize('changes, words', [
    ({'torque_input': 'float64_array'}, ['torque_input float64_array has no stamp']),
    ({'joint_state_delay': 0.01}, ['joint_state_delay 0.01 > 0']),
    ({'joint_state_drop': 0.2}, ['joint_state_drop 0.2 > 0']),
    ({'torque_input': 'float64_array', 'joint_state_drop': 0.2},
     ['torque_input float64_array', 'joint_state_drop 0.2']),
])
def test_lockstep_refuses_unstamped_torques_delays_and_drops_in_one_line(changes, words) -> None:
    values = {**DEFAULTS, **changes}
    assert lockstep_conflict(values) is None  # free running takes them
    reason = lockstep_conflict({**values, 'lockstep': True})
    assert reason.startswith('lockstep: ') and '\n' not in reason
    assert all(word in reason for word in words)


def test_lockstep_takes_quantisation_and_noise() -> None:
    assert lockstep_conflict({**DEFAULTS, 'lockstep': True, 'encoder_resolution': 4096,
                              'joint_state_noise': 0.01, 'noise_seed': 3}) is None
