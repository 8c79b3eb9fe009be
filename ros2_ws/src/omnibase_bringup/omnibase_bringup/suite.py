"""``ros2 run omnibase_bringup suite``: several omnibase nodes in one process and one executor.

    ros2 run omnibase_bringup suite --nodes simulator controller scenario_player \\
        --ros-args --params-file my_run.yaml -p scenario_player:scenario:=square

Each node is the same ``Node`` class its own executable runs (as in rclpy's composition example
``examples_rclpy_executors/composed.py``), so topics, services, parameters and their files are the
same: a parameter file's ``/**/<node>`` (or ``<node>``) section reaches that node only, and
``-p <node>:<name>:=<value>`` sets one node's parameter (``-p <name>:=<value>`` sets it on all).
Messages between the nodes then cost no inter-process round trip.  The run ends on Ctrl-C or
SIGTERM, or when a node ends it (the scenario player when its scenario is done, with
``exit_when_done``); each node then takes its last action in the order of ``--nodes`` as given
here (the simulator stops, the controller sends a zero torque, the recorder finishes its bag).
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from rclpy.executors import Executor, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from omnibase_bag.recorder_node import Recorder
from omnibase_control.controller_node import ControllerNode
from omnibase_control.scenario_player import ScenarioPlayer
from omnibase_ros.entry_point import run_nodes
from omnibase_ros.executor import StaticSingleThreadedExecutor
from omnibase_sim.simulator_node import SimulatorNode

from .cli import OneLineParser
from .orchestration import CONTROLLER, EXECUTABLES, EXECUTOR_NAMES, PLAYER, RECORDER, SIMULATOR

NODES: dict[str, Callable[..., Node]] = {SIMULATOR: SimulatorNode, CONTROLLER: ControllerNode,
                                         PLAYER: ScenarioPlayer, RECORDER: Recorder}
EXECUTORS: dict[str, Callable[..., Executor]] = dict(zip(EXECUTOR_NAMES, (StaticSingleThreadedExecutor, SingleThreadedExecutor,
                                                                           MultiThreadedExecutor)))
DEFAULT_NODES = (SIMULATOR, CONTROLLER)  # as the launch file; a teleop drives them


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    """The suite's own arguments (everything but ``--ros-args ...``)."""
    parser = OneLineParser(prog='suite', description=__doc__.splitlines()[0])
    parser.add_argument('--nodes', nargs='+', choices=list(EXECUTABLES), default=list(DEFAULT_NODES),
                        help=f"nodes to run, in the order of their last actions (default: {' '.join(DEFAULT_NODES)})")
    parser.add_argument('--executor', choices=EXECUTOR_NAMES, default=EXECUTOR_NAMES[0],
                        help='executor: static (StaticSingleThreadedExecutor, default), single (rclpy SingleThreadedExecutor), '
                        'multi (MultiThreadedExecutor)')
    args = parser.parse_args(argv)
    if len(set(args.nodes)) != len(args.nodes):
        parser.error(f"--nodes: a node is named twice ({' '.join(args.nodes)})")
    return args


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bringup suite``."""
    argv = sys.argv if argv is None else argv
    args = parse_arguments(remove_ros_args(argv)[1:])
    return run_nodes([NODES[name] for name in args.nodes], argv, executor=EXECUTORS[args.executor])


if __name__ == '__main__':
    sys.exit(main())
