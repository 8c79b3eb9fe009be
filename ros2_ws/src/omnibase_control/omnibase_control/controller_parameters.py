"""Every parameter of the controller node, declared once (config/controller.yaml mirrors it).

The physical parameters are :data:`omnibase_ros.physical_parameters.PHYSICAL_PARAMETERS`, as the
simulator's; the reasoning behind the default gains and limits is in ``config/controller.yaml``.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from omnibase_model.pid import MAX_GAINS, PidGains
from omnibase_ros.contract import CHASSIS_FRAME, FIXED_FRAME, TORQUE_INTERFACES, WHEEL_JOINTS
from omnibase_ros.odometry_parameters import ODOMETRY_PARAMETERS
from omnibase_ros.parameters import ParameterSpec
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS, base_parameters

from .command_limits import CommandLimits
from .wheel_controller import MAX_JOINT_RATE
from .gain_design import gain_problem

__all__ = ['CONTROLLER_PARAMETERS', 'GAIN_NAMES', 'LIMIT_NAMES', 'base_parameters', 'change_problem',
           'command_limits', 'pid_gains', 'start_problem']

LIMIT_NAMES = ('max_linear_velocity', 'max_angular_velocity', 'max_linear_acceleration',
               'max_angular_acceleration', 'max_wheel_speed')
GAIN_NAMES = ('kp', 'ki', 'kd')


def _three_names(names: tuple[str, ...]) -> str | None:
    if len(names) != 3 or len(set(names)) != 3 or not all(names):
        return f'needs 3 different joint names (wheels 1, 2, 3), got {list(names)}'
    return None


def _one_or_three(value: list[float]) -> str | None:
    return None if len(value) in (1, 3) else f'needs 1 value (all wheels) or 3 (wheels 1, 2, 3), got {len(value)}'


def _positive(name: str, default: Any, description: str, **extra: Any) -> ParameterSpec:
    kind = list if isinstance(default, list) else float
    return ParameterSpec(name, kind, default, description, minimum=0.0, exclusive_minimum=True, **extra)


def _limit(name: str, default: float, description: str, maximum: float) -> ParameterSpec:
    """A limit of the command or the torque: finite, its largest value far beyond any base."""
    return _positive(name, default, description, maximum=maximum)


CONTROLLER_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('lockstep', bool, False,
                  'LOCKSTEP protocol: the answer to each joint state waits for its odom and stamped cmd_vel',
                  read_only=True),
    _positive('control_rate', 200.0, 'expected joint_states rate (Hz): the controller steps once per joint state '
              'with dt from the state stamps; 1/control_rate is the dt of the first step and after a gap, '
              'and the period the gains are checked at', maximum=10000.0, read_only=True),
    _positive('lockstep_timeout', 2.0, 'lockstep: wall time (s) to wait for a stamped cmd_vel or odom before '
              'answering a joint state anyway (logged)', maximum=60.0),
    ParameterSpec('cmd_vel_type', str, 'auto', 'message type of cmd_vel; auto follows the publishers and logs it',
                  choices=('auto', 'twist', 'twist_stamped'), read_only=True),
    ParameterSpec('command_frame', str, CHASSIS_FRAME,
                  'frame of commands without a frame_id (Twist, or TwistStamped with an empty frame_id): '
                  'base_link = chassis velocity eta* (REP 105), odom = fixed-frame velocity qdot*; '
                  'a TwistStamped naming odom or base_link is taken in that frame',
                  choices=(CHASSIS_FRAME, FIXED_FRAME)),
    ParameterSpec('frame_prefix', str, '', 'prefix of the frame ids and joint names (multi-robot)', read_only=True),
    ParameterSpec('wheel_joints', tuple, list(WHEEL_JOINTS),
                  'the joint_states names of wheels 1, 2, 3 (the order of E), after frame_prefix; joint_states may '
                  'list other joints too, in any order', check=_three_names, read_only=True),
    ParameterSpec('publish_odom', bool, False,
                  'publish odom from the wheels (odom_source) and take the pose of fixed-frame commands from it '
                  'instead of subscribing to odom', read_only=True),
    ParameterSpec('odom_source', str, 'position',
                  'what the odometry integrates: position (wheel angles, exact for a twist constant over a state '
                  'interval; the velocities where the joint states carry no positions) or velocity',
                  choices=('position', 'velocity'), read_only=True),
    ParameterSpec('publish_odom_tf', bool, False,
                  'with publish_odom, also odom -> base_link on /tf (when tf2_msgs exists)', read_only=True),
    *ODOMETRY_PARAMETERS,
    ParameterSpec('torque_output', str, 'wheel_torque_cmd',
                  'wheel_torque_cmd: omnibase_msgs/WheelTorqueCommand stamped with the state it answers; '
                  'float64_array: std_msgs/Float64MultiArray in joint order, as ros2_control\'s '
                  'effort_controllers/JointGroupEffortController takes (no stamp: not with lockstep)',
                  choices=tuple(TORQUE_INTERFACES), read_only=True),
    ParameterSpec('torque_topic', str, '', 'topic of the torques; empty: wheel_torque_cmd, or '
                  'effort_controller/commands for float64_array', read_only=True),
    _positive('cmd_vel_timeout', 0.5, 'a command older than this (s) is replaced by zero and the base brakes; '
              'stamped commands older than this on arrival are dropped', maximum=3600.0),
    _positive('joint_state_timeout', 0.25, 'free running: without joint_states for this long (s) the torque '
              'output stops (one zero command); a longer gap between two state stamps is not taken as dt',
              maximum=3600.0),
    _positive('max_joint_rate', 200.0, 'largest wheel rate (rad/s) a joint state may report; states beyond '
              'it are refused (warning)', maximum=MAX_JOINT_RATE),
    _positive('kp', [0.7, 0.7, 0.7], 'K_P per wheel (N m s/rad): 1 value or 3', maximum=MAX_GAINS['kp'], check=_one_or_three),
    _positive('ki', [8.75, 8.75, 8.75], 'K_I per wheel (N m/rad): 1 value or 3', maximum=MAX_GAINS['ki'], check=_one_or_three),
    _positive('kd', [0.002, 0.002, 0.002], 'K_D per wheel (N m s^2/rad, an added wheel inertia): 1 value or 3',
              maximum=MAX_GAINS['kd'], check=_one_or_three),
    ParameterSpec('derivative_time_constant', float, 0.005,
                  'first-order filter of the D term, on the measured wheel rates (s); 0 = unfiltered',
                  minimum=0.0, maximum=1.0, read_only=True),
    ParameterSpec('thread_priority', int, 40,
                  'SCHED_FIFO priority (1-99) of the executor and middleware threads, so that a loaded machine '
                  'does not delay the answers (below the simulator physics thread\'s 50); 0 keeps normal '
                  'scheduling; needs CAP_SYS_NICE or an rtprio limit, else one log line',
                  minimum=0, maximum=99, read_only=True),
    ParameterSpec('anti_windup', bool, True, 'hold the integral while a wheel torque saturates', read_only=True),
    _limit('max_wheel_torque', 1.0, 'torque saturation of each wheel (N m)', 1e3),
    _limit('max_linear_velocity', 1.0, 'planar speed limit of the command (m/s), direction kept', 1e2),
    _limit('max_angular_velocity', 3.0, 'yaw-rate limit of the command (rad/s)', 1e3),
    _limit('max_linear_acceleration', 2.0, 'planar acceleration limit of the command (m/s^2)', 1e4),
    _limit('max_angular_acceleration', 8.0, 'yaw acceleration limit of the command (rad/s^2)', 1e5),
    _limit('max_wheel_speed', 25.0, 'wheel-rate limit (rad/s): all three references scale together',
           MAX_JOINT_RATE),
    _limit('reject_linear_velocity', 10.0, 'commands with a planar speed above this (m/s) are ignored (warning)',
           1e3),
    _limit('reject_angular_velocity', 30.0, 'commands with a yaw rate above this (rad/s) are ignored (warning)',
           1e4),
    *PHYSICAL_PARAMETERS,
)


def _triple(values: list[float]) -> tuple[float, float, float]:
    return (values[0],) * 3 if len(values) == 1 else (values[0], values[1], values[2])


def pid_gains(values: Mapping[str, Any]) -> PidGains:
    """PidGains from the kp, ki, kd parameter values (1 value broadcast to the 3 wheels)."""
    return PidGains(*(_triple(values[name]) for name in GAIN_NAMES))


def command_limits(values: Mapping[str, Any]) -> CommandLimits:
    """CommandLimits from the limit parameter values."""
    return CommandLimits(**{name: values[name] for name in LIMIT_NAMES})


def start_problem(values: Mapping[str, Any]) -> str | None:
    """Why the start values cannot go together, or None: an array output has no stamp to answer lockstep."""
    if values['lockstep'] and values['torque_output'] == 'float64_array':
        return 'torque_output float64_array carries no stamp: lockstep needs wheel_torque_cmd'
    return None


def change_problem(values: Mapping[str, Any]) -> str | None:
    """Why the parameter values after a change must be refused as a whole, or None.

    The gains must give a stable sampled closed loop at 1 / control_rate
    (:func:`omnibase_control.gain_design.gain_problem`).
    """
    problem = gain_problem(base_parameters(values), pid_gains(values), 1.0 / values['control_rate'],
                           values['derivative_time_constant'])
    return None if problem is None else f'{", ".join(GAIN_NAMES)}: {problem}'
