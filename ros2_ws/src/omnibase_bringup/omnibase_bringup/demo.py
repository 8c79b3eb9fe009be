"""``ros2 run omnibase_bringup demo``: the main job, headless, in one command.

Runs the simulator, the controller, the scenario player and the recorder in lockstep (so the run
is repeatable bit for bit and goes as fast as the machine allows), by default as nodes sharing one
process (``suite``), with ``--processes`` one process each; waits for the scenario to end, stops
every node cleanly, analyses the bag up to the scenario's end (separate processes run on
until they are stopped), and prints a short summary with the run's speed (sim seconds
over wall seconds of the scenario).  With ``--real-time`` the nodes run free instead, the
simulator paced at real time, as with a teleop.  With ``--wheel-odometry`` the controller
steers by its own odometry from the wheels and the simulator's exact one goes to
``ground_truth/odom``; ``--hardware-like`` runs free, wired as on a real base
(:mod:`omnibase_bringup.hardware`: array torques, encoders, noise, delay); both print the odometry's
drift against the ground truth.  Everything lands in one run folder: the bag, the
figures, ``metrics.json``, the nodes' parameter file and their logs.  The nodes run on a ROS domain
of their own (101-200) unless ``ROS_DOMAIN_ID`` is set.  Bad arguments (an unknown
scenario, an unreadable scenario file, an output folder that exists or cannot be made) end at
once, before any node starts, in one line naming them.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import rclpy
from rclpy.node import Node

from omnibase_bag.errors import BagError
from omnibase_bag.identify_bag import identify_bag
from omnibase_bag.identify_report import format_summary
from omnibase_bag.metrics import RunMetrics
from omnibase_control.scenario import Scenario, ScenarioError
from omnibase_model import BaseParameters
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_ros.processes import NodeProcess
from omnibase_sim.simulator_parameters import SIMULATOR_PARAMETERS

from .cli import OneLineParser
from .hardware import (CONTROLLER_ON_HARDWARE, CONTROLLER_WITH_WHEEL_ODOMETRY, RECORDER_ON_HARDWARE,
                       SIMULATOR_TRUTH_ASIDE, simulated_hardware)
from .orchestration import (CONTROLLER, EXECUTOR_NAMES, PLAYER, RECORDER, SIMULATOR, ClosedLoopRun, checked_scenario,
                            new_folder, node_parameters, private_domain)

CONTROL_RATE = 200  # Hz: the controller's rate, and the simulator's publish rate in lockstep
PHYSICS_RATE = next(spec.default for spec in SIMULATOR_PARAMETERS if spec.name == 'physics_rate')
ANALYSIS_TIMEOUT = 120.0  # s of wall time for the analysis of the bag
IDENTIFY_SCENARIO = 'identify'  # the shipped scenario whose summary ends with the identified base


@dataclass(frozen=True)
class DemoRun:
    """What a finished demo run gives its reports."""

    scenario: Scenario
    folder: Path
    lockstep: bool
    one_process: bool
    wall_seconds: float  # from the simulator's resume to the end of the scenario
    metrics: RunMetrics  # analyze's metrics.json
    wiring: str = ''  # '', 'wheel odometry' or 'hardware-like'


def _positive_seconds(text: str) -> float:
    """A wall time limit (s): a number in (0, 1e6)."""
    try:
        seconds = float(text)
    except ValueError:
        seconds = float('nan')
    if not 0.0 < seconds < 1e6:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number of seconds in (0, 1e6)')
    return seconds


def parser() -> OneLineParser:
    """The demo's command line."""
    parser = OneLineParser(prog='omnibase demo', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='strafe_spin',
                        help='scenario name (square, strafe_spin, circle, identify) or YAML file (default: strafe_spin)')
    parser.add_argument('--output', type=Path, default=None,
                        help='run folder, new (default: runs/<date>-<scenario> in the working directory)')
    parser.add_argument('--real-time', action='store_true',
                        help='run the nodes free, the simulator paced at real time, instead of in lockstep')
    parser.add_argument('--wheel-odometry', action='store_true',
                        help='the controller publishes odom from the wheels; the exact one goes to ground_truth/odom')
    parser.add_argument('--hardware-like', action='store_true',
                        help='free running, wired as on a real base: wheel odometry, array torques, the sensors of '
                             'omnibase_bringup\'s config/simulated_hardware.yaml')
    parser.add_argument('--processes', action='store_true',
                        help='run each node in its own process instead of all in one (suite)')
    parser.add_argument('--executor', choices=EXECUTOR_NAMES, default=EXECUTOR_NAMES[0],
                        help=f'executor of the one-process suite (default: {EXECUTOR_NAMES[0]})')
    parser.add_argument('--timeout', type=_positive_seconds, default=300.0, help='wall seconds before giving up')
    return parser


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    """The demo's options from ``argv``."""
    args = parser().parse_args(argv)
    args.real_time |= args.hardware_like  # delay and lost states need a free-running loop
    return args


@contextmanager
def orchestrator() -> Iterator[Node]:
    """An rclpy node of the demo itself, to watch the graph and call the simulator's resume."""
    rclpy.init()
    node = rclpy.create_node('omnibase_demo')
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def drive(args: argparse.Namespace, scenario_file: Path, folder: Path) -> tuple[float, str]:
    """Run the nodes until the scenario has ended; the wall seconds of the scenario and the clock
    time (s) it ended at."""
    # In lockstep the controller takes dt from the state stamps and the player ticks on /clock at
    # control-period times: neither needs sim time, nor a /clock between state messages (a
    # simulator without clock_period_steps ignores it and publishes every step's).
    sim_time = {'use_sim_time': args.real_time}
    extra = {CONTROLLER: {**sim_time, 'control_rate': float(CONTROL_RATE)}, PLAYER: sim_time,
             SIMULATOR: {} if args.real_time else {'clock_period_steps': PHYSICS_RATE // CONTROL_RATE},
             RECORDER: {}}
    if args.hardware_like:
        wiring = {CONTROLLER: CONTROLLER_ON_HARDWARE, SIMULATOR: simulated_hardware(), RECORDER: RECORDER_ON_HARDWARE}
    elif args.wheel_odometry:
        wiring = {CONTROLLER: CONTROLLER_WITH_WHEEL_ODOMETRY, SIMULATOR: SIMULATOR_TRUTH_ASIDE,
                  RECORDER: RECORDER_ON_HARDWARE}
    else:
        wiring = {}
    for name, values in wiring.items():
        extra[name].update(values)
    parameters = node_parameters(scenario_file, folder / 'bag', CONTROL_RATE, lockstep=not args.real_time,
                                 real_time_factor=1.0 if args.real_time else 0.0, extra=extra)
    with orchestrator() as node, ClosedLoopRun(parameters, folder / 'parameters.yaml', folder / 'logs',
                                               one_process=not args.processes, executor=args.executor) as run:
        run.wait_until_connected(node)
        run.resume(node)
        ended = run.wait_until_done(node, args.timeout)
        run.stop()
    return ended


def analyse(folder: Path, until: str) -> RunMetrics:
    """Run ``analyze`` on the run's bag up to the clock time ``until`` (s; the nodes of separate
    processes run on until they are stopped); its metrics."""
    with NodeProcess('omnibase_bag', 'analyze', args=[str(folder / 'bag'), '-o', str(folder / 'analysis'),
                                                      '--until', until],
                     log_path=folder / 'logs' / 'analyze.log') as analysis:
        if analysis.wait(ANALYSIS_TIMEOUT) != 0:
            raise RuntimeError(f'the analysis failed: {analysis.output().strip()[-2000:]}')
    return RunMetrics.read(folder / 'analysis' / 'metrics.json')


def speed_report(run: DemoRun) -> list[str]:
    """The run's speed: sim seconds of the scenario over its wall seconds."""
    sim = run.scenario.duration
    how = 'nodes in one process' if run.one_process else 'one process per node'
    return [f'  speed: {sim:.1f} s of sim time in {run.wall_seconds:.2f} s of wall time, '
            f'{sim / run.wall_seconds:.1f}x real time ({how}; load average {os.getloadavg()[0]:.1f})']


def tracking_report(run: DemoRun) -> list[str]:
    """Velocity tracking RMS of the run."""
    tracking = run.metrics.velocity_tracking
    if tracking is None or tracking.rms_vx is None:
        return ['  velocity tracking RMS: not measured (no odom with a cmd_vel)']
    return [f'  velocity tracking RMS: vx {tracking.rms_vx:.4f}, vy {tracking.rms_vy:.4f}, wz {tracking.rms_wz:.4f} '
            '(m/s, m/s, rad/s)']


def energy_report(run: DemoRun) -> list[str]:
    """The passivity balance of Sec. III-D and the Lyapunov function of Sec. V."""
    energy, lyapunov = run.metrics.energy_balance, run.metrics.lyapunov
    return [('  energy balance: not measured (no energy)' if energy is None else
             f'  energy balance: largest |H - H0 - (supplied - dissipated)| = {energy.max_abs_residual:.3e} J; '
             f'net energy supplied {energy.supplied_energy:.3e} J, dissipated {energy.dissipated_energy:.3e} J'),
            ('  Lyapunov function V: not measured (no controller_state)' if lyapunov is None else
             f'  Lyapunov function V: largest rise between samples {lyapunov.max_increase:.3e} J '
             f'({lyapunov.increases} rises, where the command changes)')]


def odometry_report(run: DemoRun) -> list[str]:
    """The wheel odometry against the simulator's ground truth, where the bag has both."""
    drift = run.metrics.odometry_drift
    if drift is None:
        return []
    return [f'  odometry drift against ground_truth/odom: final {drift.final_position_error:.3e} m, '
            f'{drift.final_yaw_error:.3e} rad; largest {drift.max_position_error:.3e} m, {drift.max_yaw_error:.3e} rad '
            f'({drift.samples} stamps)']


def identification_report(run: DemoRun) -> list[str]:
    """The identify scenario: m_b, I_b, J_r and b identified from the bag against the simulated ones."""
    if run.scenario.name != IDENTIFY_SCENARIO:
        return []
    simulated = BaseParameters.from_mapping({spec.name: spec.default for spec in PHYSICAL_PARAMETERS})
    try:
        return format_summary(identify_bag(run.folder / 'bag', simulated=simulated)).splitlines()
    except BagError as error:
        return [f'  identification: {error}']


def files_report(run: DemoRun) -> list[str]:
    """What the bag lacks and where the run's files are."""
    return [f'  missing topics: {", ".join(run.metrics.missing_topics) or "none"}',
            f'  bag: {run.folder / "bag"}',
            f'  figures and metrics.json: {run.folder / "analysis"}',
            f'  node logs and parameters.yaml: {run.folder / "logs"}, {run.folder / "parameters.yaml"}']


REPORTS: list[Callable[[DemoRun], list[str]]] = [speed_report, tracking_report, odometry_report, energy_report,
                                                  identification_report, files_report]
"""The sections of the summary, in order; a further report (an identification summary, say) is one
more function of a :class:`DemoRun` inserted here."""


def summary(run: DemoRun) -> str:
    """The summary the demo prints: a title line, then each of :data:`REPORTS`."""
    how = ', '.join(filter(None, ('lockstep' if run.lockstep else 'free running', run.wiring)))
    lines = [f'omnibase demo: scenario {run.scenario.name}, {how}, ROS domain {os.environ["ROS_DOMAIN_ID"]}']
    for report in REPORTS:
        lines += report(run)
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bringup demo``."""
    args = parse_arguments(sys.argv[1:] if argv is None else argv)
    # A domain of its own unless told otherwise: another run on this host (a teleop, a second
    # demo) would otherwise share its /clock and cmd_vel.
    os.environ.setdefault('ROS_DOMAIN_ID', str(private_domain()))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        scenario_file, scenario = checked_scenario(args.scenario)
        folder = new_folder(args.output or Path('runs') / f'{datetime.now():%Y%m%d-%H%M%S}-{scenario.name}',
                            'output folder')
        os.environ['ROS_LOG_DIR'] = str(folder / 'logs')
        wall, ended = drive(args, scenario_file, folder)
        wiring = 'hardware-like' if args.hardware_like else 'wheel odometry' if args.wheel_odometry else ''
        run = DemoRun(scenario, folder, not args.real_time, not args.processes, wall, analyse(folder, ended), wiring)
    except (ScenarioError, OSError, RuntimeError, TimeoutError) as error:
        print(f'omnibase demo: {error}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('omnibase demo: interrupted', file=sys.stderr)
        return 130
    print(summary(run))
    return 0


if __name__ == '__main__':
    sys.exit(main())
