"""``ros2 run omnibase_sim demo``: the main job, headless, in one command.

Starts the simulator, the controller, the scenario player and the recorder in lockstep (so the
run is repeatable bit for bit and goes as fast as the machine allows), waits for the scenario to
end, stops every node cleanly, analyses the bag, and prints a short summary.  With
``--real-time`` the nodes run free instead, the simulator paced at real time, as with a teleop.  Everything lands in one run
folder: the bag, the figures, ``metrics.json`` and the nodes' logs.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from datetime import datetime
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from std_srvs.srv import Trigger

from omnibase_ros.processes import NodeProcess
from omnibase_ros.spinning import call_until_answered, spin_until

CONTROL_RATE = 200  # Hz: the controller's rate, and the simulator's publish rate in lockstep
# Topics that must have both the controller and the recorder (or only the recorder) subscribed
# before the simulator is resumed, so that the bag starts at t = 0.
WATCHED_TOPICS = {'joint_states': 2, 'odom': 2, 'energy': 1, 'rolling_forces': 1, 'cmd_vel': 2,
                  'wheel_torque_cmd': 2, 'controller_state': 1}


def parse_arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='strafe_spin',
                        help='scenario name (square, strafe_spin, circle) or YAML file (default: strafe_spin)')
    parser.add_argument('--output', type=Path, default=None,
                        help='run folder (default: runs/<date>-<scenario> in the working directory)')
    parser.add_argument('--real-time', action='store_true',
                        help='run the nodes free, the simulator paced at real time, instead of in lockstep')
    parser.add_argument('--timeout', type=float, default=300.0, help='wall seconds before giving up')
    return parser.parse_args(argv)


def run_folder(args: argparse.Namespace) -> Path:
    name = Path(args.scenario).stem
    folder = args.output or Path('runs') / f'{datetime.now():%Y%m%d-%H%M%S}-{name}'
    folder.mkdir(parents=True, exist_ok=False)
    return folder.resolve()


@contextmanager
def orchestrator() -> Iterator[Node]:
    """An rclpy node of the demo itself, to wait for subscriptions and call services."""
    rclpy.init()
    node = rclpy.create_node('omnibase_demo')
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def wait_for(node: Node, condition, timeout: float, what: str) -> None:
    if not spin_until(node, condition, timeout):
        raise TimeoutError(f'gave up waiting for {what} after {timeout:.0f} s')


def start_nodes(stack: ExitStack, args: argparse.Namespace, folder: Path) -> dict[str, NodeProcess]:
    """Recorder, controller and player first; the simulator starts paused."""
    logs = folder / 'logs'
    sim_time = {'use_sim_time': True}
    lockstep = {'lockstep': not args.real_time}
    specs: dict[str, tuple[str, str, dict[str, Any]]] = {
        'recorder': ('omnibase_bag', 'recorder', {**sim_time, 'output': str(folder / 'bag')}),
        'controller': ('omnibase_control', 'controller', {**sim_time, **lockstep,
                                                          'control_rate': float(CONTROL_RATE)}),
        'scenario_player': ('omnibase_control', 'scenario_player', {
            **sim_time, **lockstep, 'rate': float(CONTROL_RATE), 'scenario': args.scenario}),
        'simulator': ('omnibase_sim', 'simulator', {
            **lockstep, 'publish_rate': CONTROL_RATE, 'start_paused': True,
            'real_time_factor': 1.0 if args.real_time else 0.0}),
    }
    return {name: stack.enter_context(NodeProcess(package, exe, params=params, log_path=logs / f'{name}.log'))
            for name, (package, exe, params) in specs.items()}


def drive(node: Node, processes: dict[str, NodeProcess], timeout: float) -> float:
    """Resume the simulator once everyone listens, wait for the scenario to end; return wall seconds."""
    wait_for(node, lambda: all(node.count_subscribers(topic) >= count
                               for topic, count in WATCHED_TOPICS.items()), 30.0, 'the nodes to connect')
    resume = node.create_client(Trigger, 'resume')
    wait_for(node, lambda: resume.service_is_ready(), 30.0, 'the simulator')
    if call_until_answered(node, lambda: resume.call_async(Trigger.Request())) is None:
        raise TimeoutError('the simulator did not answer its resume service')
    start = time.monotonic()
    player = processes['scenario_player']
    wait_for(node, lambda: not player.running(), timeout, 'the scenario to end')
    if player.process.returncode != 0:
        raise RuntimeError(f'the scenario player failed:\n{player.output()[-2000:]}')
    return time.monotonic() - start


def stop_nodes(processes: dict[str, NodeProcess]) -> None:
    """The simulator first, so that the recorder sees the last messages; the recorder last."""
    for name in ('simulator', 'controller', 'recorder'):
        processes[name].stop()


def analyse(folder: Path) -> dict[str, Any]:
    with NodeProcess('omnibase_bag', 'analyze', args=[str(folder / 'bag'), '-o', str(folder / 'analysis')],
                     log_path=folder / 'logs' / 'analyze.log') as analysis:
        if analysis.wait(120.0) != 0:
            raise RuntimeError(f'the analysis failed: {analysis.output().strip()[-2000:]}')
    return json.loads((folder / 'analysis' / 'metrics.json').read_text())


def summary(folder: Path, metrics: dict[str, Any], wall: float, scenario: str) -> str:
    tracking = metrics.get('velocity_tracking') or {}
    energy = metrics.get('energy_balance') or {}
    lyapunov = metrics.get('lyapunov') or {}
    clock = (metrics.get('topics') or {}).get('/clock') or {}
    lines = [
        f'omnibase demo: scenario {scenario}, {wall:.1f} s of wall time, {clock.get("count", 0)} physics steps',
        '  velocity tracking RMS: ' + ', '.join(
            f'{axis} {tracking[key]:.4f}' for axis, key in (('vx', 'rms_vx'), ('vy', 'rms_vy'), ('wz', 'rms_wz'))
            if tracking.get(key) is not None) + ' (m/s, m/s, rad/s)',
        f'  energy balance: largest |H - H0 - (supplied - dissipated)| = '
        f'{energy.get("max_abs_residual", float("nan")):.3e} J; net energy supplied '
        f'{energy.get("supplied_energy", 0.0):.3e} J, dissipated {energy.get("dissipated_energy", 0.0):.3e} J',
        f'  Lyapunov function V: largest rise between samples {lyapunov.get("max_increase", 0.0):.3e} J '
        f'({lyapunov.get("increases", 0)} rises, where the command changes)',
        f'  missing topics: {", ".join(metrics.get("missing_topics") or []) or "none"}',
        f'  bag: {folder / "bag"}',
        f'  figures and metrics.json: {folder / "analysis"}',
        f'  node logs: {folder / "logs"}',
    ]
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_sim demo``."""
    args = parse_arguments(sys.argv[1:] if argv is None else argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        folder = run_folder(args)
        os.environ['ROS_LOG_DIR'] = str(folder / 'logs')
        with ExitStack() as stack, orchestrator() as node:
            processes = start_nodes(stack, args, folder)
            wall = drive(node, processes, args.timeout)
            stop_nodes(processes)
        metrics = analyse(folder)
    except (OSError, RuntimeError, TimeoutError) as error:
        print(f'omnibase demo: {error}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('omnibase demo: interrupted', file=sys.stderr)
        return 130
    print(summary(folder, metrics, wall, args.scenario))
    return 0


if __name__ == '__main__':
    sys.exit(main())
