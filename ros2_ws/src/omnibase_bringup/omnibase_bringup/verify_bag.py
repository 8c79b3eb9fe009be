"""``ros2 run omnibase_bringup verify_bag BAG ...``: replay recorded runs and compare, for a user's CI.

Two checks per bag, each against what the bag recorded:

- **the control law, offline**: the controller's float form (:class:`~omnibase_control.wheel_controller.WheelController`)
  on the recorded inputs.  A lockstep bag is fed as the lockstep node feeds it (each joint state
  with the commands stamped up to it, the heading of its odom, dt from the stamps) and must give
  the recorded torques; any other bag with ``controller_state`` (free running, a real base) gets
  the sampled PID law on its recorded references and measured rates (a redone step from the state
  before it).  Needs the controller's parameters (``run_parameters.yaml`` in the bag folder).
- **the closed loop, live** (bags from omnibase's simulator in lockstep, whose run parameters say
  so): a fresh simulator and controller started with the bag's run parameters, driven by the
  recorded ``cmd_vel`` through ``replay`` in lockstep; every message they publish on the recorded
  topics (odom, joint_states, energy, rolling_forces, wheel_torque_cmd, controller_state) up to one
  control period after the last command is compared with the recorded one.

Comparisons are bit for bit unless ``--tolerance TOPIC=ABS`` relaxes a topic (absolute, on every
float field): what a bag from another plant or another build of the controller needs.  A
difference names the first message and field that differ, the last stamp at which everything was
equal, the platform the bag was recorded on and the one replaying it.  Exit status 0 when every
bag agrees, 1 when one differs, 2 for bad arguments or a bag that cannot be checked.  The nodes run
on ``ROS_DOMAIN_ID`` if it is set, else on a domain of their own (101-200), on this host only.
"""
from __future__ import annotations

import itertools
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from omnibase_bag.compare import Comparison, Difference, compare_messages
from omnibase_bag.errors import BagError
from omnibase_bag.platform_info import PLATFORM_RECORD, describe_platform, platform_line
from omnibase_bag.reader import BagReader
from omnibase_bag.run_parameters import RUN_PARAMETERS_FILE, read_run_parameters
from omnibase_bag.series import RunSeries, read_series
from omnibase_ros.contract import (CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC, JOINT_STATES_TOPIC,
                                   ODOM_TOPIC, ROLLING_FORCES_TOPIC, WHEEL_TORQUE_CMD_TOPIC)

from .cli import OneLineParser
from .orchestration import CONTROLLER, SIMULATOR, STARTUP_TIMEOUT, private_domain

__all__ = ['LIVE_TOPICS', 'LiveRun', 'OfflineCheck', 'check_control_law', 'live_lockstep_run', 'main']

LIVE_TOPICS = tuple('/' + topic for topic in (ODOM_TOPIC, JOINT_STATES_TOPIC, ENERGY_TOPIC, ROLLING_FORCES_TOPIC,
                                               WHEEL_TORQUE_CMD_TOPIC, CONTROLLER_STATE_TOPIC))
"""The topics the live replay compares (those the bag holds)."""
_RUN_TIMEOUT = 120.0  # s of wall time for one live replay
_names = itertools.count()


class OfflineCheck(NamedTuple):
    """The control law on the recorded inputs against the recorded torques."""

    how: str
    """'lockstep controller' or 'PID law on the recorded references'."""
    compared: int
    first_difference: Difference | None
    last_equal_ns: int | None


def _controller(values: Mapping[str, Any]):
    from omnibase_control.controller_parameters import base_parameters, command_limits, pid_gains
    from omnibase_control.wheel_controller import WheelController
    return WheelController(
        base_parameters(values), pid_gains(values), limits=command_limits(values),
        torque_limit=values['max_wheel_torque'], anti_windup=values['anti_windup'],
        derivative_time_constant=values['derivative_time_constant'], command_timeout=values['cmd_vel_timeout'],
        reject_linear_velocity=values['reject_linear_velocity'], reject_angular_velocity=values['reject_angular_velocity'],
        max_joint_rate=values.get('max_joint_rate', 1e4))


def _lockstep_torques(run: RunSeries, values: Mapping[str, Any]) -> list[tuple[int, tuple[float, float, float]]]:
    """The torque the lockstep controller gives each recorded joint state, in turn."""
    from omnibase_control.inputs import odometry_heading
    from omnibase_control.velocity_commands import VelocityCommand
    controller = _controller(values)
    commands, joints, odom = (run.get(name) for name in (CMD_VEL_TOPIC, JOINT_STATES_TOPIC, ODOM_TOPIC))
    headings = {stamp: odometry_heading(q) for stamp, q in zip(odom.stamp_ns.tolist(), odom['orientation'].tolist())}
    pending = list(zip(commands.stamp_ns.tolist(), commands['twist'].tolist(), commands['fixed_frame'].tolist()))
    torques, previous = [], None
    for stamp, rates in zip(joints.stamp_ns.tolist(), joints['velocity'].tolist()):
        while pending and pending[0][0] <= stamp:
            command_stamp, twist, fixed = pending.pop(0)
            controller.submit(VelocityCommand(command_stamp, 'odom' if fixed else 'base_link', tuple(twist)), stamp)
        dt = 1.0 / values['control_rate'] if previous is None else (stamp - previous) * 1e-9
        previous = stamp
        torques.append((stamp, controller.step(tuple(rates), stamp, headings.get(stamp), dt).pid.torque))
    return torques


def _law_torques(run: RunSeries, values: Mapping[str, Any]) -> list[tuple[int, tuple[float, float, float]]]:
    """The sampled PID law (float form) on each recorded reference and measured rate, a redone step
    (its stamp again) from the state before it."""
    from omnibase_control.controller_parameters import pid_gains
    from omnibase_model.pid import ScalarWheelVelocityPid
    pid = ScalarWheelVelocityPid(pid_gains(values), torque_limit=values['max_wheel_torque'],
                                 anti_windup=values['anti_windup'],
                                 derivative_time_constant=values['derivative_time_constant'])
    state, joints = run.get(CONTROLLER_STATE_TOPIC), run.get(JOINT_STATES_TOPIC)
    measured = dict(zip(joints.stamp_ns.tolist(), joints['velocity'].tolist()))
    torques, stamps, before = [], state.stamp_ns.tolist(), pid.state
    dt = 1.0 / values['control_rate']
    for k, (stamp, reference) in enumerate(zip(stamps, state['reference'].tolist())):
        if k and stamp == stamps[k - 1]:
            pid.restore(before)
        else:
            dt = dt if k == 0 else (stamp - stamps[k - 1]) * 1e-9
            before = pid.state
        rates = measured.get(stamp)
        if rates is None:
            raise BagError(f'{JOINT_STATES_TOPIC} has no state stamped {stamp * 1e-9:.3f} s for the controller step')
        torques.append((stamp, pid.update(tuple(rates), tuple(reference), dt).torque))
    return torques


def check_control_law(run: RunSeries, values: Mapping[str, Any], tolerance: float = 0.0) -> OfflineCheck:
    """The offline check of the module docstring; BagError when the bag lacks what it needs."""
    needed = (JOINT_STATES_TOPIC, WHEEL_TORQUE_CMD_TOPIC) + ((CMD_VEL_TOPIC, ODOM_TOPIC) if values.get('lockstep')
                                                              else (CONTROLLER_STATE_TOPIC,))
    missing = [name for name in needed if run.get(name) is None]
    if missing:
        raise BagError(f"the control-law check needs {', '.join(missing)}")
    lockstep = bool(values.get('lockstep'))
    replayed = _lockstep_torques(run, values) if lockstep else _law_torques(run, values)
    recorded: dict[tuple[int, int], list[float]] = {}
    turns: dict[int, int] = {}
    torques = run.get(WHEEL_TORQUE_CMD_TOPIC)
    for stamp, torque in zip(torques.stamp_ns.tolist(), torques['torque'].tolist()):
        turns[stamp] = turns.get(stamp, -1) + 1
        recorded[(stamp, turns[stamp])] = torque  # a repeated stamp: a redone step (or the shutdown zero)
    turns.clear()
    last_equal = None
    last_recorded = max(stamp for stamp, _ in recorded)
    replayed = [(stamp, torque) for stamp, torque in replayed if stamp <= last_recorded]  # the recording's end
    for stamp, torque in replayed:
        turns[stamp] = turns.get(stamp, -1) + 1
        expected = recorded.get((stamp, turns[stamp]))
        if expected is None:
            return OfflineCheck(_how(lockstep), len(replayed), Difference(
                WHEEL_TORQUE_CMD_TOPIC, stamp, '(message)', 'not recorded', 'replayed'), last_equal)
        for i, (a, b) in enumerate(zip(expected, torque)):
            if not (a == b if tolerance == 0.0 else abs(a - b) <= tolerance) and not (math.isnan(a) and math.isnan(b)):
                return OfflineCheck(_how(lockstep), len(replayed), Difference(
                    '/' + WHEEL_TORQUE_CMD_TOPIC, stamp, f'torque[{i}]', a, b), last_equal)
        last_equal = stamp
    return OfflineCheck(_how(lockstep), len(replayed), None, last_equal)


def _how(lockstep: bool) -> str:
    return 'the lockstep controller' if lockstep else 'the PID law on the recorded references'


class LiveRun(NamedTuple):
    """What a live lockstep replay published: decoded messages by topic, and the nodes' logs."""

    messages: dict[str, list[tuple[int, Any]]]
    logs: str


def live_lockstep_run(node: Any, bag: Path, topics: Mapping[str, str], until_ns: int,
                      timeout: float = _RUN_TIMEOUT) -> LiveRun:
    """A fresh simulator and controller with the bag's run parameters, in a namespace of their own,
    driven in lockstep by the recorded cmd_vel; every message on ``topics`` ({name: type}: the
    simulator's state topics and the controller's outputs) until each reaches ``until_ns``.  The
    simulator resumes once the nodes' logs show every connection matched on both sides, this node's
    readers included.  RuntimeError with the logs when the run does not get there."""
    from rclpy.qos import QoSProfile
    from rclpy.serialization import deserialize_message
    from std_srvs.srv import Trigger
    from omnibase_bag.message_types import message_class
    from omnibase_control.controller_node import ODOM_MATCHED, OUTPUTS_MATCHED
    from omnibase_ros.conversions import time_to_ns
    from omnibase_ros.processes import NodeProcess
    from omnibase_ros.spinning import call_until_answered, spin_until
    from omnibase_sim.simulator_node import peers_matched

    namespace = f'/verify{os.getpid()}_{next(_names)}'
    raw: dict[str, list[bytes]] = {topic: [] for topic in topics}
    subscriptions = [node.create_subscription(message_class(type_name), namespace + topic, raw[topic].append,
                                              QoSProfile(depth=100_000), raw=True)
                     for topic, type_name in topics.items()]
    params_file = bag / RUN_PARAMETERS_FILE
    processes = []

    def reached() -> bool:  # every topic has its message of until_ns (the controller answers after the state)
        return all(datas and time_to_ns(deserialize_message(datas[-1], message_class(topics[topic])).header.stamp)
                   >= until_ns for topic, datas in raw.items())

    def output() -> str:
        return '\n'.join(f'--- {Path(p.command[0]).name}\n{p.output()[-3000:]}' for p in processes)

    try:
        processes.append(NodeProcess('omnibase_bag', 'replay', args=[str(bag)], params={'topics': '/cmd_vel', 'lockstep': True},
                                     remaps={'/cmd_vel': f'{namespace}/cmd_vel'}))
        processes.append(simulator := NodeProcess('omnibase_sim', 'simulator', namespace=namespace, params_file=params_file))
        processes.append(controller := NodeProcess('omnibase_control', 'controller', namespace=namespace,
                                                   params_file=params_file))

        def matched() -> bool:  # both sides of every connection, this node's readers too, as the nodes' logs say
            return (peers_matched(simulator.output(), (1, 2, 2, 1, 1, 1)) and ODOM_MATCHED.format(1) in controller.output()
                    and OUTPUTS_MATCHED.format(2, 1) in controller.output()
                    and 'lockstep: 1 stamped cmd_vel publisher(s)' in controller.output())
        if not spin_until(node, matched, STARTUP_TIMEOUT):
            raise RuntimeError(f'the replayed nodes did not connect within {STARTUP_TIMEOUT:.0f} s\n{output()}')
        client = node.create_client(Trigger, f'{namespace}/resume')
        try:
            if not client.wait_for_service(timeout_sec=STARTUP_TIMEOUT):
                raise RuntimeError(f'no resume service\n{output()}')
            answer = call_until_answered(node, lambda: client.call_async(Trigger.Request()))
            if answer is None or not answer.success:
                raise RuntimeError(f'the simulator did not resume\n{output()}')
        finally:
            node.destroy_client(client)
        if not spin_until(node, reached, timeout):
            raise RuntimeError(f'the replayed odometry did not reach {until_ns * 1e-9:.3f} s in {timeout:.0f} s\n{output()}')
        logs = output()
    finally:
        for process in reversed(processes):
            process.stop()
        for subscription in subscriptions:
            node.destroy_subscription(subscription)
    messages = {}
    for topic, datas in raw.items():
        cls = message_class(topics[topic])
        decoded = [deserialize_message(data, cls) for data in datas]
        messages[topic] = [(time_to_ns(message.header.stamp), message) for message in decoded]
    return LiveRun(messages, logs)


def recorded_messages(reader: BagReader, topics: Sequence[str]) -> dict[str, list[tuple[int, Any]]]:
    """The decoded messages of ``topics`` in the bag, with their header stamps, in recorded order."""
    from omnibase_bag.message_types import decode
    from omnibase_ros.conversions import time_to_ns
    messages: dict[str, list[tuple[int, Any]]] = {topic: [] for topic in topics}
    for message in reader.messages(list(topics)):
        decoded = decode(message)
        messages[message.topic].append((time_to_ns(decoded.header.stamp), decoded))
    return messages


def _tolerances(texts: Sequence[str]) -> dict[str, float]:
    tolerances = {}
    for text in texts:
        topic, _, value = text.partition('=')
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not topic or not (0.0 <= number < math.inf):
            raise ValueError(f"--tolerance '{text}': expected TOPIC=ABS with ABS a finite number >= 0")
        tolerances['/' + topic.strip('/')] = number
    return tolerances


def _platform(reader: BagReader) -> str:
    recorded = reader.records.get(PLATFORM_RECORD)
    return platform_line(recorded) if recorded else 'not recorded (a bag from before omnibase recorded it)'


def _report(title: str, compared: str, difference: Difference | None, last_equal: int | None) -> list[str]:
    if difference is None:
        return [f'  {title}: {compared} equal']
    last = 'none' if last_equal is None else f'{last_equal * 1e-9:.3f} s'
    return [f'  {title}: DIFFERS: {difference.describe()}; last stamp equal everywhere before it: {last}']


def verify(node: Any, bag: Path, tolerances: Mapping[str, float], offline_only: bool) -> tuple[bool, list[str]]:
    """Both checks of ``bag``: (whether everything agreed, the report lines). BagError when it cannot be checked."""
    reader = BagReader(bag)
    run = read_series(reader)
    parameters = read_run_parameters(bag)
    if CONTROLLER not in parameters:
        raise BagError(f'{bag / RUN_PARAMETERS_FILE}: no controller section; the checks need its parameters')
    lines = [f'verify_bag: {bag}', f'  recorded on: {_platform(reader)}']
    offline = check_control_law(run, parameters[CONTROLLER], tolerances.get('/' + WHEEL_TORQUE_CMD_TOPIC, 0.0))
    agreed = offline.first_difference is None
    lines += _report(f'control law offline ({offline.how})', f'{offline.compared} torque commands',
                     offline.first_difference, offline.last_equal_ns)
    simulator = parameters.get(SIMULATOR, {})
    if offline_only or not (simulator.get('lockstep') and simulator.get('start_paused')):
        lines.append('  closed loop live: not replayed (' + ('--offline' if offline_only else
                     'not a lockstep bag of omnibase\'s simulator') + ')')
    else:
        topics = {topic: reader.topics[topic].type for topic in LIVE_TOPICS if topic in reader.topics}
        if '/' + ODOM_TOPIC not in topics:
            raise BagError(f'the live replay needs /{ODOM_TOPIC} (recorded without a namespace)')
        period = 10**9 // simulator['publish_rate']
        until = int(run.get(CMD_VEL_TOPIC).stamp_ns.max()) + period  # the last command's effect
        live = live_lockstep_run(node, bag, topics, until)
        comparison: Comparison = compare_messages(recorded_messages(reader, topics), live.messages, until, tolerances)
        agreed = agreed and comparison.equal
        counts = ', '.join(f'{count} {topic}' for topic, count in comparison.compared.items())
        lines += _report('closed loop live (lockstep)', counts, comparison.first_difference, comparison.last_equal_ns)
    if not agreed:
        lines.append(f'  replaying on: {platform_line(describe_platform())}')
    return agreed, lines


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bringup verify_bag``."""
    parser = OneLineParser(prog='verify_bag', description=__doc__.splitlines()[0])
    parser.add_argument('bags', nargs='+', type=Path, help='bag directories (each with its run_parameters.yaml)')
    parser.add_argument('--tolerance', action='append', default=[], metavar='TOPIC=ABS',
                        help='compare the floats of TOPIC within ABS instead of bit for bit (repeatable)')
    parser.add_argument('--offline', action='store_true', help='only the control-law check (no nodes started)')
    args = parser.parse_args(argv)
    try:
        tolerances = _tolerances(args.tolerance)
    except ValueError as error:
        parser.error(str(error))
    for bag in args.bags:
        if not bag.is_dir():
            parser.error(f'{bag}: no such bag directory')
    os.environ.setdefault('ROS_DOMAIN_ID', str(private_domain()))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    rclpy.init()
    node = rclpy.create_node(f'verify_bag_{os.getpid()}')
    failed = unusable = 0
    try:
        for bag in args.bags:
            try:
                agreed, lines = verify(node, bag.resolve(), tolerances, args.offline)
            except (BagError, RuntimeError, KeyError) as error:
                print(f'verify_bag: {bag}: cannot be checked: {error}', file=sys.stderr)
                unusable += 1
                continue
            print('\n'.join(lines), flush=True)
            failed += not agreed
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(f'verify_bag: {len(args.bags)} bag(s): {len(args.bags) - failed - unusable} agree, {failed} differ'
          + (f', {unusable} could not be checked' if unusable else ''))
    return 2 if unusable else int(failed > 0)


if __name__ == '__main__':
    raise SystemExit(main())
