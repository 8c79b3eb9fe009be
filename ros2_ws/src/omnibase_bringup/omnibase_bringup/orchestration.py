"""One closed-loop run: the simulator, the controller, the scenario player and the recorder.

The demo and the bag regeneration run the same four nodes the same way, through
:class:`ClosedLoopRun`: one parameter file with a section per node (kept in the run folder), the
nodes started either as one ``suite`` process (one executor) or as one process each, the
simulator paused until every node is subscribed where the bag needs it (the graph, polled), then
resumed, so that its first state (t = 0) reaches the controller and the recorder alike; the run
ends when the scenario player is done.
"""
from __future__ import annotations

import os
import re
import time
from collections.abc import Iterable, Mapping
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory
from rclpy.node import Node
from std_srvs.srv import Trigger

from omnibase_control.controller_node import ODOM_MATCHED, OUTPUTS_MATCHED
from omnibase_control.scenario import Scenario, load_scenario, resolve_scenario
from omnibase_control.scenario_player import CLOCK_FOUND, SCENARIO_DONE
from omnibase_bag.recorder_node import DEFAULT_TOPICS
from omnibase_ros.contract import (CLOCK_TOPIC, CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC,
                                   JOINT_STATES_TOPIC, ODOM_TOPIC, ROLLING_FORCES_TOPIC, torque_topic)
from omnibase_ros.processes import NodeProcess
from omnibase_ros.spinning import call_until_answered, spin_until
from omnibase_ros.unknown_parameters import STRICT_PARAMETERS
from omnibase_sim.simulator_node import peers_matched

SIMULATOR, CONTROLLER, PLAYER, RECORDER = 'simulator', 'controller', 'scenario_player', 'recorder'
EXECUTABLES = {SIMULATOR: ('omnibase_sim', 'simulator'), CONTROLLER: ('omnibase_control', 'controller'),
               PLAYER: ('omnibase_control', 'scenario_player'), RECORDER: ('omnibase_bag', 'recorder')}
"""Each node's package and executable; the order is that of the last actions at the end of a run:
the simulator first, so that the recorder sees the last messages, the recorder last."""


def subscribers(parameters: Mapping[str, Mapping[str, Any]]) -> dict[str, tuple[str, ...]]:
    """Who must be subscribed to what (fully qualified topic -> node names) before the simulator
    resumes, for the nodes of ``parameters``: the bag then starts at t = 0.

    The topics follow the parameters: the simulator's ``odom_topic``, the torque topic of the
    controller's ``torque_output``, the controller's ``publish_odom`` (then it reads no odom and
    publishes its own); the recorder counts only for the topics it records.
    """
    recorded = set(re.split(r'[\s,]+', parameters.get(RECORDER, {}).get('topics', DEFAULT_TOPICS)))
    wheel_odometry = parameters.get(CONTROLLER, {}).get('publish_odom', False)
    table = [(CLOCK_TOPIC, (PLAYER, RECORDER)), (JOINT_STATES_TOPIC, (CONTROLLER, RECORDER)),
             (truth_topic(parameters), (RECORDER,) if wheel_odometry else (CONTROLLER, RECORDER)),
             (ENERGY_TOPIC, (RECORDER,)), (ROLLING_FORCES_TOPIC, (RECORDER,)), (CMD_VEL_TOPIC, (CONTROLLER, RECORDER)),
             (torques_topic(parameters), (SIMULATOR, RECORDER)), (CONTROLLER_STATE_TOPIC, (RECORDER,))]
    if wheel_odometry:
        table.append((ODOM_TOPIC, (RECORDER,)))
    return {_absolute(topic): tuple(name for name in nodes if name != RECORDER or topic in recorded)
            for topic, nodes in table}


def truth_topic(parameters: Mapping[str, Mapping[str, Any]]) -> str:
    """The topic of the simulator's exact odometry."""
    return parameters.get(SIMULATOR, {}).get('odom_topic', ODOM_TOPIC)


def torques_topic(parameters: Mapping[str, Mapping[str, Any]]) -> str:
    """The topic the controller sends the wheel torques on."""
    controller = parameters.get(CONTROLLER, {})
    return torque_topic(controller.get('torque_output', 'wheel_torque_cmd'), controller.get('torque_topic', ''))


def _absolute(topic: str) -> str:
    return '/' + topic.lstrip('/')


EXECUTOR_NAMES = ('static', 'single', 'multi')
"""The executors of the one-process suite: the StaticSingleThreadedExecutor of
:mod:`omnibase_ros.executor` (the default, the fastest here), rclpy's SingleThreadedExecutor and
MultiThreadedExecutor.  rclpy.experimental.EventsExecutor is not offered: it refuses
guard conditions (the simulator's shutdown trigger), and with a timer in their place it took the
messages of the recorder's polled subscriptions (403 of 6001 /clock recorded) and changed the
lockstep run."""

STARTUP_TIMEOUT = 60.0  # s of wall time for the nodes to come up and connect
_CALL_TIMEOUT = 5.0  # s for one service call
_CALL_ATTEMPTS = 5


def private_domain() -> int:
    """A ROS domain for a run of its own on this host: 101-200, from the process id (tests use 1-100)."""
    return 101 + os.getpid() % 100


def shipped_scenarios() -> Path:
    """The directory of the scenarios that omnibase_control installs."""
    return Path(get_package_share_directory('omnibase_control')) / 'config' / 'scenarios'


def checked_scenario(spec: str | Path) -> tuple[Path, Scenario]:
    """The scenario file ``spec`` names (a file or a shipped name), absolute, and its checked content.

    Raises ScenarioError (one line naming the file or the name) before any node starts.
    """
    path = resolve_scenario(str(spec), shipped_scenarios()).resolve()
    return path, load_scenario(path)


def new_folder(path: Path, what: str) -> Path:
    """Create the folder ``path`` (and its parents), absolute; an OSError naming it if it exists or cannot be made."""
    try:
        path.mkdir(parents=True, exist_ok=False)
    except FileExistsError:
        raise OSError(f'{what} {path}: exists already (choose a new folder)') from None
    except OSError as error:
        raise OSError(f'{what} {path}: cannot be created ({error.strerror})') from None
    return path.resolve()


def node_parameters(scenario: Path, bag: Path, rate: int, lockstep: bool = True, real_time_factor: float = 0.0,
                    extra: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, dict[str, Any]]:
    """The parameters of the four nodes of a run, by node name, ``extra`` on top.

    ``rate`` (Hz) is the simulator's publish rate and the player's command rate (in lockstep one
    control period); the simulator starts paused.  Every node is strict: a parameter it does not
    declare stops the run at once, so a wrong name here or in ``extra`` cannot go unseen.
    """
    parameters = {
        SIMULATOR: {'lockstep': lockstep, 'publish_rate': rate, 'start_paused': True,
                    'real_time_factor': real_time_factor},
        CONTROLLER: {'lockstep': lockstep},
        PLAYER: {'scenario': str(scenario), 'lockstep': lockstep, 'rate': float(rate)},
        RECORDER: {'output': str(bag), 'use_sim_time': True},
    }
    for values in parameters.values():
        values[STRICT_PARAMETERS.name] = True
    for name, values in (extra or {}).items():
        parameters[name].update(values)
    return parameters


def write_parameter_file(path: Path, parameters: Mapping[str, Mapping[str, Any]]) -> Path:
    """A ROS 2 parameter file with one ``/**/<node>`` section per node (any namespace); its path."""
    path.write_text(yaml.safe_dump({f'/**/{name}': {'ros__parameters': dict(values)}
                                    for name, values in parameters.items()}, sort_keys=False))
    return path


class ClosedLoopRun:
    """The nodes of ``parameters`` started, connected, resumed and driven to the end of the scenario.

    A context manager: leaving it stops whatever still runs.  With ``one_process`` the nodes
    share one ``omnibase_bringup suite`` process and its executor (``executor``: one of
    :data:`EXECUTOR_NAMES`); otherwise each runs in its own process.  Logs go to ``logs/<process>.log``.
    """

    def __init__(self, parameters: Mapping[str, Mapping[str, Any]], params_file: Path, logs: Path,
                 one_process: bool = True, executor: str = 'single') -> None:
        self.names = [name for name in EXECUTABLES if name in parameters]
        self._params_file = write_parameter_file(params_file, parameters)
        self._logs = logs
        self._one_process = one_process
        self._executor = executor
        self._stack = ExitStack()
        self.processes: dict[str, NodeProcess] = {}
        self._resumed_at: float | None = None
        self._lockstep = bool(parameters.get(SIMULATOR, {}).get('lockstep'))
        self._wheel_odometry = bool(parameters.get(CONTROLLER, {}).get('publish_odom'))  # no odom to match
        self._subscribers = subscribers(parameters)
        self._truth, self._torques = truth_topic(parameters), torques_topic(parameters)

    def __enter__(self) -> ClosedLoopRun:
        with self._stack:
            if self._one_process:
                self._start('suite', 'omnibase_bringup', 'suite', ['--nodes', *self.names, '--executor', self._executor])
            else:
                for name in self.names:
                    self._start(name, *EXECUTABLES[name])
            self._stack = self._stack.pop_all()
        return self

    def _start(self, name: str, package: str, executable: str, args: Iterable[str] = ()) -> None:
        self.processes[name] = self._stack.enter_context(NodeProcess(
            package, executable, args=list(args), params_file=self._params_file, log_path=self._logs / f'{name}.log'))

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def player(self) -> NodeProcess:
        """The process of the scenario player (the suite, in one process)."""
        return self.processes[self._process_of(PLAYER)]

    def _failed(self) -> str | None:
        """A line naming a process that ended before the run did, with the end of its output."""
        for name, process in self.processes.items():
            if not process.running():
                last = process.output().strip().splitlines()[-1:] or ['(no output)']
                return f'{name} exited with code {process.process.returncode}: {last[0]}'
        return None

    def _wait(self, node: Node, condition, timeout: float, what: str) -> None:
        failure: list[str] = []

        def done() -> bool:
            if condition():
                return True
            failure[:] = [reason] if (reason := self._failed()) else []
            return bool(failure)

        if not spin_until(node, done, timeout):
            raise TimeoutError(f'gave up waiting for {what} after {timeout:.0f} s')
        if failure and not condition():
            raise RuntimeError(failure[0])

    def _connected(self, node: Node) -> bool:
        for topic, names in self._subscribers.items():
            present = {info.node_name for info in node.get_subscriptions_info_by_topic(topic)}
            if not {name for name in names if name in self.names} <= present:
                return False
        return not self._lockstep or self._matched_on_both_sides()

    def _matched_on_both_sides(self) -> bool:
        """Lockstep: the simulator, the controller and the player have matched their peers, as their log lines say.

        The graph seen from here shows who subscribed; whether the simulator's and the controller's
        writers matched those readers (the recorder's among them), and the controller's and the
        player's readers their writers, only they can tell.
        """
        if PLAYER in self.names and CLOCK_FOUND not in self.player.output():
            return False
        def readers(topic: str) -> int:
            return sum(name in self.names for name in self._subscribers[_absolute(topic)])

        controller = self.processes[self._process_of(CONTROLLER)] if CONTROLLER in self.names else None
        if controller is not None and not (
                (self._wheel_odometry or ODOM_MATCHED.format(1) in controller.output())
                and OUTPUTS_MATCHED.format(readers(self._torques), readers(CONTROLLER_STATE_TOPIC))
                in controller.output()):
            return False
        if SIMULATOR not in self.names:
            return True
        states = [readers(topic) for topic in (CLOCK_TOPIC, JOINT_STATES_TOPIC, self._truth)]
        needed = states + [int(CONTROLLER in self.names)] + [readers(ENERGY_TOPIC), readers(ROLLING_FORCES_TOPIC)]
        return peers_matched(self.processes[self._process_of(SIMULATOR)].output(), needed)

    def _process_of(self, name: str) -> str:
        return 'suite' if self._one_process else name

    def wait_until_connected(self, node: Node, timeout: float = STARTUP_TIMEOUT) -> None:
        """Wait until every node is subscribed where :func:`subscribers` says (in lockstep: and has matched
        its peers)."""
        self._wait(node, lambda: self._connected(node), timeout, 'the nodes to connect')

    def resume(self, node: Node) -> None:
        """Resume the paused simulator: its first state goes out to every subscriber matched by then."""
        client = node.create_client(Trigger, '/resume')
        try:
            self._wait(node, client.service_is_ready, STARTUP_TIMEOUT, 'the simulator\'s resume service')
            answer = call_until_answered(node, lambda: client.call_async(Trigger.Request()), _CALL_TIMEOUT,
                                         _CALL_ATTEMPTS)
            if answer is None or not answer.success:
                raise RuntimeError('the simulator did not resume')
        finally:
            node.destroy_client(client)
        self._resumed_at = time.monotonic()

    def wait_until_done(self, node: Node, timeout: float) -> tuple[float, str]:
        """Wait until the scenario player is done; the wall seconds since the resume, and the clock
        time (s, as the player logged it) the scenario ended at."""
        player = self.player
        self._wait(node, lambda: SCENARIO_DONE in player.output() or not player.running(), timeout,
                   'the scenario to end')
        wall = time.monotonic() - self._resumed_at
        if player.wait(STARTUP_TIMEOUT) != 0:
            raise RuntimeError(f'the scenario player failed:\n{player.output()[-2000:]}')
        output = player.output()
        if SCENARIO_DONE not in output:
            raise RuntimeError(f'the scenario player ended before its scenario did:\n{output[-2000:]}')
        return wall, output.split(SCENARIO_DONE, 1)[1].split()[0]

    def stop(self) -> None:
        """Stop every process still running, in the order of :data:`EXECUTABLES`."""
        for process in self.processes.values():
            process.stop()
        self._stack.close()

    def output(self) -> str:
        """The end of each process's output, for an error message."""
        return '\n'.join(f'--- {name}\n{process.output()[-2000:]}' for name, process in self.processes.items())
