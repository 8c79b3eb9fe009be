"""Closed loop with the real simulator: simulator + controller (+ scenario player), all in lockstep.

Every run starts the three installed executables as ``ros2 run`` would, in lockstep with the
simulator running as fast as it can, so the results are repeatable. Targets are the commands
themselves (velocities to 1 %), closed-form geometry (a circle of radius v / w, a straight line)
and the Lyapunov function of Sec. IV. Settling times and V's growth go to the report through
``record_property`` and are printed (``pytest -s`` shows them).
"""
from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from ros_harness import NodeProcess, call_until_answered, executable, spin_until

RATE = 200  # Hz: the simulator's publish rate = the control period in lockstep = the player's rate
SECOND = 1_000_000_000
RUN_HISTORY = 20_000  # messages per topic the test keeps unread: more than the longest run (9 s at RATE)
PERIOD = SECOND // RATE  # ns


def _simulator_missing() -> str | None:
    try:
        path = executable('omnibase_sim', 'simulator')
    except FileNotFoundError as error:
        return str(error)
    return None if path.is_file() else f'{path} is not installed yet (omnibase_sim simulator)'


pytestmark = [pytest.mark.slow,  # starts processes
              pytest.mark.skipif(_simulator_missing() is not None,
                                 reason=f'needs the simulator executable: {_simulator_missing()}')]


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * SECOND + msg.header.stamp.nanosec


class Run:
    """Messages of one closed-loop run, by stamp (ns)."""

    def __init__(self) -> None:
        self.odom: dict[int, Any] = {}
        self.states: dict[int, Any] = {}

    def periods(self, table: Mapping[int, Any], end: float) -> list[int]:
        """The stamps (ns) of ``table`` up to ``end`` s: every control period from t = 0 when nothing is missing."""
        return sorted(t for t in table if t <= round(end * SECOND))

    def times(self, table: Mapping[int, Any], start: float = 0.0, end: float = math.inf) -> np.ndarray:
        return np.array([t * 1e-9 for t in sorted(table) if start <= t * 1e-9 < end])

    def twist(self, start: float = 0.0, end: float = math.inf) -> np.ndarray:
        """odom twist [vx, vy, wz] (base_link) for stamps in [start, end) s."""
        return np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z]
                         for t, m in sorted(self.odom.items()) if start <= t * 1e-9 < end])

    def pose(self, start: float = 0.0, end: float = math.inf) -> np.ndarray:
        """odom pose [x, y, yaw] (yaw unwrapped) for stamps in [start, end) s."""
        from omnibase_ros.conversions import quaternion_to_yaw
        poses = []
        for t, m in sorted(self.odom.items()):
            if start <= t * 1e-9 < end:
                poses.append([m.pose.pose.position.x, m.pose.pose.position.y,
                              quaternion_to_yaw(m.pose.pose.orientation)])
        poses = np.array(poses)
        poses[:, 2] = np.unwrap(poses[:, 2])
        return poses


@pytest.fixture
def closed_loop(test_node, tmp_path):
    """``run(duration, scenario=None, controller={}, simulator={}, during=None) -> Run``.

    ``scenario`` is YAML text (written to a file) or a shipped name, played in lockstep from sim
    time 0. The simulator starts paused (it publishes t = 0 as soon as it sees the controller) and
    resumes once the controller sees the player and the player sees /clock, and the controller has
    matched this test's controller_state reader, so that no period after t = 0 depends on discovery
    timing. Without a scenario the run lasts ``duration`` s of sim time; ``during(node)`` is called
    before the simulation resumes (to call services).
    """
    from nav_msgs.msg import Odometry
    from omnibase_control.controller_node import ODOM_MATCHED
    from omnibase_sim.simulator_node import peers_matched
    from omnibase_msgs.msg import ControllerState
    started: list[NodeProcess] = []

    def run(duration: float, scenario: str | None = None, controller: Mapping[str, Any] | None = None,
            simulator: Mapping[str, Any] | None = None, during=None) -> Run:
        result = Run()
        # Histories that hold a whole run: a loaded test process that reads late still gets every
        # message (with 100, the lockstep run outran it under two CPU burners and samples were lost).
        subscriptions = [
            test_node.create_subscription(Odometry, 'odom', lambda m: result.odom.__setitem__(stamp_ns(m), m),
                                          RUN_HISTORY),
            test_node.create_subscription(ControllerState, 'controller_state',
                                          lambda m: result.states.__setitem__(stamp_ns(m), m), RUN_HISTORY)]
        sim = NodeProcess('omnibase_sim', 'simulator', params={
            'lockstep': True, 'real_time_factor': 0.0, 'publish_rate': RATE, 'start_paused': True,
            **(simulator or {})})
        control = NodeProcess('omnibase_control', 'controller', params={'lockstep': True, **(controller or {})})
        started.extend([sim, control])
        player = None
        if scenario is not None:
            if '\n' in scenario:
                path = tmp_path / f'scenario_{len(started)}.yaml'
                path.write_text(textwrap.dedent(scenario))
                scenario = str(path)
            player = NodeProcess('omnibase_control', 'scenario_player', params={
                'scenario': scenario, 'lockstep': True, 'rate': float(RATE), 'start_time': 0.0})
            started.append(player)
            # the start-up handshake: nothing runs past t = 0 before every peer is connected
            assert _wait_for_text(test_node, control, 'lockstep: 1 stamped cmd_vel publisher'), control.output()
            assert _wait_for_text(test_node, player, 'lockstep: /clock publisher found'), player.output()
        assert spin_until(test_node, lambda: test_node.count_publishers('odom') > 0
                          and test_node.count_publishers('controller_state') > 0, 30.0)
        # ... and on the simulator's and the controller's side: every reader matched by its writer
        needs = (int(player is not None), 1, 2, 1)  # /clock, joint_states, odom (with this test's) readers; torque writers
        assert spin_until(test_node, lambda: peers_matched(sim.output(), needs)
                          and ODOM_MATCHED.format(1) in control.output(), 30.0), sim.output() + control.output()
        assert _answered_by_the_controller(test_node), control.output()
        if during is not None:
            during(test_node)
        _call_trigger(test_node, 'resume')
        assert spin_until(test_node, lambda: len(result.states) > 0, 30.0), sim.output() + control.output()
        end = round(duration * SECOND)
        done = (lambda: player.process.poll() is not None and max(result.states) >= end) if player else \
            (lambda: max(result.states) >= end)
        assert spin_until(test_node, done, 30.0 + 5.0 * duration), (control.output(), sim.output())
        if player is not None:
            assert player.wait(10.0) == 0, player.output()
        for process in (sim, control):
            process.stop()
        for subscription in subscriptions:
            test_node.destroy_subscription(subscription)
        # No period ran on a timeout: every peer was matched on both sides before t = 0
        late = [line for line in control.log_path.read_text().splitlines()
                if 'lockstep: answering' in line or 'lockstep: a newer joint state' in line]
        late += [line for line in sim.log_path.read_text().splitlines() if 'lockstep: no torque command' in line]
        assert not late, late
        return result

    yield run
    for process in started:
        process.stop()


def _call_trigger(node, service: str) -> None:
    from std_srvs.srv import Trigger
    client = node.create_client(Trigger, service)
    assert client.wait_for_service(timeout_sec=20.0), f'no {service} service'
    response = call_until_answered(node, lambda: client.call_async(Trigger.Request()))
    assert response is not None and response.success, f'{service} did not answer'
    node.destroy_client(client)


def _answered_by_the_controller(node) -> bool:
    """A parameter call the controller answered: it had matched the reader of the answer, and with it
    every subscription this node made before (endpoint announcements arrive in order), controller_state's."""
    from rcl_interfaces.srv import ListParameters
    client = node.create_client(ListParameters, 'controller/list_parameters')
    try:
        return client.wait_for_service(timeout_sec=20.0) and call_until_answered(
            node, lambda: client.call_async(ListParameters.Request())) is not None
    finally:
        node.destroy_client(client)


def _wait_for_text(node, process: NodeProcess, text: str, timeout: float = 20.0) -> bool:
    return spin_until(node, lambda: text in process.output(), timeout)


def settling_time(t: np.ndarray, y: np.ndarray, target: float, band: float) -> float:
    """Time from t[0] after which |y - target| stays within ``band``."""
    outside = np.nonzero(np.abs(y - target) > band)[0]
    return 0.0 if outside.size == 0 else float(t[min(outside[-1] + 1, t.size - 1)] - t[0])


STEPS = '''\
    segments:
      - {duration: 0.2}
      - {duration: 1.2, linear: [0.5, 0.0]}
      - {duration: 0.6}
      - {duration: 1.2, linear: [0.0, 0.5]}
      - {duration: 0.6}
      - {duration: 1.2, angular: 2.0}
      - {duration: 0.6}
      - {duration: 1.2, linear: [0.3, -0.2], angular: 1.0}
      - {duration: 0.6}
      - {duration: 1.6, linear: [0.3, 0.0], angular: 1.5, frame: odom}
'''
STEP_LENGTH = 1.2
STEP_STARTS = {'x': (0.2, (0.5, 0.0, 0.0)), 'y': (2.0, (0.0, 0.5, 0.0)), 'yaw': (3.8, (0.0, 0.0, 2.0)),
               'combined': (5.6, (0.3, -0.2, 1.0))}
STRAFE_SPIN = (7.4, 9.0)  # odom x at 0.3 m/s while spinning at 1.5 rad/s


def test_step_commands_reach_the_velocity_within_one_percent(closed_loop, record_property) -> None:
    run = closed_loop(9.0, STEPS)
    report = {}
    for name, (start, command) in STEP_STARTS.items():
        twist = run.twist(start, start + STEP_LENGTH)
        t = run.times(run.odom, start, start + STEP_LENGTH)
        scale = max(abs(c) for c in command)
        steady = np.max(np.abs(twist[t >= start + STEP_LENGTH - 0.3] - command)) / scale  # the last 0.3 s of the step
        main = int(np.argmax(np.abs(command)))
        settle = settling_time(t, twist[:, main], command[main], 0.02 * scale)
        report[name] = (round(settle, 3), float(f'{100 * steady:.3g}'))
        assert steady < 0.01, f'{name}: steady-state error {100 * steady:.2f} %'
        assert settle < 1.0, f'{name}: settling time {settle:.3f} s'
    record_property('settling_time_2pct_s_and_steady_error_pct', report)
    print(f'\nstep responses (settling time to 2 % in s, steady-state error in %): {report}')
    # strafe while spinning: a fixed-frame command, turned into wheel rates through the pose (3)
    start, end = STRAFE_SPIN
    line, t = run.pose(start + 0.3, end), run.times(run.odom, start + 0.3, end)
    assert np.max(np.abs(line[:, 1] - line[0, 1])) < 0.005  # a straight line along odom x
    assert line[-1, 0] - line[0, 0] == pytest.approx(0.3 * (t[-1] - t[0]), rel=0.01)  # over the stamps' span
    assert line[-1, 2] - line[0, 2] == pytest.approx(1.5 * (t[-1] - t[0]), rel=0.01)


def ramped_path(segments, linear_acceleration: float, angular_acceleration: float, dt: float = 1e-4) -> np.ndarray:
    """Pose [x, y, yaw] of a base following ``segments`` [(duration, v, w)] exactly, speeds ramped.

    The kinematic route to the path: the commanded chassis twist, each speed moving towards its
    target at the controller's acceleration limit, integrated with the midpoint rule.
    """
    x = y = phi = v = w = 0.0
    for duration, v_target, w_target in segments:
        for _ in range(round(duration / dt)):
            v_next = v + float(np.clip(v_target - v, -linear_acceleration * dt, linear_acceleration * dt))
            w_next = w + float(np.clip(w_target - w, -angular_acceleration * dt, angular_acceleration * dt))
            heading = phi + 0.25 * (w + w_next) * dt
            x += 0.5 * (v + v_next) * math.cos(heading) * dt
            y += 0.5 * (v + v_next) * math.sin(heading) * dt
            phi += 0.5 * (w + w_next) * dt
            v, w = v_next, w_next
    return np.array([x, y, phi])


def test_odometry_follows_the_commanded_circle(closed_loop, record_property) -> None:
    from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS
    defaults = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
    limits = defaults['max_linear_acceleration'], defaults['max_angular_acceleration']
    duration = 6.8
    run = closed_loop(duration, 'circle')  # 0.5 m/s and 1 rad/s for 6.283 s, then 0.5 s of rest
    pose = run.pose(0.5, 6.2)  # after the start ramps, within the one turn
    # least-squares circle through the path: x^2 + y^2 = 2 a x + 2 b y + c
    A = np.column_stack([2 * pose[:, 0], 2 * pose[:, 1], np.ones(len(pose))])
    a, b, c = np.linalg.lstsq(A, pose[:, 0] ** 2 + pose[:, 1] ** 2, rcond=None)[0]
    radius = math.sqrt(c + a * a + b * b)
    spread = np.max(np.abs(np.hypot(pose[:, 0] - a, pose[:, 1] - b) - radius))
    # where the ramped command puts the centre: half a metre to the left of the pose at 3 s
    at_3s = ramped_path([(3.0, 0.5, 1.0)], *limits)
    centre = at_3s[:2] + 0.5 * np.array([-math.sin(at_3s[2]), math.cos(at_3s[2])])
    end = run.pose(end=duration)[-1]  # stamped by the run's end, not the last one delivered
    expected_end = ramped_path([(6.283, 0.5, 1.0), (0.5, 0.0, 0.0)], *limits)
    record_property('circle_radius_m', radius)
    print(f'\ncircle: radius {radius:.4f} m (0.5 commanded), centre ({a:.4f}, {b:.4f}) (ramped command: '
          f'{np.round(centre, 4).tolist()}), spread {spread:.2e} m, end pose {np.round(end, 4).tolist()} '
          f'(ramped command: {np.round(expected_end, 4).tolist()})')
    assert radius == pytest.approx(0.5, rel=0.01)  # v / w
    assert spread < 0.002  # a circle, not a spiral
    assert math.hypot(a - centre[0], b - centre[1]) < 0.003
    assert np.max(np.abs(end - expected_end)) < 0.01  # one full turn, back where the command leads


def test_regulation_to_rest_lyapunov_function_does_not_grow(closed_loop, record_property) -> None:
    """Zero reference, no disturbance, no saturation: V of the sampled loop must decay monotonically."""
    from geometry_msgs.msg import Twist
    from omnibase_msgs.srv import ResetState

    def push_the_base(node) -> None:
        client = node.create_client(ResetState, 'reset')
        assert client.wait_for_service(timeout_sec=20.0)
        request = ResetState.Request(x=0.3, y=-0.2, yaw=0.7, twist=Twist())
        request.twist.linear.x, request.twist.linear.y, request.twist.angular.z = 0.2, 0.1, 0.5
        response = call_until_answered(node, lambda: client.call_async(request))
        assert response is not None and response.success, 'reset did not answer'
        node.destroy_client(client)

    unsaturated = {'max_wheel_torque': 1000.0}  # the largest limit: no torque saturates
    duration = 2.5
    run = closed_loop(duration, controller={**unsaturated, 'cmd_vel_type': 'twist'},
                      simulator={'max_wheel_torque': 1000.0},  # the simulator's largest limit (finite)
                      during=push_the_base)
    # The reset landed while the simulator was paused: the state of t = 0 is the pushed one; by
    # stamp, every period of the run follows it, however DDS delivered them.
    stamps = run.periods(run.states, duration)
    assert stamps == list(range(0, round(duration * SECOND) + 1, PERIOD))
    v = np.array([run.states[t].lyapunov for t in stamps])
    at_2s = run.states[2 * SECOND].lyapunov
    assert v[0] > 1e-3  # pushed
    growth = float(np.max(np.diff(v)) / v[0])
    record_property('max_V_increase_over_V0', growth)
    print(f'\nregulation: V0 = {v[0]:.4f} J, largest one-period increase {growth:.2e} V0, V after 2 s {at_2s:.2e} J')
    assert growth < 1e-6  # the discretisation allowance (measured: V decreases at every period)
    assert at_2s < 1e-6 * v[0]  # 2 s later: at rest


AW_STEPS = '''\
    segments:
      - {duration: 0.3}
      - {duration: 0.8, linear: [0.1, 0.0]}
      - {duration: 0.8}
      - {duration: 1.6, linear: [0.6, 0.0]}
'''


def test_anti_windup_keeps_the_overshoot_from_growing(closed_loop, record_property) -> None:
    """A short (0.1 m/s) and a long (0.6 m/s) saturated transient, with and without anti-windup."""
    overshoot = {}
    for anti_windup in (True, False):
        run = closed_loop(3.5, AW_STEPS, controller={'anti_windup': anti_windup, 'max_wheel_torque': 0.3,
                                                     'max_linear_acceleration': 1e4})
        saturated = sum(any(m.saturated) for t, m in run.states.items() if 1.9 <= t * 1e-9 < 3.5)
        assert saturated > 100  # the long step does saturate (its periods by stamp, not the run's tail)
        short = run.twist(0.3, 1.1)[:, 0].max() / 0.1 - 1.0
        long = run.twist(1.9, 3.5)[:, 0].max() / 0.6 - 1.0
        overshoot[anti_windup] = (round(float(short), 4), round(float(long), 4))
    record_property('overshoot_short_long', overshoot)
    print(f'\novershoot (short, long saturated transient): anti-windup on {overshoot[True]}, off {overshoot[False]}')
    (short_on, long_on), (short_off, long_off) = overshoot[True], overshoot[False]
    assert long_on <= short_on + 0.01  # no growth with anti-windup
    assert long_off > short_off + 0.1 and long_off > 10 * long_on  # windup without it


def test_lockstep_runs_are_repeatable(closed_loop) -> None:
    scenario = '''\
        segments:
          - {duration: 0.1}
          - {duration: 0.7, linear: [0.3, -0.2], angular: 1.0}
          - {duration: 0.2}
    '''
    first, second = closed_loop(1.0, scenario), closed_loop(1.0, scenario)
    common = first.periods(first.states, 1.0)
    assert common == second.periods(second.states, 1.0) == list(range(0, SECOND + 1, PERIOD))  # every period
    differing = [t for t in common if list(first.states[t].torque) != list(second.states[t].torque)]
    assert not differing, (f'{len(differing)} of {len(common)} periods differ, from t = {differing[0] * 1e-9:.3f} s: '
                           f'{list(first.states[differing[0]].torque)} vs {list(second.states[differing[0]].torque)}; '
                           f'stamps only in one run: {sorted(set(first.states) ^ set(second.states))[:5]}')  # bit for bit
