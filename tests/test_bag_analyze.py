"""analyze: figures and metrics of a bag whose values are built so that the metrics are known."""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest

from ros_harness import executable

pytest.importorskip('rclpy')

RATE = 100  # Hz of the state topics
N = 300
COMMAND = (0.2, -0.1, 0.5)
ERRORS = (0.01, 0.0, -0.02)  # the measured twist alternates command +- these
V_JUMP = 0.003  # J, the one increase of V, at sample 123
RESIDUAL_STEP = 1e-12  # J per sample of (H - H0) - (supplied - dissipated)
GAP = 0.5  # s, a hole in /chatter


def _ns(k: int) -> int:
    return 10**9 + k * 10**9 // RATE


def _write_run(directory: Path, topics: set[str]) -> None:
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from omnibase_bag.definitions import DefinitionSource
    from omnibase_bag.writer import BagWriter
    from omnibase_msgs.msg import ControllerState, EnergyState, RollingForces, WheelTorqueCommand
    from omnibase_ros.conversions import time_from_ns, yaw_to_quaternion
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    definitions = DefinitionSource()
    with BagWriter(directory) as bag:
        channels = {}
        for name, msg_type in (('odom', Odometry), ('cmd_vel', TwistStamped), ('energy', EnergyState),
                               ('controller_state', ControllerState), ('rolling_forces', RollingForces),
                               ('wheel_torque_cmd', WheelTorqueCommand), ('joint_states', JointState),
                               ('chatter', String)):
            if name in topics:
                type_name = f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"
                channels[name] = bag.add_topic(f'/robot/{name}', type_name, definitions.definition(type_name))

        def write(name: str, k: int, msg) -> None:
            if name in channels:
                if hasattr(msg, 'header'):
                    msg.header.stamp = time_from_ns(_ns(k))
                bag.write(channels[name], _ns(k), serialize_message(msg), _ns(k))

        v = 1.0
        for k in range(N):
            sign = 1.0 if k % 2 else -1.0
            odom = Odometry()
            odom.pose.pose.position.x, odom.pose.pose.position.y = math.cos(k / N), math.sin(k / N)
            odom.pose.pose.orientation = yaw_to_quaternion(0.01 * k)
            odom.twist.twist.linear.x = COMMAND[0] + sign * ERRORS[0]
            odom.twist.twist.linear.y = COMMAND[1] + sign * ERRORS[1]
            odom.twist.twist.angular.z = COMMAND[2] + sign * ERRORS[2]
            write('odom', k, odom)
            if k % 10 == 0:
                command = TwistStamped()
                command.twist.linear.x, command.twist.linear.y, command.twist.angular.z = COMMAND
                write('cmd_vel', k, command)
            hamiltonian = 0.5 + 0.001 * k
            write('energy', k, EnergyState(hamiltonian=hamiltonian, supplied_energy=0.002 * k,
                                           dissipated_energy=0.001 * k - RESIDUAL_STEP * k,
                                           balance_residual=RESIDUAL_STEP * k))
            v += V_JUMP if k == 123 else -0.001
            write('controller_state', k, ControllerState(lyapunov=v, torque=[0.1, 0.2, 0.3]))
            write('rolling_forces', k, RollingForces(traction_force=[1.0, -1.0, 0.5 * sign]))
            write('wheel_torque_cmd', k, WheelTorqueCommand(torque=[0.1, 0.2, 0.3]))
            write('joint_states', k, JointState(velocity=[1.0, 2.0, 3.0], effort=[0.1, 0.2, 0.3]))
            if k < 100 or k >= 100 + GAP * RATE:
                write('chatter', k, String(data='x'))


ALL = {'odom', 'cmd_vel', 'energy', 'controller_state', 'rolling_forces', 'wheel_torque_cmd', 'joint_states',
       'chatter'}


def _analyze(bag: Path, output: Path, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable('omnibase_bag', 'analyze')), str(bag), '-o', str(output), *options],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow  # starts processes
def test_metrics_and_figures_of_a_complete_run(tmp_path: Path) -> None:
    _write_run(tmp_path / 'run', ALL)
    result = _analyze(tmp_path / 'run', tmp_path / 'out')
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    tracking = metrics['velocity_tracking']
    for axis, error in zip(('vx', 'vy', 'wz'), ERRORS):
        assert tracking[f'rms_{axis}'] == pytest.approx(abs(error), abs=1e-12)
    assert tracking['samples'] == N
    balance = metrics['energy_balance']
    assert balance['max_abs_residual'] == pytest.approx(RESIDUAL_STEP * (N - 1), rel=1e-3)
    assert balance['max_abs_reported_residual'] == pytest.approx(RESIDUAL_STEP * (N - 1))
    lyapunov = metrics['lyapunov']
    assert lyapunov['max_increase'] == pytest.approx(V_JUMP) and lyapunov['increases'] == 1
    assert lyapunov['at_time'] == pytest.approx(_ns(123) * 1e-9)
    assert lyapunov['max_increase_zero_command'] is None  # the command is never zero here
    chatter = metrics['topics']['/robot/chatter']
    assert chatter['count'] == N - GAP * RATE
    assert chatter['largest_gap'] == pytest.approx(GAP + 1 / RATE)
    assert chatter['median_period'] == pytest.approx(1 / RATE)
    assert metrics['topics']['/robot/odom']['count'] == N and metrics['missing_topics'] == []
    for name in ('path', 'velocity', 'torques', 'energy', 'lyapunov', 'rolling_forces'):
        png = Path(metrics['figures'][name])
        assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 10_000


def test_metrics_read_back_as_named_results(tmp_path: Path) -> None:
    """metrics.json keeps its keys, and RunMetrics reads it back field for field."""
    from omnibase_bag.metrics import RunMetrics
    _write_run(tmp_path / 'run', ALL)
    assert _analyze(tmp_path / 'run', tmp_path / 'out').returncode == 0
    path = tmp_path / 'out' / 'metrics.json'
    document = json.loads(path.read_text())
    assert list(document) == ['velocity_tracking', 'energy_balance', 'lyapunov', 'topics', 'missing_topics', 'bag',
                              'figures', 'odometry_drift']
    assert document['odometry_drift'] is None  # no ground truth beside the odometry
    assert list(document['velocity_tracking']) == ['rms_vx', 'rms_vy', 'rms_wz', 'samples']
    assert list(document['lyapunov']) == ['max_increase', 'at_time', 'increases', 'max_increase_zero_command']
    metrics = RunMetrics.read(path)
    assert metrics.to_json() == document
    assert metrics.velocity_tracking.rms_vx == document['velocity_tracking']['rms_vx']
    assert metrics.energy_balance.max_abs_residual == document['energy_balance']['max_abs_residual']
    assert metrics.lyapunov.increases == 1 and metrics.topics['/robot/odom'].count == N
    assert metrics.missing_topics == () and metrics.figures == document['figures']


@pytest.mark.parametrize('namespace', ['robot', '/robot', '/robot/'])
@pytest.mark.slow  # starts processes
def test_a_namespace_is_found_with_or_without_its_slashes(tmp_path: Path, namespace: str) -> None:
    _write_run(tmp_path / 'run', {'odom', 'cmd_vel'})
    result = _analyze(tmp_path / 'run', tmp_path / 'out', '--namespace', namespace)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert metrics['velocity_tracking']['samples'] == N


@pytest.mark.slow  # starts processes
def test_missing_topics_are_named_and_their_parts_skipped(tmp_path: Path) -> None:
    _write_run(tmp_path / 'odom_only', {'odom'})
    result = _analyze(tmp_path / 'odom_only', tmp_path / 'out')
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert set(metrics['missing_topics']) == ALL - {'odom', 'chatter'}
    assert metrics['velocity_tracking'] is None and metrics['energy_balance'] is None and metrics['lyapunov'] is None
    assert metrics['figures']['energy'] == 'missing: energy'
    assert Path(metrics['figures']['path']).exists()
    assert 'cmd_vel' in result.stderr and 'energy' in result.stderr


@pytest.mark.slow  # starts processes
def test_fixed_frame_commands_are_compared_in_the_chassis_frame(tmp_path: Path) -> None:
    """A base turning while it follows an odom-frame velocity exactly: eta = R(yaw) qdot*, zero error.

    Then a zero command, with V falling except for one rise of V_JUMP: the largest rise at rest.
    """
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from omnibase_bag.definitions import DefinitionSource
    from omnibase_bag.writer import BagWriter
    from omnibase_msgs.msg import ControllerState
    from omnibase_ros.conversions import time_from_ns, yaw_to_quaternion
    from rclpy.serialization import serialize_message
    qdot = (0.3, -0.2, 0.8)
    definitions = DefinitionSource()
    with BagWriter(tmp_path / 'fixed') as bag:
        channels = {name: bag.add_topic(f'/{name}', type_name, definitions.definition(type_name)) for name, type_name in (
            ('odom', 'nav_msgs/msg/Odometry'), ('cmd_vel', 'geometry_msgs/msg/TwistStamped'),
            ('controller_state', 'omnibase_msgs/msg/ControllerState'))}

        def write(name: str, k: int, msg) -> None:
            msg.header.stamp = time_from_ns(_ns(k))
            bag.write(channels[name], _ns(k), serialize_message(msg), _ns(k))

        v = 1.0
        for k in range(N):
            moving = k < N // 2
            yaw = qdot[2] * k / RATE
            odom = Odometry()
            odom.pose.pose.orientation = yaw_to_quaternion(yaw)
            if moving:  # eta = R(yaw) qdot, written out (1)
                odom.twist.twist.linear.x = math.cos(yaw) * qdot[0] + math.sin(yaw) * qdot[1]
                odom.twist.twist.linear.y = -math.sin(yaw) * qdot[0] + math.cos(yaw) * qdot[1]
                odom.twist.twist.angular.z = qdot[2]
            write('odom', k, odom)
            command = TwistStamped()
            command.header.frame_id = 'robot1/odom'
            if moving:
                command.twist.linear.x, command.twist.linear.y, command.twist.angular.z = qdot
            write('cmd_vel', k, command)
            v += V_JUMP if k == N // 2 + 20 else (0.5 if moving else -0.001)
            write('controller_state', k, ControllerState(lyapunov=v))
    result = _analyze(tmp_path / 'fixed', tmp_path / 'out')
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    for axis in ('vx', 'vy', 'wz'):
        assert metrics['velocity_tracking'][f'rms_{axis}'] == pytest.approx(0.0, abs=1e-12)
    assert metrics['lyapunov']['max_increase'] == pytest.approx(0.5)
    assert metrics['lyapunov']['max_increase_zero_command'] == pytest.approx(V_JUMP)


def test_until_takes_the_samples_stamped_up_to_it_and_keeps_the_bag_counts(tmp_path: Path) -> None:
    from omnibase_bag.analyze import analyze
    _write_run(tmp_path / 'run', ALL)
    after_jump = analyze(tmp_path / 'run', tmp_path / 'after', until_ns=_ns(150))
    assert after_jump.velocity_tracking.samples == 151
    assert after_jump.lyapunov.increases == 1 and after_jump.lyapunov.at_time == pytest.approx(_ns(123) * 1e-9)
    assert after_jump.energy_balance.max_abs_reported_residual == pytest.approx(RESIDUAL_STEP * 150)
    assert after_jump.topics['/robot/odom'].count == N  # the bag's own counts
    before_jump = analyze(tmp_path / 'run', tmp_path / 'before', until_ns=_ns(100))
    assert before_jump.lyapunov.increases == 0 and before_jump.velocity_tracking.samples == 101
    nothing = analyze(tmp_path / 'run', tmp_path / 'nothing', until_ns=_ns(0) - 1)
    assert set(nothing.missing_topics) == ALL - {'chatter'} and nothing.velocity_tracking is None


@pytest.mark.parametrize('value', ['nan', '-1', 'inf', '1e308', 'six', ''])
def test_until_refuses_what_is_not_a_stamp(tmp_path: Path, value: str, capsys) -> None:
    from omnibase_bag.analyze import main
    with pytest.raises(SystemExit) as exit_status:
        main([str(tmp_path / 'missing'), '--until', value])
    assert exit_status.value.code == 2
    assert 'is not a stamp in seconds in [0, 1e9]' in capsys.readouterr().err


def test_a_wheel_odometry_beside_the_ground_truth_gets_its_drift(tmp_path: Path) -> None:
    """odom (a wheel odometry) and ground_truth/odom in one bag: both read (the longer name wins, not 'several
    odom topics'), the drift at the shared stamps is the offset built in, and tracking is judged on the truth."""
    from nav_msgs.msg import Odometry
    from geometry_msgs.msg import TwistStamped
    from omnibase_bag.analyze import analyze
    from omnibase_bag.definitions import DefinitionSource
    from omnibase_bag.writer import BagWriter
    from omnibase_ros.conversions import time_from_ns, yaw_to_quaternion
    from rclpy.serialization import serialize_message
    definitions = DefinitionSource()
    with BagWriter(tmp_path / 'drift') as bag:
        channels = {name: bag.add_topic(name, type_name, definitions.definition(type_name)) for name, type_name in (
            ('/odom', 'nav_msgs/msg/Odometry'), ('/ground_truth/odom', 'nav_msgs/msg/Odometry'),
            ('/cmd_vel', 'geometry_msgs/msg/TwistStamped'))}
        for k in range(101):
            for name, drift in (('/odom', 0.001 * k), ('/ground_truth/odom', 0.0)):
                odom = Odometry()
                odom.header.stamp = time_from_ns(_ns(k))
                odom.pose.pose.position.x = 0.01 * k + drift
                odom.pose.pose.orientation = yaw_to_quaternion(0.02 * k + 0.5 * drift)
                odom.twist.twist.linear.x = 0.3 + (0.0 if name == '/ground_truth/odom' else 1.0)  # truth tracks
                bag.write(channels[name], _ns(k), serialize_message(odom), _ns(k))
            command = TwistStamped()
            command.header.stamp, command.twist.linear.x = time_from_ns(_ns(k)), 0.3
            bag.write(channels['/cmd_vel'], _ns(k), serialize_message(command), _ns(k))
    metrics = analyze(tmp_path / 'drift', tmp_path / 'analysis')
    drift = metrics.odometry_drift
    assert drift.samples == 101
    assert drift.max_position_error == pytest.approx(0.1) and drift.final_position_error == pytest.approx(0.1)
    assert drift.max_yaw_error == pytest.approx(0.05) and drift.final_yaw_error == pytest.approx(0.05)
    assert metrics.velocity_tracking.rms_vx == pytest.approx(0.0, abs=1e-12)  # on the truth
    assert 'ground_truth/odom' not in metrics.missing_topics
    document = json.loads((tmp_path / 'analysis' / 'metrics.json').read_text())
    assert document['odometry_drift']['max_position_error'] == pytest.approx(0.1)


def test_a_run_with_array_torques_takes_the_commanded_torques_from_the_controller_state(tmp_path: Path) -> None:
    """torque_output float64_array records no stamped wheel_torque_cmd: the torque series is then the
    controller_state's (stamped), and the run is not reported as lacking it."""
    from omnibase_bag.reader import BagReader
    from omnibase_bag.series import read_series
    _write_run(tmp_path / 'run', ALL - {'wheel_torque_cmd'})
    run = read_series(BagReader(tmp_path / 'run'))
    torques = run.get('wheel_torque_cmd')
    assert 'wheel_torque_cmd' not in run.missing and len(torques) == N
    assert list(torques.stamp_ns) == [_ns(k) for k in range(N)]
    assert torques['torque'].tolist() == [[0.1, 0.2, 0.3]] * N
    _write_run(tmp_path / 'bare', ALL - {'wheel_torque_cmd', 'controller_state'})
    assert 'wheel_torque_cmd' in read_series(BagReader(tmp_path / 'bare')).missing
