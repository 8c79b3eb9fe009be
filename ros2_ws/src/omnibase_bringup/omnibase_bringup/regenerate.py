"""``python -m omnibase_bringup.regenerate SCENARIO.yaml ... -o DIR``: record scripted closed loops.

For each scenario file (the scenario player's format) the simulator, the controller and the
scenario player run in lockstep, one process each (paced at real time: run flat out, the
simulator takes the CPU the other nodes need to keep up), and the recorder records them with sim
time and zstd chunks into ``DIR/<scenario file name>/``, with the parameters of the three nodes
in ``run_parameters.yaml``; the run is :class:`~omnibase_bringup.orchestration.ClosedLoopRun`, as
the demo's.  Each bag is checked (every control period from t = 0 on every state topic and on
cmd_vel, no lockstep timeout logged) and recorded again if it fails.  The nodes run on their own
ROS domain on this host only.  ``tests/data/regenerate.sh`` makes the CI bags with it.  Bad
arguments (an unknown or unreadable scenario, an output directory that cannot be written, a
non-bag in the way) end at once, before any node starts, in one line naming them.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from omnibase_bag.errors import BagError
from omnibase_bag.reader import BagReader
from omnibase_bag.run_parameters import write_run_parameters
from omnibase_bag.series import read_series
from omnibase_control.scenario import ScenarioError
from omnibase_ros.contract import CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, STATE_TOPICS, WHEEL_TORQUE_CMD_TOPIC
from omnibase_ros.spinning import call_until_answered

from .cli import OneLineParser
from .orchestration import (CONTROLLER, PLAYER, RECORDER, SIMULATOR, STARTUP_TIMEOUT, ClosedLoopRun,
                            checked_scenario, node_parameters, private_domain)

__all__ = ['main', 'record_scenario']

PUBLISH_RATE = 100  # Hz: the simulator's state rate, the control period in lockstep
EXTRA_PARAMETERS = {RECORDER: {'compression': 'zstd'}, CONTROLLER: {'cmd_vel_type': 'twist_stamped'},
                    PLAYER: {'start_time': 0.0}}
"""On top of the lockstep run's parameters (the CI bags were recorded with these)."""
_ATTEMPTS = 5
_TIMEOUT = 120.0  # s of wall time for one scenario
_CALL_ATTEMPTS = 5
_CALL_TIMEOUT = 5.0  # s for one service call


def _parameters(node: Any, target: str) -> dict[str, Any]:
    """Every parameter of the node ``target`` (fully qualified name), over its parameter services."""
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=STARTUP_TIMEOUT):
        raise BagError(f'{target}: its parameter services did not appear')

    def answer(send: Callable[[], Any]) -> Any:
        if (result := call_until_answered(node, send, _CALL_TIMEOUT, _CALL_ATTEMPTS)) is None:
            raise BagError(f'{target}: its parameter services did not answer')
        return result

    names = [name for name in answer(client.list_parameters).result.names if not name.startswith('qos_overrides')]
    values = answer(lambda: client.get_parameters(names)).values
    return {name: parameter_value_to_python(value) for name, value in zip(names, values)}


def _run_once(node: Any, scenario: Path, output: Path, logs: Path) -> dict[str, dict[str, Any]]:
    """One recording; the parameters of its simulator, controller and player (read before the resume)."""
    parameters = node_parameters(scenario, output, PUBLISH_RATE, real_time_factor=1.0, extra=EXTRA_PARAMETERS)
    with ClosedLoopRun(parameters, logs / 'parameters.yaml', logs, one_process=False) as run:
        try:
            run.wait_until_connected(node)
            recorded = {name: _parameters(node, f'/{name}') for name in (CONTROLLER, PLAYER, SIMULATOR)}
            run.resume(node)
            run.wait_until_done(node, _TIMEOUT)
        except (RuntimeError, TimeoutError) as error:
            raise BagError(f'{error}\n{run.output()}') from None
    return recorded


def _check(output: Path) -> None:
    """Every control period from t = 0 to the last command on the state, command and torque topics.

    A lockstep timeout (a command that did not come in time, a state the recorder missed) leaves
    a gap in these stamps; a controller that came up too late answers t = 0 with a zero command.
    After the last command the player is gone and the loop times out: that part is not checked.
    """
    run = read_series(BagReader(output))
    if run.missing:
        raise BagError(f"{output}: no {', '.join(run.missing)}")
    if np.any(run.get(CMD_VEL_TOPIC)['twist'][0]) and not np.any(run.get(CONTROLLER_STATE_TOPIC)['command'][0]):
        raise BagError(f'{output}: the controller answered t = 0 without the first command or pose')
    period = 10**9 // PUBLISH_RATE
    end = int(run.get(CMD_VEL_TOPIC).stamp_ns.max())
    expected = np.arange(0, end + 1, period)
    for name in (*STATE_TOPICS, CMD_VEL_TOPIC, WHEEL_TORQUE_CMD_TOPIC, CONTROLLER_STATE_TOPIC):
        stamps = np.unique(run.get(name).stamp_ns)
        if not np.array_equal(stamps[stamps <= end], expected):
            raise BagError(f'{output}: {name} lacks control periods between t = 0 and the last command')


def _replaceable(output: Path) -> None:
    """Refuse a bag directory ``output`` that exists and is not a bag, or whose parent cannot be written."""
    if output.exists() and not (output / 'metadata.yaml').exists():
        raise BagError(f'{output}: exists and is not a bag; not replacing it')
    parent = output.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise BagError(f'{parent}: not a directory this user can write')


def record_scenario(node: Any, scenario: Path, output: Path) -> Path:
    """Record ``scenario`` into the bag directory ``output`` (replaced), checked; return it."""
    _replaceable(output)
    failures = []
    for _ in range(_ATTEMPTS):
        if output.exists():
            shutil.rmtree(output)
        with tempfile.TemporaryDirectory(prefix='regenerate-') as logs:
            parameters = _run_once(node, scenario, output, Path(logs))
        parameters['scenario_player']['scenario'] = os.path.relpath(scenario, output)
        try:
            _check(output)
        except BagError as error:
            failures.append(str(error))
            print(f'regenerate: {error}; recording again', file=sys.stderr)
            continue
        write_run_parameters(output, parameters, f'Parameters of the nodes that recorded this bag, by\n'
                             f'python -m omnibase_bringup.regenerate {scenario.name}')
        return output
    raise BagError(f'{scenario}: no good recording in {_ATTEMPTS} attempts: ' + '; '.join(failures))


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m omnibase_bringup.regenerate``."""
    parser = OneLineParser(prog='python -m omnibase_bringup.regenerate', description=__doc__.splitlines()[0])
    parser.add_argument('scenarios', nargs='+', type=Path, help='scenario files (.yaml)')
    parser.add_argument('-o', '--output', type=Path, required=True, help='directory of the bag directories')
    parser.add_argument('--domain-id', type=int, default=private_domain(),
                        help='ROS domain of the recording (default: 101-200, from the process id; the '
                        'test sessions use 1-100)')
    args = parser.parse_args(argv)
    try:
        scenarios = [checked_scenario(spec)[0] for spec in args.scenarios]
        for scenario in scenarios:
            _replaceable(args.output / scenario.stem)
    except (ScenarioError, BagError) as error:
        print(f'regenerate: {error}', file=sys.stderr)
        return 1
    os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    rclpy.init()
    node = rclpy.create_node('regenerate')
    try:
        for scenario in scenarios:
            bag = record_scenario(node, scenario, args.output / scenario.stem)
            size = sum(path.stat().st_size for path in bag.iterdir())
            print(f'{bag}: {BagReader(bag).message_count} messages, {size / 1e6:.2f} MB')
    except BagError as error:
        print(f'regenerate: {error}', file=sys.stderr)
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
