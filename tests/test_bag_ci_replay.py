"""The CI bags of tests/data, replayed (a) offline through the model and the control law and (b) through
the live simulator and controller in lockstep.

Each bag is a scripted scenario recorded by ``tests/data/regenerate.sh`` (simulator, controller and
scenario player in lockstep), with the nodes' parameters in ``run_parameters.yaml``.

(a) The model's midpoint integrator, stepped with the torques the simulator applied, reproduces the
    recorded odometry within 1e-9 (m, rad, m/s); the PID law on the recorded references reproduces
    the recorded torques within 1e-12 N m. Invariants: the energy balance of the passive integrator
    holds to 1e-9 J, H equals the model's kinetic energy of the recorded twist, the wheel rates are
    E eta (perfect rolling), and V falls over the final stop.
(b) A fresh simulator and controller in lockstep, driven by the recorded cmd_vel through
    ``replay`` in lockstep, publish odometry equal bit for bit (every float's bits, the frames, the
    stamp) to the recorded one, up to one control period after the last recorded command.
    (Serialized bytes are not compared: CDR padding bytes are not initialised.)
"""
from __future__ import annotations

import itertools
import os
import struct
from pathlib import Path

import numpy as np
import pytest

from ros_harness import NodeProcess, call_until_answered, executable, spin_until

pytest.importorskip('rclpy')

DATA = Path(__file__).resolve().parent / 'data'
BAGS = sorted(path.parent for path in DATA.glob('*/metadata.yaml'))
POSITION_TOLERANCE = 1e-9  # m, rad, m/s: the offline model against the recording
TORQUE_TOLERANCE = 1e-12  # N m: the offline PID law against the recording
ENERGY_TOLERANCE = 1e-9  # J: passivity of the midpoint integrator, (H - H0) - (supplied - dissipated)
_names = itertools.count()


def _load(bag: Path):
    from omnibase_bag.reader import BagReader
    from omnibase_bag.run_parameters import read_run_parameters
    from omnibase_bag.series import read_series
    reader = BagReader(bag)
    return reader, read_series(reader), read_run_parameters(bag)


def _base_parameters(values: dict):
    from omnibase_model import BaseParameters
    return BaseParameters.from_mapping({name: values[name] for name in (
        'wheel_radius', 'base_radius', 'base_mass', 'base_inertia', 'wheel_inertia', 'wheel_friction')})


def test_the_ci_bags_exist_and_are_small() -> None:
    assert len(BAGS) >= 3, f'no CI bags in {DATA}; run tests/data/regenerate.sh'
    for bag in BAGS:
        assert sum(path.stat().st_size for path in bag.iterdir()) < 1_000_000, bag


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_offline_model_reproduces_the_recorded_odometry(bag: Path) -> None:
    from omnibase_bag.offline import replay_model
    _, run, parameters = _load(bag)
    sim = parameters['simulator']
    replay = replay_model(run, _base_parameters(sim), sim['physics_rate'], sim['publish_rate'])
    assert len(replay.t) == len(run.get('odom')) > 200
    assert replay.max_position_error <= POSITION_TOLERANCE
    assert replay.max_yaw_error <= POSITION_TOLERANCE
    assert replay.max_twist_error <= POSITION_TOLERANCE
    assert np.max(np.abs(run.get('odom')['twist'])) > 0.1, 'the base did not move: nothing was tested'


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_offline_control_law_reproduces_the_recorded_torques(bag: Path) -> None:
    from omnibase_bag.offline import replay_pid
    from omnibase_model.pid import PidGains
    _, run, parameters = _load(bag)
    ctl = parameters['controller']
    replay = replay_pid(run, PidGains(kp=ctl['kp'], ki=ctl['ki'], kd=ctl['kd']), ctl['max_wheel_torque'],
                        ctl['anti_windup'], ctl['derivative_time_constant'], 1.0 / ctl['control_rate'])
    assert replay.max_torque_error <= TORQUE_TOLERANCE
    assert np.max(np.abs(replay.torque)) > 0.05, 'no torque: nothing was tested'


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_the_ci_bags_torques_come_out_bit_for_bit(bag) -> None:
    """The recorded cmd_vel, joint states and odom yaw of each CI bag, fed as the lockstep node feeds them
    (commands stamped <= the state, dt from the state stamps, the first 1 / control_rate), give the recorded
    wheel torques in every bit (the live replay below checks the same end to end)."""
    from omnibase_control.velocity_commands import VelocityCommand
    from omnibase_control.controller_parameters import base_parameters, command_limits, pid_gains
    from omnibase_control.wheel_controller import WheelController
    _, run, parameters = _load(bag)
    values = parameters['controller']
    controller = WheelController(
        base_parameters(values), pid_gains(values), limits=command_limits(values),
        torque_limit=values['max_wheel_torque'], anti_windup=values['anti_windup'],
        derivative_time_constant=values['derivative_time_constant'], command_timeout=values['cmd_vel_timeout'],
        reject_linear_velocity=values['reject_linear_velocity'],
        reject_angular_velocity=values['reject_angular_velocity'])
    commands, joints, odom, torques = (run.get(name) for name in ('cmd_vel', 'joint_states', 'odom',
                                                                   'wheel_torque_cmd'))
    yaw = dict(zip(odom.stamp_ns.tolist(), odom['yaw'].tolist()))
    recorded: dict[int, list[float]] = {}
    for stamp, torque in zip(torques.stamp_ns.tolist(), torques['torque'].tolist()):
        recorded.setdefault(stamp, torque)  # the first: the node's shutdown zero repeats the last stamp
    pending = list(zip(commands.stamp_ns.tolist(), commands['twist'].tolist(), commands['fixed_frame'].tolist()))
    previous, compared = None, 0
    for stamp, rates in zip(joints.stamp_ns.tolist(), joints['velocity'].tolist()):
        while pending and pending[0][0] <= stamp:
            command_stamp, twist, fixed = pending.pop(0)
            assert controller.submit(VelocityCommand(command_stamp, 'odom' if fixed else 'base_link',
                                                     tuple(twist)), stamp) is None
        dt = 1.0 / values['control_rate'] if previous is None else (stamp - previous) * 1e-9
        previous = stamp
        step = controller.step(rates, stamp, yaw.get(stamp), dt)
        assert np.asarray(step.pid.torque).tobytes() == np.asarray(recorded[stamp]).tobytes(), stamp
        compared += 1
    assert compared == len(recorded) > 200


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_invariants_hold_along_the_recording(bag: Path) -> None:
    from omnibase_model import chassis_to_wheel_rates, chassis_to_world, mass_matrix
    _, run, parameters = _load(bag)
    params = _base_parameters(parameters['simulator'])
    odom, energy, joints, state = (run.get(n) for n in ('odom', 'energy', 'joint_states', 'controller_state'))
    hamiltonian, supplied, dissipated = (energy[name] for name in ('hamiltonian', 'supplied_energy',
                                                                   'dissipated_energy'))
    balance = (hamiltonian - hamiltonian[0]) - ((supplied - supplied[0]) - (dissipated - dissipated[0]))
    assert np.max(np.abs(balance)) <= ENERGY_TOLERANCE  # passivity, Sec. III-D
    mass = mass_matrix(params)
    for k in range(len(odom)):
        qdot = chassis_to_world(odom['yaw'][k], odom['twist'][k])  # (1)
        assert energy['hamiltonian'][k] == pytest.approx(0.5 * qdot @ mass @ qdot, rel=1e-9, abs=1e-15)  # (19)
        assert joints['velocity'][k] == pytest.approx(chassis_to_wheel_rates(params, odom['twist'][k]),
                                                      abs=1e-9)  # Omega_r = E eta, (1)-(3)
    # over the final stop (zero command from the last command change on) V falls
    commands = run.get('cmd_vel')
    moving = np.nonzero(np.any(commands['twist'] != 0.0, axis=1))[0]
    stop_start = commands.t[moving[-1] + 1]
    in_stop = (state.t >= stop_start) & (state.t <= commands.t.max())
    lyapunov = state['lyapunov'][in_stop]
    assert len(lyapunov) >= 40 and lyapunov[-1] < 0.5 * lyapunov[0]


def _wait_graph(node, timeout: float = 60.0, **expected: tuple[str, ...]) -> bool:
    """Until each named node has the subscriptions listed for it (keyword: node name)."""
    def ready() -> bool:
        return all(any(info.node_name == name for info in node.get_subscriptions_info_by_topic(topic))
                   for name, topics in expected.items() for topic in topics)
    return spin_until(node, ready, timeout)


def _matched_on_both_sides(node, simulator: NodeProcess, controller: NodeProcess) -> bool:
    """Until the simulator has matched its peers (the replay's /clock, the controller's state and odom
    subscriptions and this test's, the controller's torque command) and the controller its (the
    simulator's odom, the replay's stamped cmd_vel), as their lockstep log lines say: the first state
    then reaches every reader and the controller's first answer waits for its odom and command."""
    from omnibase_control.controller_node import ODOM_MATCHED
    from omnibase_sim.simulator_node import peers_matched

    def matched() -> bool:
        return (peers_matched(simulator.output(), (1, 1, 2, 1))
                and ODOM_MATCHED.format(1) in controller.output()
                and 'lockstep: 1 stamped cmd_vel publisher(s)' in controller.output())
    return spin_until(node, matched, 60.0)


def _resume(node, namespace: str) -> None:
    from std_srvs.srv import Trigger
    client = node.create_client(Trigger, f'{namespace}/resume')
    try:
        assert client.wait_for_service(timeout_sec=60.0), 'no resume service'
        response = call_until_answered(node, lambda: client.call_async(Trigger.Request()))
        assert response is not None and response.success, 'the simulator did not resume'
    finally:
        node.destroy_client(client)


def _odometry_bits(msg) -> tuple[str, str, bytes]:
    """Frames and the bits of every float of an Odometry message."""
    pose, twist = msg.pose.pose, msg.twist.twist
    floats = [pose.position.x, pose.position.y, pose.position.z, pose.orientation.x, pose.orientation.y,
              pose.orientation.z, pose.orientation.w, *msg.pose.covariance, twist.linear.x, twist.linear.y,
              twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z, *msg.twist.covariance]
    return msg.header.frame_id, msg.child_frame_id, struct.pack(f'<{len(floats)}d', *floats)


class _LiveRun:
    """What one live run produced: odometry bits by stamp, the controller's first command, the logs."""

    def __init__(self) -> None:
        self.odometry: dict[int, tuple] = {}
        self.first_command: tuple[float, float, float] | None = None
        self.logs = ''

    def on_odometry(self, msg) -> None:
        from omnibase_ros.conversions import time_to_ns
        self.odometry.setdefault(time_to_ns(msg.header.stamp), _odometry_bits(msg))

    def on_controller_state(self, msg) -> None:
        if self.first_command is None:
            self.first_command = (msg.command.linear.x, msg.command.linear.y, msg.command.angular.z)


def _live_run(test_node, bag: Path, namespace: str, end: int) -> _LiveRun:
    """One lockstep run of a fresh simulator and controller driven by the replayed cmd_vel."""
    from nav_msgs.msg import Odometry
    from omnibase_msgs.msg import ControllerState
    from rclpy.qos import QoSProfile
    params_file = bag / 'run_parameters.yaml'
    run = _LiveRun()
    subscriptions = [
        test_node.create_subscription(Odometry, f'{namespace}/odom', run.on_odometry, QoSProfile(depth=10_000)),
        test_node.create_subscription(ControllerState, f'{namespace}/controller_state', run.on_controller_state,
                                      QoSProfile(depth=10_000))]
    replay = NodeProcess('omnibase_bag', 'replay', args=[str(bag)], remaps={'/cmd_vel': f'{namespace}/cmd_vel'},
                         params={'topics': '/cmd_vel', 'lockstep': True})
    processes = [replay]
    try:
        simulator = NodeProcess('omnibase_sim', 'simulator', namespace=namespace, params_file=params_file)
        processes.append(simulator)
        controller = NodeProcess('omnibase_control', 'controller', namespace=namespace, params_file=params_file)
        processes.append(controller)
        # the simulator was recorded started paused (its run parameters say so): resume it once every
        # peer is matched on both sides, so that its first state reaches the controller
        assert _wait_graph(test_node, replay=('/clock',), controller=(
            f'{namespace}/joint_states', f'{namespace}/odom', f'{namespace}/cmd_vel')), replay.output() + controller.output()
        assert _matched_on_both_sides(test_node, simulator, controller), simulator.output() + controller.output()
        _resume(test_node, namespace)
        finished = spin_until(test_node, lambda: max(run.odometry, default=-1) >= end, 120.0)
        run.logs = simulator.output() + controller.output() + replay.output()
        assert finished, run.logs
    finally:
        for process in reversed(processes):
            process.stop()
        for subscription in subscriptions:
            test_node.destroy_subscription(subscription)
    return run


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
@pytest.mark.slow  # starts processes
def test_live_lockstep_replay_reproduces_the_odometry_bit_for_bit(test_node, bag: Path) -> None:
    for package, name in (('omnibase_sim', 'simulator'), ('omnibase_control', 'controller')):
        if not executable(package, name).exists():
            pytest.skip(f'{package} {name} is not installed')
    reader, run, parameters = _load(bag)
    period = 10**9 // parameters['simulator']['publish_rate']
    end = int(run.get('cmd_vel').stamp_ns.max()) + period  # the last command's effect
    recorded = {}
    from omnibase_bag.message_types import decode
    from omnibase_ros.conversions import time_to_ns
    for message in reader.messages(['/odom']):
        odometry = decode(message)
        recorded.setdefault(time_to_ns(odometry.header.stamp), _odometry_bits(odometry))
    expected = {stamp: data for stamp, data in recorded.items() if stamp <= end}
    assert sorted(expected) == list(range(0, end + 1, period))
    assert any(run.get('controller_state')['command'][0]), 'the recording starts with a zero command: regenerate it'
    live = _live_run(test_node, bag, f'/ci_replay{os.getpid()}_{next(_names)}', end)
    differing = [stamp for stamp, data in expected.items() if live.odometry.get(stamp) != data]
    assert not differing, (f'{len(differing)} of {len(expected)} odometry messages differ, the first at '
                           f'{differing[0] * 1e-9:.3f} s (first command {live.first_command})\n{live.logs[-3000:]}')
