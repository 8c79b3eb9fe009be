"""A free-running record with steps redone on late commands: the offline PID replay and the V metric.

The record comes from the controller's float form (``WheelController`` with ``restep``); the replay
runs the numpy PID of the model (``WheelVelocityPid``), restoring its state for each redone step.
"""
from __future__ import annotations

import numpy as np

from omnibase_bag.metrics import lyapunov_increase
from omnibase_bag.offline import replay_pid
from omnibase_bag.series import RunSeries, Series
from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.wheel_controller import WheelController
from omnibase_model import BaseParameters, Heading
from omnibase_model.pid import PidGains
from omnibase_ros.contract import CONTROLLER_STATE_TOPIC, JOINT_STATES_TOPIC, WHEEL_TORQUE_CMD_TOPIC

NORTH = Heading(1.0, 0.0)

GAINS = PidGains(kp=0.7, ki=8.75, kd=0.002)
TORQUE_LIMIT = 0.4
TIME_CONSTANT = 0.005
PERIOD_NS = 5_000_000


def _series(topic: str, stamps: list[int], **values) -> Series:
    stamp_ns = np.array(stamps, dtype=np.int64)
    return Series(topic, stamp_ns * 1e-9, stamp_ns * 1e-9, stamp_ns, {k: np.array(v) for k, v in values.items()})


def _free_running_record(seed: int) -> tuple[RunSeries, list[bool]]:
    """The topics a free-running controller publishes, half of its steps redone; and which rows are redone."""
    rng = np.random.default_rng(seed)
    controller = WheelController(BaseParameters(), GAINS, torque_limit=TORQUE_LIMIT,
                                 derivative_time_constant=TIME_CONSTANT)
    joints, states, redone = [], [], []
    previous = None
    for k in range(1, 201):
        stamp = k * PERIOD_NS
        rates = tuple((rng.normal(size=3) * 1.5).tolist())
        joints.append((stamp, rates))
        dt = 0.005 if previous is None else (stamp - previous) / 1e9  # as ControlTiming
        previous = stamp
        states.append((stamp, controller.step(rates, stamp, NORTH, dt)))
        redone.append(False)
        if rng.random() < 0.5:  # a command a millisecond after the state
            arrival = stamp + 1_000_000
            velocity = tuple((rng.normal(size=3) * 0.4).tolist())
            assert controller.submit(VelocityCommand(arrival, 'base_link', velocity), arrival) is None
            states.append((stamp, controller.restep(arrival, NORTH)))
            redone.append(True)
    torque_stamps = [stamp for stamp, _ in states] + [states[-1][0]]  # then one zero torque at shutdown
    torques = [step.pid.torque for _, step in states] + [(0.0, 0.0, 0.0)]
    run = RunSeries({
        JOINT_STATES_TOPIC: _series(JOINT_STATES_TOPIC, [s for s, _ in joints], velocity=[r for _, r in joints]),
        CONTROLLER_STATE_TOPIC: _series(CONTROLLER_STATE_TOPIC, [s for s, _ in states],
                                        reference=[step.reference for _, step in states],
                                        lyapunov=[step.lyapunov for _, step in states]),
        WHEEL_TORQUE_CMD_TOPIC: _series(WHEEL_TORQUE_CMD_TOPIC, torque_stamps, torque=torques),
    }, ())
    return run, redone


def test_the_replay_redoes_the_steps_redone_with_a_late_command() -> None:
    run, redone = _free_running_record(seed=3)
    assert 60 < sum(redone) < 140
    replay = replay_pid(run, GAINS, TORQUE_LIMIT, True, TIME_CONSTANT, 0.005)
    recorded = run.get(WHEEL_TORQUE_CMD_TOPIC)['torque'][:-1]
    assert replay.max_torque_error <= 1e-12
    assert np.max(np.abs(recorded)) > 0.1 and np.any(np.abs(recorded) == TORQUE_LIMIT)  # saturation reached
    again = [k for k, flag in enumerate(redone) if flag]
    changed = np.max(np.abs(recorded[again] - recorded[np.array(again) - 1]), axis=1) > 1e-6
    assert np.mean(changed) > 0.5  # the redone steps' torques differ from the first ones


def test_the_lyapunov_metric_takes_the_redone_step_of_each_stamp() -> None:
    run, redone = _free_running_record(seed=4)
    state = run.get(CONTROLLER_STATE_TOPIC)
    kept = [k for k in range(len(state)) if not (k + 1 < len(state) and redone[k + 1])]
    v = state['lyapunov'][kept]
    rises = np.diff(v)
    metric = lyapunov_increase(state)
    assert metric.increases == int(np.sum(rises > 1e-12 * np.max(np.abs(v))))  # beyond round-off
    assert metric.max_increase == float(np.max(rises))
    assert metric.at_time == float(state.t[kept][int(np.argmax(rises)) + 1])


def test_a_rise_of_v_by_round_off_is_not_counted() -> None:
    """V held at 2 J with its last bit moving (the round-off of a changed order of operations), then one
    real rise: one rise counted, the largest the real one."""
    v = [2.0, np.nextafter(2.0, 3.0), 2.0, np.nextafter(2.0, 3.0), 2.5, 2.4]
    state = _series(CONTROLLER_STATE_TOPIC, [k * PERIOD_NS for k in range(len(v))], lyapunov=v)
    metric = lyapunov_increase(state)
    assert metric.increases == 1 and metric.max_increase == 2.5 - np.nextafter(2.0, 3.0)

