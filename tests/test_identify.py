"""``identify`` on bags recorded from the simulator's core (tests/identify_runs.py), not the live nodes.

The bags are closed loops of omnibase_sim.simulation.Simulation (the simulator node's ROS-free
core) and the controller's core, written with omnibase_bag's writer in the recorder's layout with
the simulator's parameters in run_parameters.yaml: the true values the estimates are held to.
Noise level of the noisy runs (a minute of driving): Gaussian, standard deviation 0.02 rad/s on each recorded wheel
rate (0.8 mm/s at the rim; the odometry twist is then the forward kinematics of the noisy rates)
and 0.005 N m on each recorded torque (0.5 % of the controller's torque limit), fixed seeds.
"""
from __future__ import annotations

import functools
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from identify_runs import PHYSICS_RATE, PUBLISH_RATE, closed_loop, write_run
from omnibase_bag.identify import PARAMETER_NAMES
from omnibase_bag.identify_bag import identify_bag
from omnibase_bag.identify_cli import main
from omnibase_bag.identify_report import format_summary
from omnibase_bag.reader import BagReader
from omnibase_bag.series import read_series
from omnibase_control.scenario import parse_scenario
from omnibase_model import BaseParameters
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_sim.simulation import Simulation
from ros_harness import NodeProcess, call_until_answered

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / 'ros2_ws/src/omnibase_control/config/scenarios/identify.yaml'
SIMULATOR_YAML = ROOT / 'ros2_ws/src/omnibase_sim/config/simulator.yaml'
RATE_NOISE, TORQUE_NOISE = 0.02, 0.005
FRICTION_SCALE = 2e-3
"""N m s/rad: the friction of the friction-on sets; with b = 0 the estimate must stay within 1 % of it."""

PARAMETER_SETS = {
    'default': BaseParameters(),
    'light-friction': BaseParameters(base_mass=7.5, base_inertia=0.11, wheel_inertia=6e-4, wheel_friction=2e-3),
    'heavy-no-friction': BaseParameters(wheel_radius=0.05, base_radius=0.2, base_mass=18.0, base_inertia=0.45,
                                        wheel_inertia=4e-4),
    'small-friction': BaseParameters(wheel_radius=0.03, base_radius=0.1, base_mass=4.0, base_inertia=0.04,
                                     wheel_inertia=1.5e-4, wheel_friction=1e-3),
}


@functools.cache
def _run(name: str, repeats: int = 1):
    """The closed loop of a parameter set through the shipped identify scenario, played ``repeats`` times."""
    segments = yaml.safe_load(SCENARIO.read_text())['segments'] * repeats
    return closed_loop(PARAMETER_SETS[name], parse_scenario({'segments': segments}, str(SCENARIO)))


def _errors(result, params: BaseParameters) -> dict[str, float]:
    """Relative errors; for b = 0 the error relative to FRICTION_SCALE."""
    errors = {}
    for name, value in zip(PARAMETER_NAMES, result.estimate.values):
        true = getattr(params, name)
        errors[name] = (value - true) / (true if true else FRICTION_SCALE)
    return errors


@pytest.mark.parametrize('name', PARAMETER_SETS, ids=list(PARAMETER_SETS))
def test_estimates_within_one_percent(tmp_path: Path, name: str) -> None:
    params = PARAMETER_SETS[name]
    snapshots, _ = _run(name)
    result = identify_bag(write_run(tmp_path / 'bag', params, snapshots))
    assert result.true_values == {key: getattr(params, key) for key in PARAMETER_NAMES}
    errors = _errors(result, params)
    assert all(abs(error) < 0.01 for error in errors.values()), errors
    assert result.estimate.condition_number < 20.0


@pytest.mark.parametrize('name', PARAMETER_SETS, ids=list(PARAMETER_SETS))
def test_estimates_with_noise_within_five_percent(tmp_path: Path, name: str) -> None:
    """A minute of driving (the scenario four times, 66 s), as the README asks a user to record."""
    params = PARAMETER_SETS[name]
    snapshots, _ = _run(name, repeats=4)
    bag = write_run(tmp_path / 'bag', params, snapshots, rate_noise=RATE_NOISE, torque_noise=TORQUE_NOISE, seed=7)
    errors = _errors(identify_bag(bag), params)
    assert all(abs(error) < 0.05 for error in errors.values()), errors


def test_torques_from_wheel_torque_cmd(tmp_path: Path) -> None:
    params = PARAMETER_SETS['light-friction']
    snapshots, commands = _run('light-friction')
    result = identify_bag(write_run(tmp_path / 'bag', params, snapshots, commands, efforts=False))
    assert result.torque_source == 'wheel_torque_cmd'
    assert all(abs(error) < 0.01 for error in _errors(result, params).values())


def test_odometry_at_a_lower_rate_and_wrapping_encoders(tmp_path: Path) -> None:
    """odom at 20 Hz beside joint_states at 100 Hz: the twist and yaw come from the wheels (2), whose
    angles here wrap to [-pi, pi) as some encoders report them."""
    params = PARAMETER_SETS['small-friction']
    snapshots, _ = _run('small-friction')
    wrapped = [snap._replace(wheel_angles=[(a + np.pi) % (2 * np.pi) - np.pi for a in snap.wheel_angles])
               for snap in snapshots]
    assert max(abs(a) for snap in snapshots for a in snap.wheel_angles) > 10.0
    result = identify_bag(write_run(tmp_path / 'bag', params, wrapped, odom_every=5))
    assert all(abs(error) < 0.01 for error in _errors(result, params).values())


def _simulator_parameters(path: Path) -> BaseParameters:
    """The parameter file as the simulator takes it: /**/simulator, keys and ranges of its declarations."""
    document = yaml.safe_load(path.read_text())
    assert list(document) == ['/**/simulator']
    values = document['/**/simulator']['ros__parameters']
    declared = yaml.safe_load(SIMULATOR_YAML.read_text())['/**/simulator']['ros__parameters']
    specs = {spec.name: spec for spec in PHYSICAL_PARAMETERS}
    assert set(values) <= set(declared) and set(values) == set(specs)
    for key, value in values.items():
        spec = specs[key]
        if spec.kind is list:
            assert spec.check(value) is None, key
        else:
            assert isinstance(value, float) and spec.minimum <= value <= spec.maximum, key
    return BaseParameters.from_mapping(values)


def test_shipped_scenario_parameter_file_reproduces_odometry(tmp_path: Path) -> None:
    """The issue's done checks: within 1 %, and the written file drives the simulator's core along the recorded odom."""
    params = PARAMETER_SETS['default']
    snapshots, _ = _run('default')
    bag = write_run(tmp_path / 'bag', params, snapshots)
    out = tmp_path / 'identified.yaml'
    assert main([str(bag), '--params-file', str(out)]) == 0
    identified = _simulator_parameters(out)
    assert all(abs(getattr(identified, key) / getattr(params, key) - 1.0) < 0.01
               for key in ('base_mass', 'base_inertia', 'wheel_inertia'))
    run = read_series(BagReader(bag))
    odom, joints = run.get('odom'), run.get('joint_states')
    sim = Simulation(identified, PHYSICS_RATE)
    sim.reset((*odom['position'][0], odom['yaw'][0]), odom['twist'][0])
    positions = [odom['position'][0]]
    for effort in joints['effort'][1:]:  # the torque held over the period ending at that stamp
        sim.command(effort.tolist())
        sim.latch()
        for _ in range(PHYSICS_RATE // PUBLISH_RATE):
            sim.step()
        positions.append(sim.snapshot().pose[:2])
    error = np.hypot(*(np.array(positions) - odom['position']).T)
    assert error.max() < 1e-3
    assert 'identified: m_b 11' in format_summary(identify_bag(bag))


@pytest.mark.slow
def test_simulator_node_takes_the_parameter_file(tmp_path: Path, test_node) -> None:
    """The installed simulator started with ``--ros-args --params-file`` holds the identified values."""
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    snapshots, _ = _run('light-friction')
    out = tmp_path / 'identified.yaml'
    assert main([str(write_run(tmp_path / 'bag', PARAMETER_SETS['light-friction'], snapshots)),
                 '--params-file', str(out)]) == 0
    written = yaml.safe_load(out.read_text())['/**/simulator']['ros__parameters']
    namespace = f'identify_{os.getpid()}'  # apart from any other simulator on this domain
    with NodeProcess('omnibase_sim', 'simulator', params={'start_paused': True}, params_file=out,
                     namespace=f'/{namespace}') as simulator:
        client = AsyncParameterClient(test_node, f'/{namespace}/simulator')
        assert client.wait_for_services(timeout_sec=60.0), simulator.output()
        response = call_until_answered(test_node, lambda: client.get_parameters(list(written)))
        assert response is not None, simulator.output()
        assert dict(zip(written, map(parameter_value_to_python, response.values))) == written


def test_json_and_given_geometry(tmp_path: Path, capsys) -> None:
    params = PARAMETER_SETS['heavy-no-friction']
    snapshots, _ = _run('heavy-no-friction')
    bag = write_run(tmp_path / 'bag', params, snapshots, run_parameters=False)
    assert main([str(bag), '--json']) == 1
    assert 'give --wheel-radius and --base-radius' in capsys.readouterr().err
    summary = format_summary(identify_bag(bag, simulated=params))
    assert summary.startswith('  identified: m_b 18') and '(simulated 18, ' in summary
    assert main([str(bag), '--json', '--wheel-radius', '0.05', '--base-radius', '0.2']) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['parameters']['base_mass']['true'] is None
    assert all(abs(document['parameters'][key]['estimate'] / getattr(params, key) - 1.0) < 0.01
               for key in ('base_mass', 'base_inertia', 'wheel_inertia'))
    assert document['fit']['max_position_error'] < 1e-3


@pytest.mark.parametrize('args', [['--wheel-radius', 'nan'], ['--base-radius', '-0.1'], ['--wheel-radius', '1e308'],
                                  ['--window', 'inf'], ['--window', '0']], ids=str)
def test_bad_arguments_end_in_one_line(tmp_path: Path, capsys, args: list[str]) -> None:
    snapshots, _ = _run('default')
    bag = write_run(tmp_path / 'bag', PARAMETER_SETS['default'], snapshots[:50])
    assert main([str(bag), *args]) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('identify: ') and ('geometry' in err or 'window' in err)


def test_not_a_bag_ends_in_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / 'junk.mcap').write_bytes(b'\x89MCAP0\r\n truncated')
    assert main([str(tmp_path / 'junk.mcap'), '--wheel-radius', '0.04', '--base-radius', '0.13']) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('identify: ')


def _refusal(tmp_path: Path, capsys, snapshots, params=PARAMETER_SETS['default'], **options) -> str:
    bag = write_run(tmp_path / 'bag', params, snapshots, **options)
    assert main([str(bag)]) == 1
    captured = capsys.readouterr()
    assert captured.out == '' and captured.err.count('\n') == 1 and captured.err.startswith('identify: ')
    return captured.err


REFUSED_SCENARIOS = {
    'no spin': [{'duration': 2.0, 'linear': [0.4, 0.1]}, {'duration': 2.0, 'linear': [-0.2, 0.4]},
                {'duration': 2.0, 'linear': [0.0, -0.4]}],
    'no translation': [{'duration': 2.0, 'angular': 2.0}, {'duration': 2.0, 'angular': -1.0}, {'duration': 2.0}],
    'no spin while translating': [{'duration': 2.0, 'linear': [0.4, 0.1]}, {'duration': 1.0},
                                  {'duration': 2.0, 'angular': 2.0}, {'duration': 1.0}],
    'no torque': [{'duration': 4.0}],
}


@pytest.mark.parametrize('missing', REFUSED_SCENARIOS, ids=list(REFUSED_SCENARIOS))
def test_motion_missing_is_named(tmp_path: Path, capsys, missing: str) -> None:
    scenario = parse_scenario({'segments': REFUSED_SCENARIOS[missing]}, missing)
    snapshots, _ = closed_loop(PARAMETER_SETS['default'], scenario)
    assert f'identify: {missing}:' in _refusal(tmp_path, capsys, snapshots)


def test_too_short_gap_corrupt_and_torqueless_bags_are_refused(tmp_path: Path, capsys) -> None:
    snapshots, _ = _run('default')
    assert 'too short' in _refusal(tmp_path / 'short', capsys, snapshots[:100])
    assert 'gap of 0.110 s after t = 5.000 s' in _refusal(tmp_path / 'gap', capsys,
                                                         snapshots[:501] + snapshots[511:])
    corrupt = list(snapshots)
    corrupt[300] = corrupt[300]._replace(torque=[0.1, float('nan'), 0.0])
    assert 'joint_states effort is nan at t = 3.000 s' in _refusal(tmp_path / 'nan', capsys, corrupt)
    huge = list(snapshots)
    huge[300] = huge[300]._replace(torque=[0.1, 1e308, 0.0])
    assert 'joint_states effort is 1e+308' in _refusal(tmp_path / 'huge', capsys, huge)
    assert 'no torque: joint_states has no efforts' in _refusal(tmp_path / 'none', capsys, snapshots, efforts=False)


def test_shipped_scenario_stays_within_the_controller_limits() -> None:
    """No saturation: the commanded wheel rates and torques stay below the controller's defaults."""
    snapshots, _ = _run('default')
    rates = np.array([snap.observed.wheel_rates for snap in snapshots])
    torques = np.array([snap.torque for snap in snapshots])
    assert np.abs(rates).max() < 25.0 and np.abs(torques).max() < 1.0
