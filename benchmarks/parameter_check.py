"""What checking a node's overrides for unknown names costs at start-up, per parameter.

    source env.sh && python benchmarks/parameter_check.py

A node declares the controller's parameters and gets every one of them as an override from the
shipped ``controller.yaml`` plus ``--unknown`` mistyped names on the command line;
:func:`omnibase_ros.unknown_parameters.unknown_parameter_lines` (which also reads the params file
to name the sources) is timed, median of the repeats, and divided by the number of overrides.
The same node's declarations are timed beside it as the baseline a node pays anyway.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import rclpy
from ament_index_python.packages import get_package_share_directory

from omnibase_bag.platform_info import describe_platform
from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS
from omnibase_ros.parameters import declare_parameters
from omnibase_ros.unknown_parameters import unknown_parameter_lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--unknown', type=int, default=10, help='mistyped names on the command line')
    parser.add_argument('--repeats', type=int, default=21)
    args = parser.parse_args()
    config = f"{get_package_share_directory('omnibase_control')}/config/controller.yaml"
    cli = ['--ros-args', '--params-file', config]
    for k in range(args.unknown):
        cli += ['-p', f'{CONTROLLER_PARAMETERS[k % len(CONTROLLER_PARAMETERS)].name}_x{k}:=1.0']
    rclpy.init()
    check, declare = [], []
    for _ in range(args.repeats):
        node = rclpy.create_node('controller', cli_args=cli)  # the name the config's /**/controller applies to
        start = time.perf_counter()
        declare_parameters(node, CONTROLLER_PARAMETERS)
        declared = time.perf_counter()
        lines = unknown_parameter_lines(node, cli)
        checked = time.perf_counter()
        assert len(lines) == args.unknown
        declare.append(declared - start)
        check.append(checked - declared)
        overrides = len(node._parameter_overrides)  # noqa: SLF001 - the count the check went through
        node.destroy_node()
    rclpy.shutdown()
    per = statistics.median(check) / overrides * 1e6
    print(f'unknown-parameter check at start-up, median of {args.repeats}; CPU {describe_platform()["cpu"]}, '
          f'load average {" ".join(f"{x:.2f}" for x in os.getloadavg())} on {os.cpu_count()} cores')
    print(f'  {overrides} overrides ({args.unknown} unknown): check {statistics.median(check) * 1e3:.3f} ms, '
          f'{per:.1f} us per override; declaring the {len(CONTROLLER_PARAMETERS)} parameters '
          f'{statistics.median(declare) * 1e3:.3f} ms ({statistics.median(check) / statistics.median(declare):.2f}x)')


if __name__ == '__main__':
    main()
