"""The simulator's parameters, declared once from this table (``config/simulator.yaml`` lists them).

Physical parameters, the initial pose, ``physics_rate`` (it fixes the discrete model) and the
modes are read-only after start; the publishing rates, the real-time factor, the limits, the
timeouts and the covariances may change at run time.  Every number has a finite range: the
physical ones within what the model integrates without overflow, the input bounds (``max_*``)
within what a base can meet.
"""
from __future__ import annotations

from omnibase_ros.parameters import ParameterSpec
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS

from .input_checks import MAX_YAW

__all__ = ['MIN_REAL_TIME_FACTOR', 'SIMULATOR_PARAMETERS', 'rate_conflict']

MIN_REAL_TIME_FACTOR = 1e-3
"""Smallest paced real-time factor: one physics step of 1 ms then lasts a wall second."""


def _six_values(values: list[float]) -> str | None:
    return None if len(values) == 6 else f'needs 6 values (x, y, z, roll, pitch, yaw), got {len(values)}'


def rate_conflict(physics_rate: int, publish_rate: int) -> str | None:
    """Why ``publish_rate`` cannot go with ``physics_rate``, or None.

    State messages go out every ``physics_rate / publish_rate`` physics steps (one control period
    in lockstep), so the division must be exact.
    """
    if publish_rate > physics_rate or physics_rate % publish_rate:
        return f'publish_rate {publish_rate} Hz must divide physics_rate {physics_rate} Hz'
    return None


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
    ParameterSpec('command_timeout', float, 0.1,
                  'sim time (s) a torque command is held; older commands fall back to zero torque',
                  minimum=0.0, exclusive_minimum=True, maximum=3600.0),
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
    ParameterSpec('publish_tf', bool, True, 'broadcast odom -> base_link on /tf (when tf2_msgs exists)',
                  read_only=True),
    ParameterSpec('publish_wheel_tf', bool, True,
                  'with publish_tf, also base_link -> wheel_i_link from the wheel angles on /tf; false when '
                  'robot_state_publisher does it from robot_description and joint_states', read_only=True),
    ParameterSpec('pose_covariance_diagonal', list, [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
                  'odom pose covariance diagonal (x, y, z, roll, pitch, yaw)',
                  minimum=0.0, maximum=1e12, check=_six_values),
    ParameterSpec('twist_covariance_diagonal', list, [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
                  'odom twist covariance diagonal (vx, vy, vz, wx, wy, wz)',
                  minimum=0.0, maximum=1e12, check=_six_values),
    ParameterSpec('diagnostics_period', float, 10.0,
                  'wall time (s) between diagnostics (log line and /diagnostics): late steps, real-time factor',
                  minimum=0.1, maximum=3600.0, read_only=True),
)

