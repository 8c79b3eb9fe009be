"""``ros2 run omnibase_bag analyze BAG [-o DIR] [--until S]``: figures (PNG) and metrics (JSON) of a run.

Figures: path in the plane, commanded against measured velocity, wheel torques, H with the
supplied energy, V, rolling forces.  Metrics (``metrics.json``): velocity tracking RMS, energy
balance residual, largest increase of V, message counts and gaps per topic, the contract
topics the bag lacks (their figures and metrics are skipped, and the command says so), and where
the bag also holds the simulator's ``ground_truth/odom`` beside a wheel odometry on ``odom``, the
odometry's drift.
``--until S`` takes the samples stamped at or before S seconds only (a scenario's end, when the
nodes ran on after it); the message counts and gaps stay those of the whole bag.
A file that is not a readable ROS 2 bag ends the command with one line and exit status 1.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from omnibase_ros.contract import (CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC, GROUND_TRUTH_ODOM_TOPIC,
                                   ODOM_TOPIC)

from .errors import BagError
from .metrics import RunMetrics, energy_balance, lyapunov_increase, odometry_drift, topic_timing, velocity_tracking
from .reader import BagReader
from .run_figures import write_figures
from .series import RunSeries, read_series

__all__ = ['analyze', 'main', 'run_metrics']


def run_metrics(run: RunSeries, log_times: dict[str, list[int]]) -> RunMetrics:
    """The metrics of one run, each None when its series are missing (no bag, no figures yet)."""
    odom, cmd, energy, state, truth = (run.get(name) for name in (ODOM_TOPIC, CMD_VEL_TOPIC, ENERGY_TOPIC,
                                                                   CONTROLLER_STATE_TOPIC, GROUND_TRUTH_ODOM_TOPIC))
    measured = truth or odom  # what the base did: the simulator's truth where a wheel odometry is beside it
    return RunMetrics(velocity_tracking=velocity_tracking(measured, cmd) if measured and cmd else None,
                      energy_balance=energy_balance(energy) if energy else None,
                      lyapunov=lyapunov_increase(state, cmd) if state else None,
                      topics=topic_timing(log_times), missing_topics=tuple(run.missing),
                      odometry_drift=odometry_drift(odom, truth) if odom and truth else None)


def analyze(bag_path: str | Path, output: str | Path, namespace: str | None = None,
            until_ns: int | None = None) -> RunMetrics:
    """Write the figures and ``metrics.json`` of a bag into ``output``; return the metrics (of the
    samples stamped at or before ``until_ns``, if given)."""
    bag = BagReader(bag_path)
    run = read_series(bag, namespace)
    if until_ns is not None:
        run = run.until(until_ns)
    log_times: dict[str, list[int]] = {name: [] for name in bag.topics}
    for message in bag.messages():
        log_times[message.topic].append(message.log_time)
    output = Path(output)
    try:
        output.mkdir(parents=True, exist_ok=True)
        metrics = dataclasses.replace(run_metrics(run, log_times), bag=str(bag.path),
                                      figures=write_figures(run, output))
        (output / 'metrics.json').write_text(json.dumps(metrics.to_json(), indent=2, allow_nan=False) + '\n')
    except OSError as error:
        raise BagError(f'{output}: cannot write the analysis: {error.strerror or error}') from None
    return metrics


def _stamp_seconds(text: str) -> int:
    """A stamp in seconds (a number in [0, 1e9]), as integer nanoseconds."""
    try:
        seconds = float(text)
    except ValueError:
        seconds = float('nan')
    if not 0.0 <= seconds <= 1e9:
        raise argparse.ArgumentTypeError(f'{text!r} is not a stamp in seconds in [0, 1e9]')
    return round(seconds * 1e9)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag analyze``."""
    parser = argparse.ArgumentParser(prog='analyze', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('-o', '--output', help='directory for the PNG files and metrics.json '
                        '(default: <bag name>_analysis in the working directory)')
    parser.add_argument('--namespace', help='namespace of the robot to analyse when the bag has several')
    parser.add_argument('--until', type=_stamp_seconds, metavar='S',
                        help='only the samples stamped at or before S seconds')
    args = parser.parse_args(argv)
    output = args.output or f'{Path(args.bag).resolve().name}_analysis'
    try:
        metrics = analyze(args.bag, output, args.namespace, args.until)
    except BagError as error:
        print(f'analyze: {error}', file=sys.stderr)
        return 1
    if metrics.missing_topics:
        print(f"analyze: the bag has no {', '.join(metrics.missing_topics)}; their figures and metrics "
              'are skipped', file=sys.stderr)
    print(f'analyze: wrote {output}/metrics.json and '
          f"{sum(str(v).endswith('.png') for v in metrics.figures.values())} figures")
    return 0
