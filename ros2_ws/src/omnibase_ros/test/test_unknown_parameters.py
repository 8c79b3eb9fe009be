"""Overrides a node does not declare: named with their source and the closest declared names."""
from __future__ import annotations

from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')

from omnibase_ros.parameters import ParameterSpec, declare_parameters  # noqa: E402
from omnibase_ros.unknown_parameters import (check_parameters, file_section_applies, override_sources,  # noqa: E402
                                             unknown_parameter_lines)

SPECS = (ParameterSpec('publish_rate', int, 100, 'Hz'), ParameterSpec('wheel_radius', float, 0.04, 'm'),
         ParameterSpec('kp', list, [0.7], 'gains'))


@pytest.mark.parametrize('key, name, applies', [
    ('/**', '/simulator', True), ('/**', '/robot1/simulator', True), ('/**/simulator', '/robot1/simulator', True),
    ('/**/simulator', '/simulator', True), ('/simulator', '/simulator', True), ('simulator', '/simulator', True),
    ('/robot1/simulator', '/simulator', False), ('/*/simulator', '/robot1/simulator', True),
    ('/*/simulator', '/simulator', False), ('/**/simulatr', '/simulator', False),
    ('/**/simulator', '/controller', False), ('/robot1/**', '/robot1/a/controller', True)])
def test_a_params_file_section_applies_as_rcl_matches_it(key: str, name: str, applies: bool) -> None:
    assert file_section_applies(key, name) is applies


def test_sources_name_the_option_or_the_file_and_its_section(tmp_path: Path) -> None:
    params = tmp_path / 'p.yaml'
    params.write_text('/**/simulator:\n  ros__parameters:\n    publsh_rate: 200\n    pid:\n      k_p: 1.0\n'
                      '/**/controller:\n  ros__parameters:\n    other: 1\n')
    args = ['simulator', '--ros-args', '-p', 'wheel_radus:=0.05', '-p', 'controller:kp:=[1.0]',
            '-p', 'simulator:mass:=2.0', '-r', '__ns:=/robot1', '--params-file', str(params), '--', '-p', 'x:=1']
    sources = override_sources(args, 'simulator', '/robot1/simulator')
    assert sources == {'wheel_radus': '-p wheel_radus', 'mass': '-p simulator:mass',
                       'publsh_rate': f'params file {params} (/**/simulator)',
                       'pid.k_p': f'params file {params} (/**/simulator)'}
    assert override_sources(['--ros-args', '--params-file', str(tmp_path / 'missing.yaml')], 'a', '/a') == {}


def test_each_unknown_override_gets_one_line_with_the_closest_names(tmp_path: Path, rclpy_context) -> None:
    params = tmp_path / 'p.yaml'
    params.write_text('/**:\n  ros__parameters:\n    publsh_rate: 200\n    publish_rate: 50\n')
    args = ['--ros-args', '-p', 'wheel_radus:=0.05', '-p', 'zzz:=1', '--params-file', str(params)]
    node = rclpy.create_node('unknown_test', cli_args=args)
    try:
        values = declare_parameters(node, SPECS)
        assert values['publish_rate'] == 50  # what is known still applies
        lines = unknown_parameter_lines(node, args)
        assert lines == [
            f"/unknown_test: unknown parameter 'publsh_rate' (from params file {params} (/**)); "
            'did you mean publish_rate?',
            "/unknown_test: unknown parameter 'wheel_radus' (from -p wheel_radus); did you mean wheel_radius?",
            "/unknown_test: unknown parameter 'zzz' (from -p zzz); no declared parameter is close."]
        check_parameters(node, args)  # not strict: warnings only
    finally:
        node.destroy_node()


def test_strict_refuses_with_the_same_lines_and_a_node_without_unknown_names_passes(rclpy_context) -> None:
    strict = rclpy.create_node('strict_test', cli_args=['--ros-args', '-p', 'k_p:=[1.0]', '-p',
                                                        'strict_parameters:=true'])
    clean = rclpy.create_node('clean_test', cli_args=['--ros-args', '-p', 'kp:=[1.0]', '-p', 'use_sim_time:=true'])
    try:
        declare_parameters(strict, SPECS)
        with pytest.raises(ValueError, match=r"unknown parameter 'k_p' \(from an override, such as a launch file\); "
                                             r'did you mean kp\? Not starting \(strict_parameters\)\.'):
            check_parameters(strict, [])  # the command line was not this process's: no source to name
        declare_parameters(clean, SPECS)
        assert unknown_parameter_lines(clean, []) == []
        check_parameters(clean, [])
    finally:
        strict.destroy_node()
        clean.destroy_node()
