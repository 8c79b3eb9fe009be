"""Speed of the demo's lockstep run: sim seconds over wall seconds, by how the nodes are run.

    source env.sh && python benchmarks/bringup_speed.py [--scenario strafe_spin] [--rounds 3]

Each round runs the demo's closed loop (simulator, controller, scenario player and recorder in
lockstep, the demo's parameters) once per mode, modes interleaved so that they share the machine's
load: the four nodes in one ``suite`` process with each executor, and one process per node.  The
figure is the scenario's sim time over the wall time from the simulator's resume to the end of
the scenario, as the demo prints it; the table gives each mode's median and its ratio to rclpy's
SingleThreadedExecutor in one process, with the load average of the round.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

from omnibase_bringup import demo
from omnibase_bringup.orchestration import EXECUTOR_NAMES, checked_scenario, private_domain

MODES = [(f'one process, {name}', ['--executor', name]) for name in EXECUTOR_NAMES] + [
    ('one process per node', ['--processes'])]
BASELINE = 'one process, single'


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='strafe_spin')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--skip', nargs='*', default=['one process, multi'], help='modes left out (multi: 0.1x)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(private_domain()))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    scenario_file, scenario = checked_scenario(args.scenario)
    modes = [(name, flags) for name, flags in MODES if name not in args.skip]
    speeds: dict[str, list[float]] = {name: [] for name, _ in modes}
    with tempfile.TemporaryDirectory(prefix='bringup-speed-') as scratch:
        for round_index in range(args.rounds):
            for name, flags in modes:
                folder = Path(scratch) / f'{round_index}-{name.replace(" ", "_").replace(",", "")}'
                folder.mkdir()
                os.environ['ROS_LOG_DIR'] = str(folder / 'logs')
                wall = demo.drive(demo.parse_arguments(['--scenario', str(scenario_file), *flags]), scenario_file,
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
