"""``ros2 run omnibase_bag identify BAG``: m_b, I_b, J_r and b of a base from a recorded run.

Reads ``odom`` (pose and chassis twist), ``joint_states`` (wheel angles and rates, and the applied
torques as efforts; without efforts the torques of ``wheel_torque_cmd``, each held from its stamp
to the next sample), estimates the parameters with :func:`omnibase_bag.identify.identify`, and
re-simulates the recorded torques with the estimates (:func:`omnibase_bag.identify.resimulate`) to
show the fit.  r and L come from the bag's ``run_parameters.yaml`` when it has one (with the
simulator's true parameters, which the table then compares), else from ``--wheel-radius`` and
``--base-radius``.  ``--json`` prints the result for machines; ``--params-file OUT.yaml`` writes a
parameter file the simulator takes with ``--ros-args --params-file``.  A bag that cannot identify
the base ends the command with one line and exit status 1.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import BagError
from .identify_bag import DEFAULT_SMOOTHING, DEFAULT_WINDOW, identify_bag
from .identify_report import format_table, parameter_file_text, result_json

__all__ = ['main']


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag identify``."""
    parser = argparse.ArgumentParser(prog='identify', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--wheel-radius', type=float, help='r (m); default: from run_parameters.yaml')
    parser.add_argument('--base-radius', type=float, help='L (m); default: from run_parameters.yaml')
    parser.add_argument('--window', type=float, default=DEFAULT_WINDOW,
                        help=f'momentum-balance window (s, default {DEFAULT_WINDOW})')
    parser.add_argument('--smoothing', type=float, default=DEFAULT_SMOOTHING,
                        help=f'box filter of the balances (s, 0 to window, default {DEFAULT_SMOOTHING}): '
                             'velocities from encoder counts')
    parser.add_argument('--namespace', help='namespace of the robot when the bag has several')
    parser.add_argument('--json', action='store_true', help='print the result as JSON')
    parser.add_argument('--params-file', metavar='OUT.yaml', help='write a simulator parameter file')
    args = parser.parse_args(argv)
    try:
        result = identify_bag(args.bag, wheel_radius=args.wheel_radius, base_radius=args.base_radius,
                              window=args.window, smoothing=args.smoothing, namespace=args.namespace)
        if args.params_file:
            Path(args.params_file).write_text(parameter_file_text(result))
    except BagError as error:
        print(f'identify: {error}', file=sys.stderr)
        return 1
    except OSError as error:
        print(f'identify: {args.params_file}: cannot write: {error.strerror or error}', file=sys.stderr)
        return 1
    print(json.dumps(result_json(result), indent=2, allow_nan=False) if args.json else format_table(result))
    return 0
