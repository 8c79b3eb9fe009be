"""The simulator process with ros2_control-style inputs, a braking watchdog and driver-like joint states.

Driven from a test node through the step service (paused), so that every assertion is on stamps and
counts by stamp, never on when DDS delivers: the offline Simulation (tested against closed forms in
``test_brake.py`` and ``test_joint_state_sensor.py``) is the reference for what the process publishes.
"""
from __future__ import annotations

import math
import random
import signal

import pytest

from ros_harness import Collector, NodeProcess, call_until_answered, spin_until

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.slow
from omnibase_model import BaseParameters  # noqa: E402
from omnibase_ros.conversions import time_to_ns  # noqa: E402
from omnibase_sim.simulation import Simulation  # noqa: E402
from rclpy.duration import Duration  # noqa: E402

MS = 1_000_000
PHYSICAL = {'wheel_friction': 0.002}
PARAMS = BaseParameters(wheel_friction=0.002)
TORQUE = [0.12, -0.05, 0.08]


def _offline(steps: int, every: int, torque=TORQUE, **kwargs) -> dict[int, object]:
    """Snapshots by stamp of the offline Simulation holding ``torque`` from step 0, one every ``every`` steps."""
    sim = Simulation(PARAMS, 1000, command_timeout=10.0, **kwargs)
    if torque is not None:
        sim.command(torque)
        sim.latch()
    snaps = {0: sim.snapshot()}
    for k in range(1, steps + 1):
        sim.step()
        if k % every == 0:
            snaps[sim.time_ns] = sim.snapshot()
    return snaps


def _twist(msg) -> tuple[float, float, float]:
    return msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z


def _stamps(collector: Collector) -> list[int]:
    return [time_to_ns(m.header.stamp) for m in collector.messages]


def _by_stamp(collector: Collector) -> dict[int, object]:
    return {time_to_ns(m.header.stamp): m for m in collector.messages}


def _wait_for_log(process: NodeProcess, words: str, node, timeout: float = 15.0) -> bool:
    return spin_until(node, lambda: words in process.output(), timeout)


# --- std_msgs/Float64MultiArray torques (ros2_control's JointGroupEffortController) ---------------

def _array_publisher(client, topic: str):
    from std_msgs.msg import Float64MultiArray
    publisher = client.node.create_publisher(Float64MultiArray, f'/{client.namespace}/{topic}', 10)
    assert client.spin_until(lambda: publisher.get_subscription_count() > 0), 'the simulator does not subscribe'
    return publisher


def _send(publisher, message) -> None:
    publisher.publish(message)
    assert publisher.wait_for_all_acked(Duration(seconds=10.0)), 'the simulator did not take the command'


def test_float64_array_torques_move_the_base_as_wheel_torque_commands_do(simulator) -> None:
    from std_msgs.msg import Float64MultiArray
    runs = {}
    for torque_input in ('float64_array', 'wheel_torque_cmd'):
        process, client = simulator(torque_input=torque_input, start_paused=True, publish_rate=100,
                                    command_timeout=10.0, **PHYSICAL)
        client.wait_for_services()
        if torque_input == 'float64_array':
            _send(_array_publisher(client, 'effort_controller/commands'), Float64MultiArray(data=TORQUE))
        else:
            client.wait_for_command_link()
            client.publish_torque(TORQUE)
            assert client.torque_pub.wait_for_all_acked(Duration(seconds=10.0))
        client.step(300)
        client.message_at(client.joints, 300 * MS)
        client.message_at(client.odom, 300 * MS)
        runs[torque_input] = (_by_stamp(client.odom), _by_stamp(client.joints))
        if torque_input == 'float64_array':
            assert 'torques as Float64MultiArray on' in process.output()
        assert process.stop(signal.SIGTERM) == 0
    offline = _offline(300, 10)
    odom, joints = runs['float64_array']
    for stamp, snap in offline.items():
        assert tuple(joints[stamp].position) == tuple(snap.wheel_angles), stamp  # bit for bit
        assert tuple(joints[stamp].velocity) == tuple(snap.observed.wheel_rates), stamp
        assert list(joints[stamp].effort) == (TORQUE if stamp else [0.0, 0.0, 0.0])
        assert _twist(odom[stamp]) == snap.observed.twist
    other_odom, other_joints = runs['wheel_torque_cmd']
    assert [_twist(odom[s]) for s in offline] == [_twist(other_odom[s]) for s in offline]
    assert [tuple(joints[s].position) for s in offline] == [tuple(other_joints[s].position) for s in offline]


def test_bad_arrays_are_refused_with_a_warning_naming_the_field_and_the_node_goes_on(simulator) -> None:
    from omnibase_msgs.msg import WheelTorqueCommand
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray
    process, client = simulator(torque_input='float64_array', torque_topic='motors/effort', start_paused=True,
                                publish_rate=1000, command_timeout=10.0, max_wheel_torque=0.5)
    client.wait_for_services()
    publisher = _array_publisher(client, 'motors/effort')
    _send(publisher, Float64MultiArray(data=[0.1, 0.1, 0.1]))
    steps = client.step(1).step_count
    assert list(client.message_at(client.joints, steps * MS).effort) == [0.1, 0.1, 0.1]
    bad = [
        (Float64MultiArray(data=[0.2, 0.2]), "'data': needs 3 entries"),
        (Float64MultiArray(data=[math.nan, 0.2, 0.2]), "'data[0]'"),
        (Float64MultiArray(data=[0.2, 0.2, 0.2, 0.2]), None),
        (Float64MultiArray(data=[0.2, -math.inf, 0.2]), None),
        (serialize_message(WheelTorqueCommand(torque=[0.2, 0.2, 0.2])), None),  # bytes of another type
        (b'\x00\x01\x00\x00\xff\xff\xff\x7f', None),  # a dimension count no message holds
    ]
    for message, words in bad:  # one at a time: each step call takes what arrived before it
        _send(publisher, message)
        steps = client.step(1).step_count
        assert list(client.message_at(client.joints, steps * MS).effort) == [0.1, 0.1, 0.1], message
        if words:
            assert _wait_for_log(process, words, client.node), process.output()
    assert 'dropped /' + client.namespace + '/motors/effort' in process.output()
    _send(publisher, Float64MultiArray(data=[1e308, -1e308, 0.25]))  # finite: clipped, as a WheelTorqueCommand
    steps = client.step(1).step_count
    assert list(client.message_at(client.joints, steps * MS).effort) == [0.5, -0.5, 0.25]
    assert _wait_for_log(process, 'clipped', client.node)
    _send(publisher, Float64MultiArray(data=[0.2, -0.2, 0.3]))
    steps = client.step(1).step_count
    assert list(client.message_at(client.joints, steps * MS).effort) == [0.2, -0.2, 0.3]
    assert all(math.isfinite(v) for msg in client.odom.messages for v in _twist(msg))
    assert process.running() and 'Traceback' not in process.output()


# --- start-up refusals and the odometry topic -------------------------------------------------------

@pytest.mark.parametrize('params, name', [
    ({'torque_input': 'float64_array'}, 'torque_input float64_array has no stamp'),
    ({'joint_state_delay': 0.02}, 'joint_state_delay 0.02 > 0'),
    ({'joint_state_drop': 0.1}, 'joint_state_drop 0.1 > 0'),
], ids=['float64-array', 'delay', 'drop'])
def test_lockstep_refuses_what_its_protocol_cannot_take_with_one_line_and_exit_code_2(simulator, params, name) -> None:
    process, _ = simulator(lockstep=True, **params)
    assert process.process.wait(timeout=60) == 2
    lines = [line for line in process.output().splitlines() if 'lockstep' in line]
    assert len(lines) == 1 and name in lines[0], process.output()
    assert 'Traceback' not in process.output()


@pytest.mark.parametrize('params, name', [
    ({'odom_topic': '1odom'}, 'odom_topic'), ({'torque_topic': 'a//b'}, 'torque_topic'),
    ({'joint_state_drop': 1.0}, 'joint_state_drop'), ({'command_timeout_action': 'hold'}, 'command_timeout_action'),
], ids=['odom-topic', 'torque-topic', 'drop-1', 'action'])
def test_invalid_start_values_of_the_new_parameters_stop_the_node_with_a_reason(simulator, params, name) -> None:
    process, _ = simulator(**params)
    assert process.process.wait(timeout=60) == 2
    assert name in process.output()


def test_lockstep_takes_encoder_counts_and_noise(simulator) -> None:
    process, client = simulator(lockstep=True, real_time_factor=0.0, encoder_resolution=4096, joint_state_noise=0.01)
    client.wait_for_services()
    client.wait_for_command_link()
    answered = 0

    def answer() -> bool:
        nonlocal answered
        while answered < min(len(client.joints), 10):
            client.publish_torque([0.05, 0.05, 0.05], client.joints.messages[answered].header.stamp)
            answered += 1
        return len(client.joints) > 10

    assert client.spin_until(answer), process.output()
    assert _stamps(client.joints)[:11] == [k * 10 * MS for k in range(11)]
    assert process.running()


def test_odometry_goes_to_odom_topic(simulator) -> None:
    from nav_msgs.msg import Odometry
    ground_truth = Collector()
    process, client = simulator(odom_topic='ground_truth/odom', start_paused=True, publish_rate=100)
    subscription = client.node.create_subscription(Odometry, f'/{client.namespace}/ground_truth/odom', ground_truth,
                                                   100)
    # As SimClient.wait_for_services, but without odom: once a parameter call is answered, the simulator
    # has matched the subscriptions announced before it.
    assert client.spin_until(lambda: subscription.get_publisher_count() > 0)
    assert client.parameters.wait_for_services(timeout_sec=30.0)
    assert call_until_answered(client.node, client.parameters.list_parameters) is not None
    client.step(30)
    assert client.spin_until(lambda: _stamps(ground_truth) == [0, 10 * MS, 20 * MS, 30 * MS])
    assert client.node.count_publishers(f'/{client.namespace}/odom') == 0 and not client.odom.messages


# --- the braking watchdog ------------------------------------------------------------------------

def test_brake_decelerates_the_base_as_the_offline_simulation_and_the_action_changes_at_run_time(simulator) -> None:
    from geometry_msgs.msg import Twist
    process, client = simulator(start_paused=True, publish_rate=100, command_timeout_action='brake',
                                brake_damping=0.05, **PHYSICAL)
    client.wait_for_services()
    twist = Twist()
    twist.linear.x, twist.linear.y, twist.angular.z = 0.3, -0.1, 0.5
    assert client.call('reset', x=0.0, y=0.0, yaw=0.0, twist=twist).success
    client.step(200)
    offline = _offline(200, 10, torque=None, twist=(0.3, -0.1, 0.5), timeout_action='brake', brake_damping=0.05)
    for stamp, snap in offline.items():
        assert _twist(client.message_at(client.odom, stamp)) == snap.observed.twist, stamp
        energy = client.message_at(client.energy, stamp)
        assert energy.dissipated_energy == snap.dissipated_energy and abs(energy.balance_residual) < 1e-9
    assert abs(_twist(client.message_at(client.odom, 200 * MS))[2]) < 0.5 * 0.5  # braked
    for name, value, words in (('command_timeout_action', 'hold', 'not one of'), ('brake_damping', 0.0, 'must be >')):
        result, = client.set_parameters(**{name: value})
        assert not result.successful and words in result.reason, result.reason
    result, = client.set_parameters(command_timeout_action='coast')
    assert result.successful
    before = _twist(client.message_at(client.odom, 200 * MS))
    client.step(100)
    after = _twist(client.message_at(client.odom, 300 * MS))
    r, L = PARAMS.wheel_radius, PARAMS.base_radius
    c_phi, m33 = 3 * 0.002 * L * L / (r * r), PARAMS.base_inertia + 3 * PARAMS.wheel_inertia * L * L / (r * r)
    assert after[2] == pytest.approx(before[2] * math.exp(-0.1 * c_phi / m33), rel=1e-5)  # coasting: b alone


# --- driver-like joint states ----------------------------------------------------------------------

def test_encoder_positions_are_whole_counts_below_the_offline_angles_velocities_their_differences(simulator) -> None:
    counts = 2048
    step = 2 * math.pi / counts
    process, client = simulator(start_paused=True, publish_rate=100, command_timeout=10.0,
                                encoder_resolution=counts, **PHYSICAL)
    client.wait_for_services()
    client.wait_for_command_link()
    client.publish_torque(TORQUE)
    assert client.torque_pub.wait_for_all_acked(Duration(seconds=10.0))
    client.step(300)
    offline = _offline(300, 10)
    joints = {stamp: client.message_at(client.joints, stamp) for stamp in offline}
    turned = 0
    for stamp, snap in offline.items():
        for position, angle in zip(joints[stamp].position, snap.wheel_angles):
            assert position == round(position / step) * step
            assert 0.0 <= angle - position < step * (1 + 1e-9)
            turned += round(position / step) != 0
        odom = client.message_at(client.odom, stamp)
        assert _twist(odom) == snap.observed.twist  # odom stays exact
    assert turned > 50
    stamps = sorted(joints)
    assert list(joints[0].velocity) == [0.0, 0.0, 0.0]
    for before, after in zip(stamps, stamps[1:]):
        period = (after - before) / 1e9
        assert list(joints[after].velocity) == [(p - q) / period for p, q in
                                                zip(joints[after].position, joints[before].position)]


def _noisy_rest(simulator, seed: int) -> list[float]:
    process, client = simulator(start_paused=True, publish_rate=1000, joint_state_noise=0.05, noise_seed=seed)
    client.wait_for_services()
    client.step(400)
    client.message_at(client.joints, 400 * MS)
    assert all(list(m.position) == [0.0, 0.0, 0.0] for m in client.joints.messages)  # at rest, exact
    assert all(_twist(m) == (0.0, 0.0, 0.0) for m in client.odom.messages)
    values = [v for m in sorted(client.joints.messages, key=lambda m: time_to_ns(m.header.stamp)) for v in m.velocity]
    process.stop()
    return values


def test_noise_on_the_velocities_has_the_standard_deviation_asked_for_and_the_seed_fixes_its_bits(simulator) -> None:
    first, again, other = _noisy_rest(simulator, 7), _noisy_rest(simulator, 7), _noisy_rest(simulator, 8)
    n = len(first)
    assert n == 3 * 401
    mean = math.fsum(first) / n
    std = math.sqrt(math.fsum((v - mean) ** 2 for v in first) / (n - 1))
    assert abs(mean) < 5 * 0.05 / math.sqrt(n) and abs(std - 0.05) < 5 * 0.05 / math.sqrt(2 * n)
    assert [v.hex() for v in first] == [v.hex() for v in again]
    assert sum(a != b for a, b in zip(first, other)) == n


def test_delayed_and_dropped_joint_states_by_stamp(simulator) -> None:
    """Each state stamped t goes out once sim time reached t + delay, a seeded fraction never; the
    other state topics carry every stamp at once."""
    delay_ms, drop, seed, periods = 30, 0.25, 5, 60
    process, client = simulator(start_paused=True, physics_rate=1000, publish_rate=100, command_timeout=10.0,
                                joint_state_delay=delay_ms / 1000, joint_state_drop=drop, noise_seed=seed,
                                **PHYSICAL)
    client.wait_for_services()
    client.wait_for_command_link()
    client.publish_torque(TORQUE)
    assert client.torque_pub.wait_for_all_acked(Duration(seconds=10.0))
    rng = random.Random(seed)  # the documented draws: one uniform per measured state, dropped below `drop`
    kept = [k * 10 * MS for k in range(periods + 1) if not rng.random() < drop]
    for i in range(1, periods + 1):
        client.step(10)
        now = i * 10 * MS
        client.message_at(client.odom, now)  # undelayed
        due = {stamp for stamp in kept if stamp + delay_ms * MS <= now}
        assert client.spin_until(lambda: due <= set(_stamps(client.joints))), (now, sorted(due))
        assert all(stamp + delay_ms * MS <= now for stamp in _stamps(client.joints)), now  # none early
    assert _stamps(client.joints) == [s for s in kept if s + delay_ms * MS <= periods * 10 * MS]
    lost = periods + 1 - len(kept)
    assert abs(lost - drop * (periods + 1)) < 5 * math.sqrt((periods + 1) * drop * (1 - drop))
    assert lost > 0
    everything = [k * 10 * MS for k in range(periods + 1)]
    for collector in (client.odom, client.energy, client.rolling):
        client.message_at(collector, periods * 10 * MS)
        assert sorted(_stamps(collector)) == everything
    offline = _offline(periods * 10, 10)
    for msg in client.joints.messages:  # the values of the time they are stamped with
        snap = offline[time_to_ns(msg.header.stamp)]
        assert tuple(msg.position) == tuple(snap.wheel_angles) and tuple(msg.velocity) == snap.observed.wheel_rates
    assert 'joint states delay 0.03 s, drop 0.25' in process.output()
