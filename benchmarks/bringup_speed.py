"""Speed of the demo's lockstep run: sim seconds over wall seconds, by how the nodes are run.

    source env.sh && python benchmarks/bringup_speed.py [--scenario strafe_spin] [--rounds 3]

Each round runs the demo's closed loop (simulator, controller, scenario player and recorder in
lockstep, the demo's parameters) once per mode, modes interleaved so that they share the machine's
load: the four nodes in one ``suite`` process with each executor, and one process per node.  The
figure is the scenario's sim time over the wall time from the simulator's resume to the end of
the scenario, as the demo prints it; the table gives each mode's median and its ratio to rclpy's
SingleThreadedExecutor in one process, with the load average of the round.  First, the cost of one
wake-up of each single-threaded executor holding the four nodes (simulator paused): a guard
condition triggered and taken, the median over 2000.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from rclpy.executors import Executor, SingleThreadedExecutor

from omnibase_bringup import demo
from omnibase_ros.executor import StaticSingleThreadedExecutor
from omnibase_bringup.orchestration import (CONTROLLER, EXECUTOR_NAMES, PLAYER, RECORDER, SIMULATOR, checked_scenario,
                                            private_domain)
from omnibase_bringup.suite import NODES

MODES = [(f'one process, {name}', ['--executor', name]) for name in EXECUTOR_NAMES] + [
    ('one process per node', ['--processes'])]
BASELINE = 'one process, single'


def wake_up_cost(executor_type: Callable[..., Executor], wakes: int = 2000) -> float:
    """Seconds per spin_once of ``executor_type`` with the four nodes in it and one guard condition ready."""
    import rclpy
    from rclpy.parameter import Parameter

    context = rclpy.Context()
    rclpy.init(args=['bringup_speed', '--ros-args', '--log-level', 'warn'], context=context)
    with tempfile.TemporaryDirectory(prefix='bringup-wake-') as scratch:
        overrides = {SIMULATOR: {'start_paused': True, 'lockstep': True}, CONTROLLER: {'lockstep': True},
                     PLAYER: {'scenario': 'square', 'lockstep': True}, RECORDER: {'output': f'{scratch}/bag'}}
        nodes = [NODES[name](context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
                 for name, values in overrides.items()]
        executor = executor_type(context=context)
        for node in nodes:
            executor.add_node(node)
        guard = nodes[0].create_guard_condition(lambda: None)
        times = []
        for _ in range(wakes):
            start = time.perf_counter()
            guard.trigger()
            executor.spin_once(timeout_sec=1.0)
            times.append(time.perf_counter() - start)
        executor.shutdown()
        for node in nodes:
            node.on_shutdown()
            node.destroy_node()
    rclpy.try_shutdown(context=context)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='strafe_spin')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--skip', nargs='*', default=['one process, multi'], help='modes left out (multi: 0.1x)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(private_domain()))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    scenario_file, scenario = checked_scenario(args.scenario)
    for name, executor_type in (('static', StaticSingleThreadedExecutor), ('single', SingleThreadedExecutor)):
        print(f'one wake-up of the {name} executor with the four nodes: {wake_up_cost(executor_type) * 1e6:.0f} us '
              f'(load average {os.getloadavg()[0]:.1f})', flush=True)
    modes = [(name, flags) for name, flags in MODES if name not in args.skip]
    speeds: dict[str, list[float]] = {name: [] for name, _ in modes}
    with tempfile.TemporaryDirectory(prefix='bringup-speed-') as scratch:
        for round_index in range(args.rounds):
            for name, flags in modes:
                folder = Path(scratch) / f'{round_index}-{name.replace(" ", "_").replace(",", "")}'
                folder.mkdir()
                os.environ['ROS_LOG_DIR'] = str(folder / 'logs')
                wall, _ = demo.drive(demo.parse_arguments(['--scenario', str(scenario_file), *flags]), scenario_file,
                                  folder)
                speeds[name].append(scenario.duration / wall)
                print(f'round {round_index + 1}: {name}: {scenario.duration / wall:.2f}x real time '
                      f'({wall:.2f} s wall; load average {os.getloadavg()[0]:.1f})', flush=True)
    base = statistics.median(speeds[BASELINE]) if BASELINE in speeds else None
    print(f'\nscenario {scenario.name}, {scenario.duration:g} s of sim time, lockstep, median of {args.rounds}:')
    for name, values in speeds.items():
        ratio = f', {statistics.median(values) / base:.1f}x the rclpy SingleThreadedExecutor' if base else ''
        print(f'  {name:28s} {statistics.median(values):5.2f}x real time{ratio}')


if __name__ == '__main__':
    main()
