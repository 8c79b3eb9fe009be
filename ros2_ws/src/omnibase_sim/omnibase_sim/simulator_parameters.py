"""The simulator's parameters, declared once from this table (``config/simulator.yaml`` lists them).

Physical parameters, the initial pose, ``physics_rate`` (it fixes the discrete model), the modes,
the topics and the simulated joint-state hardware are read-only after start; the publishing rates,
the real-time factor, the limits, the timeouts, the watchdog's action and the covariances may
change at run time.  Every number has a finite range: the
physical ones within what the model integrates without overflow, the input bounds (``max_*``)
within what a base can meet.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from omnibase_ros.contract import EFFORT_COMMANDS_TOPIC, ODOM_TOPIC, TORQUE_INTERFACES, WHEEL_TORQUE_CMD_TOPIC
from omnibase_ros.odometry_parameters import ODOMETRY_PARAMETERS
from omnibase_ros.parameters import ParameterSpec
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from rclpy.exceptions import NameValidationException
from rclpy.expand_topic_name import expand_topic_name
from rclpy.validate_full_topic_name import validate_full_topic_name

from .input_checks import MAX_YAW
from .simulation import TIMEOUT_ACTIONS

__all__ = ['MIN_REAL_TIME_FACTOR', 'SIMULATOR_PARAMETERS', 'lockstep_conflict', 'rate_conflict', 'topic_name_problem']

MIN_REAL_TIME_FACTOR = 1e-3
"""Smallest paced real-time factor: one physics step of 1 ms then lasts a wall second."""


def rate_conflict(physics_rate: int, publish_rate: int) -> str | None:
    """Why ``publish_rate`` cannot go with ``physics_rate``, or None.

    State messages go out every ``physics_rate / publish_rate`` physics steps (one control period
    in lockstep), so the division must be exact.
    """
    if publish_rate > physics_rate or physics_rate % publish_rate:
        return f'publish_rate {publish_rate} Hz must divide physics_rate {physics_rate} Hz'
    return None


def topic_name_problem(name: str) -> str | None:
    """Why ``name`` is not a ROS topic name (relative, absolute, ``~/`` or ``{node}`` ones are), or None."""
    try:
        validate_full_topic_name(expand_topic_name(name, 'simulator', '/'))
    except (NameValidationException, ValueError) as error:
        reason = str(error).splitlines()[0].split(', at /')[0].rstrip(':')
        for prefix in (f"topic name '{name}' is invalid: ", 'Invalid topic name: '):
            reason = reason.removeprefix(prefix)
        return f"'{name}' is not a ROS topic name: {reason}"
    return None


def _optional_topic(name: str) -> str | None:
    return topic_name_problem(name) if name else None


def lockstep_conflict(values: Mapping[str, Any]) -> str | None:
    """Why the start values cannot run in lockstep (one line naming every conflicting parameter), or None.

    Lockstep waits, at each control period, for the torque command stamped with its state's time,
    and the controller for the joint state of each period: a Float64MultiArray has no stamp, and a
    delayed or dropped joint state would stall the protocol.
    """
    if not values['lockstep']:
        return None
    reasons = []
    if values['torque_input'] == 'float64_array':
        reasons.append('torque_input float64_array has no stamp, and lockstep waits for the torque command '
                       'stamped with each state time (use wheel_torque_cmd)')
    for name, what in (('joint_state_delay', 'delayed'), ('joint_state_drop', 'dropped')):
        if values[name] > 0.0:
            reasons.append(f'{name} {values[name]:g} > 0: lockstep needs every joint state at its own time, '
                           f'none {what}')
    return 'lockstep: ' + '; '.join(reasons) if reasons else None


def _below_one(fraction: float) -> str | None:
    return None if fraction < 1.0 else f'{fraction} is not below 1 (every joint state would be dropped)'


def _real_time_factor(factor: float) -> str | None:
    if 0.0 < factor < MIN_REAL_TIME_FACTOR:
        return f'{factor} is neither 0 (unpaced) nor >= {MIN_REAL_TIME_FACTOR}'
    return None


def _bound(name: str, default: float, description: str, maximum: float) -> ParameterSpec:
    return ParameterSpec(name, float, default, description, minimum=0.0, exclusive_minimum=True,
                         maximum=maximum)


SIMULATOR_PARAMETERS: tuple[ParameterSpec, ...] = PHYSICAL_PARAMETERS + (
    ParameterSpec('initial_x', float, 0.0, 'start position x in odom (m)', minimum=-1e6, maximum=1e6,
                  read_only=True),
    ParameterSpec('initial_y', float, 0.0, 'start position y in odom (m)', minimum=-1e6, maximum=1e6,
                  read_only=True),
    ParameterSpec('initial_yaw', float, 0.0, 'start yaw in odom (rad)', minimum=-MAX_YAW, maximum=MAX_YAW,
                  read_only=True),
    ParameterSpec('physics_rate', int, 1000, 'integration rate (Hz): dt = 1 / physics_rate of sim time',
                  minimum=1, maximum=100_000, read_only=True),
    ParameterSpec('publish_rate', int, 100,
                  'rate of odom, joint_states, energy, rolling_forces, /tf (Hz of sim time); '
                  'must divide physics_rate; one control period in lockstep',
                  minimum=1, maximum=100_000),
    ParameterSpec('clock_period_steps', int, 1,
                  '/clock goes out every clock_period_steps physics steps and with every state message; 1: every '
                  'step; physics_rate / publish_rate: once per state message (lockstep: once per control period), '
                  'which spares every node on sim time most /clock wake-ups',
                  minimum=1, maximum=100_000),
    ParameterSpec('real_time_factor', float, 1.0,
                  f'sim seconds per wall second, 0 or >= {MIN_REAL_TIME_FACTOR}; 0 runs as fast as possible',
                  minimum=0.0, maximum=1000.0, check=_real_time_factor),
    ParameterSpec('steps_per_wakeup', int, 10,
                  'physics steps run per wake-up of the paced physics thread, which takes torque commands once '
                  'per wake-up; fewer wake-ups cost less CPU, and sim time leads the wall clock by up to '
                  'steps_per_wakeup - 1 steps (10: one wake-up per state message at the default rates)',
                  minimum=1, maximum=100),
    ParameterSpec('thread_priority', int, 50,
                  'SCHED_FIFO priority (1-99) of the physics thread while paced (real_time_factor > 0); '
                  '0 keeps normal scheduling; needs CAP_SYS_NICE or an rtprio limit, else one log line',
                  minimum=0, maximum=99, read_only=True),
    ParameterSpec('start_paused', bool, False,
                  'start paused (use the resume or step service); the first state goes out on resume',
                  read_only=True),
    ParameterSpec('lockstep', bool, False,
                  'after each control period wait for the torque command stamped with its time',
                  read_only=True),
    ParameterSpec('lockstep_timeout', float, 2.0,
                  'wall time (s) to wait for that command before going on with the held torque',
                  minimum=0.0, exclusive_minimum=True, maximum=3600.0),
    ParameterSpec('torque_input', str, 'wheel_torque_cmd',
                  'message of the wheel torques: wheel_torque_cmd (omnibase_msgs/WheelTorqueCommand, stamped; '
                  'lockstep needs it) or float64_array (std_msgs/Float64MultiArray, 3 entries in joint order, as '
                  "ros2_control's effort_controllers/JointGroupEffortController takes them)",
                  choices=tuple(TORQUE_INTERFACES), read_only=True),
    ParameterSpec('torque_topic', str, '',
                  f'topic of the wheel torques; empty: {WHEEL_TORQUE_CMD_TOPIC} for wheel_torque_cmd, '
                  f'{EFFORT_COMMANDS_TOPIC} for float64_array', read_only=True, check=_optional_topic),
    ParameterSpec('command_timeout', float, 0.1,
                  'sim time (s) a torque command is held; then command_timeout_action (zero torque or the brake)',
                  minimum=0.0, exclusive_minimum=True, maximum=3600.0),
    ParameterSpec('command_timeout_action', str, 'coast',
                  "what the wheels get while no torque command is held (before the first, after a reset, and "
                  "once the held one is older than command_timeout): coast = zero torque; brake = a driver's "
                  'short-circuit brake, -brake_damping Omega_r per wheel (dissipated, as the axle friction); '
                  'the next command releases it',
                  choices=TIMEOUT_ACTIONS),
    ParameterSpec('brake_damping', float, 0.05,
                  'c, damping of each braked wheel (N m s/rad): it feels -c Omega_r besides -b Omega_r',
                  minimum=0.0, exclusive_minimum=True, maximum=100.0),
    _bound('max_wheel_torque', 2.0, 'wheel motor torque limit (N m); larger commands are clipped', 1000.0),
    _bound('max_disturbance_force', 1000.0,
           'largest |F| (N) of a disturbance wrench (force.x, y, z); larger ones are dropped with a warning', 1e6),
    _bound('max_disturbance_torque', 100.0,
           'largest |tau| (N m) of a disturbance wrench (torque.x, y, z); larger ones are dropped with a warning',
           1e5),
    _bound('max_reset_position', 1e6, 'largest |x| and |y| (m) a reset may set; |yaw| <= pi', 1e6),
    _bound('max_reset_speed', 100.0, 'largest |(v_x, v_y, v_z)| (m/s) a reset may set', 1e4),
    _bound('max_reset_yaw_rate', 100.0, 'largest |(omega_x, omega_y, omega_z)| (rad/s) a reset may set', 1e4),
    ParameterSpec('disturbance_duration', float, 0.1,
                  'sim time (s) each wrench received on disturbance is applied for',
                  minimum=0.0, exclusive_minimum=True, maximum=3600.0),
    ParameterSpec('frame_prefix', str, '', 'prepended to frame ids and joint names (multi-robot)',
                  read_only=True),
    ParameterSpec('odom_topic', str, ODOM_TOPIC,
                  'topic of the ground-truth odometry (nav_msgs/Odometry); relative names resolve in the node '
                  'namespace (ground_truth/odom when the controller publishes odom from the wheels)',
                  read_only=True, check=topic_name_problem),
    ParameterSpec('publish_tf', bool, True, 'broadcast odom -> base_link on /tf (when tf2_msgs exists)',
                  read_only=True),
    ParameterSpec('publish_wheel_tf', bool, True,
                  'with publish_tf, also base_link -> wheel_i_link from the wheel angles on /tf; false when '
                  'robot_state_publisher does it from robot_description and joint_states', read_only=True),
    *ODOMETRY_PARAMETERS,
    ParameterSpec('encoder_resolution', int, 0,
                  'counts per wheel revolution of simulated encoders; 0: joint_states has the exact angles and '
                  'rates; N: positions floor(theta / s) s with s = 2 pi / N, velocities the differences of '
                  'consecutive positions over their stamp interval (0 at the first state and after a reset)',
                  minimum=0, maximum=1_000_000_000, read_only=True),
    ParameterSpec('joint_state_noise', float, 0.0,
                  'standard deviation (rad/s) of the Gaussian noise added to each joint_states velocity, seeded '
                  'by noise_seed; 0: none', minimum=0.0, maximum=1000.0, read_only=True),
    ParameterSpec('noise_seed', int, 0,
                  'seed of the joint-state noise and drops (random.Random, Box-Muller in IEEE operations: the '
                  'same draws on every machine)', minimum=0, maximum=2**63 - 1, read_only=True),
    ParameterSpec('joint_state_delay', float, 0.0,
                  'sim time (s) from a joint state\'s measurement (its stamp) to its publication, at the first '
                  'state instant at or after stamp + delay (whole publish periods); 0: none; not with lockstep',
                  minimum=0.0, maximum=1.0, read_only=True),
    ParameterSpec('joint_state_drop', float, 0.0,
                  'fraction in [0, 1) of joint_states messages not published, drawn per message from noise_seed; '
                  'not with lockstep', minimum=0.0, maximum=1.0, read_only=True, check=_below_one),
    ParameterSpec('diagnostics_period', float, 10.0,
                  'wall time (s) between diagnostics (log line and /diagnostics): late steps, real-time factor',
                  minimum=0.1, maximum=3600.0, read_only=True),
)

