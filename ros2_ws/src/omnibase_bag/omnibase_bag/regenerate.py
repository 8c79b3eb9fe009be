"""``python -m omnibase_bag.regenerate SCENARIO.yaml ... -o DIR``: record scripted closed loops.

For each scenario file (the scenario player's format) the simulator, the controller and the
scenario player run in lockstep (paced at real time: run flat out, the simulator takes the CPU
the other nodes need to keep up) and the recorder records
them with sim time and zstd chunks into ``DIR/<scenario file name>/``, with the parameters of the
three nodes in ``run_parameters.yaml``.  Each bag is checked (every control period from t = 0 on
every state topic and on cmd_vel, no lockstep timeout logged) and recorded again if it fails.
The nodes run on their own ROS domain on this host only.  ``tests/data/regenerate.sh`` makes the
CI bags with it.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from omnibase_ros.processes import NodeProcess
from omnibase_ros.spinning import call_until_answered, spin_until

from .errors import BagError
from .reader import BagReader
from .run_parameters import write_run_parameters
from .series import read_series

__all__ = ['main', 'record_scenario']

CONTRACT_TOPICS = ('/clock', '/odom', '/energy', '/rolling_forces', '/joint_states', '/cmd_vel',
                   '/wheel_torque_cmd', '/controller_state')
PUBLISH_RATE = 100  # Hz: the simulator's state rate, the control period in lockstep
_ATTEMPTS = 5
_TIMEOUT = 120.0  # s of wall time for discovery and for one scenario
_CALL_ATTEMPTS = 5
_CALL_TIMEOUT = 5.0  # s for one service call
_SETTLE = 3.0  # s for the recorder, the controller and the player to match the simulator's endpoints
SIMULATOR_TOPICS = ('/clock', '/odom', '/energy', '/rolling_forces', '/joint_states')


def _subscribed(node: Any, subscriber: str, topics: Iterable[str]) -> bool:
    return all(any(info.node_name == subscriber for info in node.get_subscriptions_info_by_topic(topic))
               for topic in topics)


def _parameters(node: Any, target: str) -> dict[str, Any]:
    """Every parameter of the node ``target`` (fully qualified name), over its parameter services."""
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=_TIMEOUT):
        raise BagError(f'{target}: its parameter services did not appear')

    def answer(send: Callable[[], Any]) -> Any:
        if (result := call_until_answered(node, send, _CALL_TIMEOUT, _CALL_ATTEMPTS)) is None:
            raise BagError(f'{target}: its parameter services did not answer')
        return result

    names = [name for name in answer(client.list_parameters).result.names if not name.startswith('qos_overrides')]
    values = answer(lambda: client.get_parameters(names)).values
    return {name: parameter_value_to_python(value) for name, value in zip(names, values)}


def _require(condition: bool, what: str, *processes: NodeProcess) -> None:
    if not condition:
        logs = '\n'.join(f'--- {p.command[0]}\n{p.output()[-2000:]}' for p in processes)
        raise BagError(f'{what}\n{logs}')


def _announce_topics(node: Any) -> list[Any]:
    """Subscriptions that put every contract topic in the graph before its publisher exists.

    The recorder subscribes to them at once, so it misses none of the first messages.
    """
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from omnibase_msgs.msg import ControllerState, EnergyState, RollingForces, WheelTorqueCommand
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    types = {'/clock': Clock, '/odom': Odometry, '/energy': EnergyState, '/rolling_forces': RollingForces,
             '/joint_states': JointState, '/cmd_vel': TwistStamped, '/wheel_torque_cmd': WheelTorqueCommand,
             '/controller_state': ControllerState}
    return [node.create_subscription(types[topic], topic, lambda msg: None, 1) for topic in CONTRACT_TOPICS]


def _resume(node: Any, simulator: NodeProcess) -> None:
    from std_srvs.srv import Trigger
    client = node.create_client(Trigger, '/resume')
    try:
        _require(client.wait_for_service(timeout_sec=_TIMEOUT), 'the simulator has no resume service', simulator)
        response = call_until_answered(node, lambda: client.call_async(Trigger.Request()), _CALL_TIMEOUT,
                                       _CALL_ATTEMPTS)
        _require(response is not None and response.success, 'the simulator did not resume', simulator)
    finally:
        node.destroy_client(client)


def _run_once(node: Any, scenario: Path, output: Path) -> dict[str, dict[str, Any]]:
    """One recording; the parameters of its nodes.

    Order: the recorder (subscribed to every contract topic before anything publishes), the
    controller, the scenario player, then the simulator, paused; once its topics are in the graph,
    time for everyone to match its endpoints, and it is resumed: its first state (t = 0) reaches
    the recorder and the controller alike.
    """
    recorder = NodeProcess('omnibase_bag', 'recorder', params={
        'output': str(output), 'use_sim_time': True, 'compression': 'zstd'})
    started = [recorder]
    try:
        _require(spin_until(node, lambda: _subscribed(node, 'recorder', CONTRACT_TOPICS), _TIMEOUT),
                 'the recorder did not subscribe to the contract topics', recorder)
        controller = NodeProcess('omnibase_control', 'controller', params={
            'lockstep': True, 'cmd_vel_type': 'twist_stamped'})
        started.append(controller)
        _require(spin_until(node, lambda: _subscribed(node, 'controller', ('/cmd_vel', '/joint_states', '/odom')),
                            _TIMEOUT),
                 'the controller did not come up', controller)
        player = NodeProcess('omnibase_control', 'scenario_player', params={
            'scenario': str(scenario), 'lockstep': True, 'start_time': 0.0, 'rate': float(PUBLISH_RATE)})
        started.append(player)
        _require(spin_until(node, lambda: _subscribed(node, 'scenario_player', ('/clock',))
                             and node.count_publishers('/cmd_vel'), _TIMEOUT),
                 'the scenario player did not come up', player)
        parameters = {'controller': _parameters(node, '/controller'),
                      'scenario_player': _parameters(node, '/scenario_player')}
        simulator = NodeProcess('omnibase_sim', 'simulator', params={
            'lockstep': True, 'real_time_factor': 1.0, 'publish_rate': PUBLISH_RATE, 'start_paused': True})
        started.append(simulator)
        parameters['simulator'] = _parameters(node, '/simulator')
        _require(spin_until(node, lambda: all(node.count_publishers(t) for t in SIMULATOR_TOPICS), _TIMEOUT),
                 'the simulator did not come up', simulator)
        time.sleep(_SETTLE)
        _resume(node, simulator)
        _require(player.wait(_TIMEOUT) == 0, 'the scenario player did not finish', player, controller, simulator)
        simulator.stop()
    finally:
        for process in reversed(started):
            process.stop()
    return parameters


def _check(output: Path) -> None:
    """Every control period from t = 0 to the last command on the state, command and torque topics.

    A lockstep timeout (a command that did not come in time, a state the recorder missed) leaves
    a gap in these stamps; a controller that came up too late answers t = 0 with a zero command.
    After the last command the player is gone and the loop times out: that part is not checked.
    """
    run = read_series(BagReader(output))
    if run.missing:
        raise BagError(f"{output}: no {', '.join(run.missing)}")
    if np.any(run.get('cmd_vel')['twist'][0]) and not np.any(run.get('controller_state')['command'][0]):
        raise BagError(f'{output}: the controller answered t = 0 without the first command or pose')
    period = 10**9 // PUBLISH_RATE
    end = int(run.get('cmd_vel').stamp_ns.max())
    expected = np.arange(0, end + 1, period)
    for name in ('odom', 'joint_states', 'energy', 'rolling_forces', 'cmd_vel', 'wheel_torque_cmd',
                 'controller_state'):
        stamps = np.unique(run.get(name).stamp_ns)
        if not np.array_equal(stamps[stamps <= end], expected):
            raise BagError(f'{output}: {name} lacks control periods between t = 0 and the last command')


def record_scenario(node: Any, scenario: Path, output: Path) -> Path:
    """Record ``scenario`` into the bag directory ``output`` (replaced), checked; return it."""
    failures = []
    for _ in range(_ATTEMPTS):
        if output.exists():
            if not (output / 'metadata.yaml').exists():
                raise BagError(f'{output}: exists and is not a bag; not replacing it')
            shutil.rmtree(output)
        parameters = _run_once(node, scenario, output)
        parameters['scenario_player']['scenario'] = os.path.relpath(scenario, output)
        try:
            _check(output)
        except BagError as error:
            failures.append(str(error))
            print(f'regenerate: {error}; recording again', file=sys.stderr)
            continue
        write_run_parameters(output, parameters, f'Parameters of the nodes that recorded this bag, by\n'
                             f'python -m omnibase_bag.regenerate {scenario.name}')
        return output
    raise BagError(f'{scenario}: no good recording in {_ATTEMPTS} attempts: ' + '; '.join(failures))


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m omnibase_bag.regenerate``."""
    parser = argparse.ArgumentParser(prog='python -m omnibase_bag.regenerate', description=__doc__.splitlines()[0])
    parser.add_argument('scenarios', nargs='+', type=Path, help='scenario files (.yaml)')
    parser.add_argument('-o', '--output', type=Path, required=True, help='directory of the bag directories')
    parser.add_argument('--domain-id', type=int, default=101 + os.getpid() % 100,
                        help='ROS domain of the recording (default: 101-200, from the process id; the '
                        'test sessions use 1-100)')
    args = parser.parse_args(argv)
    os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    rclpy.init()
    node = rclpy.create_node('regenerate')
    announcers = _announce_topics(node)
    try:
        for scenario in args.scenarios:
            bag = record_scenario(node, scenario.resolve(), args.output / scenario.stem)
            size = sum(path.stat().st_size for path in bag.iterdir())
            print(f'{bag}: {BagReader(bag).message_count} messages, {size / 1e6:.2f} MB')
    except BagError as error:
        print(f'regenerate: {error}', file=sys.stderr)
        return 1
    finally:
        for subscription in announcers:
            node.destroy_subscription(subscription)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
