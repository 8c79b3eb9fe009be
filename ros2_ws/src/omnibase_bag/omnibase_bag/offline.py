"""A recorded closed loop replayed offline, through the model and through the control law (no ROS).

- :func:`replay_model` starts :class:`omnibase_model.MidpointIntegrator` from the first recorded
  state and steps it ``physics_rate / publish_rate`` times per control period with the torque the
  simulator applied over that period (``joint_states`` effort at its end), open loop over the whole
  run: the predicted pose and twist at every odometry stamp.
- :func:`replay_pid` runs the sampled PID law of Sec. IV (:class:`omnibase_model.pid.WheelVelocityPid`)
  on the recorded wheel-rate references and measured rates: the torque at every controller stamp
  (a step the controller redid with a late command, stamped as the step, redone from the same state).

Both return the largest deviation from the recording, which a reproduction keeps at round-off.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from omnibase_model import BaseParameters, MidpointIntegrator, momentum_from_twist, output, world_to_chassis
from omnibase_model.pid import PidGains, WheelVelocityPid
from omnibase_ros.contract import CONTROLLER_STATE_TOPIC, JOINT_STATES_TOPIC, ODOM_TOPIC, WHEEL_TORQUE_CMD_TOPIC

from .errors import BagError
from .series import RunSeries, Series

__all__ = ['ModelReplay', 'PidReplay', 'replay_model', 'replay_pid']

Array = NDArray[np.float64]


class ModelReplay(NamedTuple):
    """The model's prediction at the odometry stamps ``t`` (s) and its largest deviations."""

    t: Array
    pose: Array
    """[x, y, yaw] (m, m, rad), shape (n, 3)."""
    twist: Array
    """eta (m/s, m/s, rad/s), shape (n, 3)."""
    max_position_error: float
    max_yaw_error: float
    max_twist_error: float


class PidReplay(NamedTuple):
    """The PID law's torques at the controller stamps ``t`` (s), and the largest deviation (N m)."""

    t: Array
    torque: Array
    max_torque_error: float


def _aligned(series: Series, times: NDArray[np.int64], name: str, in_turn: bool = False) -> NDArray[np.int64]:
    """Rows of ``series`` at exactly the stamps ``times`` (ns); BagError if one is missing.

    Of equal stamps the first (a node may publish a stamp again: the controller repeats an answer,
    sends zero when it stops); ``in_turn``: the n-th time a stamp comes in ``times`` takes its n-th row
    (the torque of a step, then of the step redone).
    """
    index: dict[int, list[int]] = {}
    for k, stamp in enumerate(series.stamp_ns):
        index.setdefault(int(stamp), []).append(k)
    taken: dict[int, int] = {}
    rows = []
    for stamp in times.tolist():
        turn = taken.get(stamp, 0) if in_turn else 0
        taken[stamp] = turn + 1
        candidates = index.get(stamp, ())
        if turn >= len(candidates):
            raise BagError(f'{series.topic} has no sample stamped {stamp * 1e-9:.6f} s to go with {name}')
        rows.append(candidates[turn])
    return np.array(rows, dtype=np.int64)


def replay_model(run: RunSeries, params: BaseParameters, physics_rate: int, publish_rate: int) -> ModelReplay:
    """Integrate the recorded applied torques from the first recorded state (a run without disturbance)."""
    odom, joints = run.get(ODOM_TOPIC), run.get(JOINT_STATES_TOPIC)
    if odom is None or joints is None or not {'position', 'effort'} <= joints.values.keys():
        raise BagError('the model replay needs odom and joint_states with positions and efforts')
    rows = _aligned(joints, odom.stamp_ns, ODOM_TOPIC)
    steps = physics_rate // publish_rate
    integrator = MidpointIntegrator(params, 1.0 / physics_rate)
    x0, y0 = odom['position'][0]
    phi0 = odom['yaw'][0]
    momentum = momentum_from_twist(params, phi0, odom['twist'][0])  # ptilde (19), (1)
    state = [x0, y0, phi0, *momentum.tolist(), *joints['position'][rows[0]].tolist()]
    poses, twists = [state[:3]], [odom['twist'][0]]
    for k in range(1, len(odom)):
        u = [0.0, 0.0, 0.0, *joints['effort'][rows[k]].tolist()]  # torque over the period ending at t_k
        for _ in range(steps):
            integrator.step(state, u)
        poses.append(state[:3])
        twists.append(world_to_chassis(state[2], output(params, np.array(state[:6]))[:3]))  # eta = R qdot (1)
    pose, twist = np.array(poses), np.array(twists)
    yaw_error = np.arctan2(np.sin(pose[:, 2] - odom['yaw']), np.cos(pose[:, 2] - odom['yaw']))
    return ModelReplay(
        odom.t, pose, twist,
        max_position_error=float(np.max(np.abs(pose[:, :2] - odom['position']))),
        max_yaw_error=float(np.max(np.abs(yaw_error))),
        max_twist_error=float(np.max(np.abs(twist - odom['twist']))))


def replay_pid(run: RunSeries, gains: PidGains, torque_limit: float, anti_windup: bool,
               derivative_time_constant: float, first_dt: float) -> PidReplay:
    """The PID law on the recorded references and measured rates; dt from the stamps after the first."""
    state, joints, commands = (run.get(CONTROLLER_STATE_TOPIC), run.get(JOINT_STATES_TOPIC),
                               run.get(WHEEL_TORQUE_CMD_TOPIC))
    if state is None or joints is None or commands is None or 'velocity' not in joints.values:
        raise BagError('the control-law replay needs controller_state, joint_states with velocities and '
                       'wheel_torque_cmd')
    measured_rows = _aligned(joints, state.stamp_ns, CONTROLLER_STATE_TOPIC)
    command_rows = _aligned(commands, state.stamp_ns, CONTROLLER_STATE_TOPIC, in_turn=True)
    pid = WheelVelocityPid(gains, torque_limit=torque_limit, anti_windup=anti_windup,
                           derivative_time_constant=derivative_time_constant)
    torques, stamps = [], state.stamp_ns.tolist()
    dt, before = first_dt, pid.state
    for k, stamp in enumerate(stamps):
        if k and stamp == stamps[k - 1]:  # the step redone with a late command: from the state before it
            pid.restore(before)
        else:
            dt = first_dt if k == 0 else (stamp - stamps[k - 1]) * 1e-9
            before = pid.state
        result = pid.update(joints['velocity'][measured_rows[k]], state['reference'][k], dt)
        torques.append(result.torque)
    torque = np.array(torques)
    error = np.abs(torque - commands['torque'][command_rows])
    return PidReplay(state.t, torque, float(np.max(error)) if error.size else math.nan)
