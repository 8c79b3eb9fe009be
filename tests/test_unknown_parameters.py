"""A parameter a node does not declare is named at start (the installed nodes, as a user starts them),
refused under strict_parameters, and absent from every shipped config and README example."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from ros_harness import INSTALL, ROOT, NodeProcess, spin_until

pytest.importorskip('rclpy')


def _warned(test_node, process: NodeProcess, text: str) -> bool:
    return spin_until(test_node, lambda: text in process.output(), 20.0)


@pytest.mark.slow  # starts processes
def test_a_typo_on_the_command_line_or_in_a_params_file_is_named_with_the_closest_name(test_node, tmp_path) -> None:
    params = tmp_path / 'p.yaml'
    params.write_text('/**/simulator:\n  ros__parameters:\n    publsh_rate: 200\n')
    with NodeProcess('omnibase_sim', 'simulator', args=['--ros-args', '--params-file', str(params)],
                     params={'wheel_radus': 0.05}) as simulator:
        assert _warned(test_node, simulator, "unknown parameter 'wheel_radus' (from -p wheel_radus); did you mean "
                                             'wheel_radius'), simulator.output()
        assert f"unknown parameter 'publsh_rate' (from params file {params} (/**/simulator)); did you mean " \
               'publish_rate' in simulator.output()
        assert 'It is ignored.' in simulator.output() and simulator.running()
        printed = next(line for line in simulator.output().splitlines() if "'wheel_radus'" in line)
        assert re.sub(r'^\[WARN\] \[[0-9.]+\] ', '[WARN] ', printed) in (ROOT / 'README.md').read_text()  # its sample
    with NodeProcess('omnibase_control', 'controller', params={'k_p': [1.0]}) as controller:
        assert _warned(test_node, controller, "unknown parameter 'k_p' (from -p k_p); did you mean kp"), \
            controller.output()


@pytest.mark.slow  # starts processes
def test_strict_parameters_refuses_to_start_with_exit_code_2_and_the_same_line(tmp_path) -> None:
    for package, executable, name, meant, more in (
            ('omnibase_sim', 'simulator', 'wheel_radus', 'wheel_radius', {}),
            ('omnibase_control', 'controller', 'k_p', 'kp', {}),
            ('omnibase_bag', 'recorder', 'queue_dept', 'queue_depth', {'output': str(tmp_path / 'bag')})):
        with NodeProcess(package, executable, params={name: 1.0, 'strict_parameters': True, **more}) as process:
            assert process.wait(30) == 2, process.output()
            line = next(line for line in process.output().splitlines() if 'unknown parameter' in line)
            assert line.startswith('[ERROR]') and f"'{name}'" in line and f'did you mean {meant}' in line
            assert line.endswith('Not starting (strict_parameters).') and 'Traceback' not in process.output()


_LOAD = """
import json, sys, importlib, rclpy
from omnibase_ros.unknown_parameters import unknown_parameter_lines
module, cls, args = sys.argv[1], sys.argv[2], sys.argv[3:]
rclpy.init(args=args)
node = getattr(importlib.import_module(module), cls)()
print(json.dumps(unknown_parameter_lines(node, args)))
node.on_shutdown()
node.destroy_node()
rclpy.try_shutdown()
"""
_NODES = {'simulator': ('omnibase_sim.simulator_node', 'SimulatorNode'),
          'controller': ('omnibase_control.controller_node', 'ControllerNode'),
          'recorder': ('omnibase_bag.recorder_node', 'Recorder')}


def _unknown_lines(node: str, *args: str) -> list[str]:
    """Build the node from its class with ``args`` as its command line; the lines of unknown overrides."""
    result = subprocess.run([sys.executable, '-c', _LOAD, *_NODES[node], *args], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # starts processes
def test_every_shipped_config_loads_into_its_node_without_an_unknown_name(tmp_path) -> None:
    shipped = [(node, path) for package in ('omnibase_sim', 'omnibase_control', 'omnibase_bag', 'omnibase_bringup')
               for path in sorted((INSTALL / package / 'share' / package / 'config').glob('*.yaml'))
               for node in _NODES if f'/**/{node}:' in path.read_text()]
    assert {path.name for _, path in shipped} == {'simulator.yaml', 'controller.yaml', 'recorder.yaml',
                                                   'simulated_hardware.yaml'}
    for node, path in shipped:
        bag = ['-p', f'output:={tmp_path / path.stem}'] if node == 'recorder' else []  # not in the working directory
        assert _unknown_lines(node, '--ros-args', '--params-file', str(path), *bag) == [], path
    typo = tmp_path / 'typo.yaml'  # the same route sees a wrong name
    typo.write_text('/**/recorder:\n  ros__parameters:\n    chunk_sise: 1024\n')
    assert _unknown_lines('recorder', '--ros-args', '--params-file', str(typo), '-p',
                          f'output:={tmp_path / "typo_bag"}') == [
        f"/recorder: unknown parameter 'chunk_sise' (from params file {typo} (/**/recorder)); did you mean chunk_size?"]


def test_every_parameter_the_readme_passes_with_p_is_declared_by_that_node() -> None:
    """`ros2 run <package> <node> ... -p [node:]name:=value` in the README: name is the node's (or rclpy's
    use_sim_time, or strict_parameters)."""
    from omnibase_bringup.declarations import DECLARED_PARAMETERS
    from omnibase_ros.unknown_parameters import STRICT_PARAMETERS
    common = {'use_sim_time', STRICT_PARAMETERS.name}
    checked = 0
    for command in re.findall(r'ros2 run \w+ (\w+)([^\n`]*(?:\\\n[^\n`]*)*)', (ROOT / 'README.md').read_text()):
        executable, rest = command
        for target, name in re.findall(r'-p (?:(\w+):)?(\w+):=', rest):
            node = target or executable
            if node in DECLARED_PARAMETERS:
                assert name in {spec.name for spec in DECLARED_PARAMETERS[node]} | common, (node, name)
                checked += 1
    assert checked >= 4
