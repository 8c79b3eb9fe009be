"""The names the omnibase nodes agree on: topics, frames and joints, in one place (no ROS here).

Topic names are relative, so that a namespace moves a whole base, except ``/clock``, ``/tf``
and ``/diagnostics``, which stay global.  Frames follow REP 105 (``odom`` fixed, ``base_link``
chassis), joints are ``wheel_1_joint`` to ``wheel_3_joint`` in the order of the paper's E; both
take an optional ``frame_prefix`` for several robots in one tf tree.
"""
from __future__ import annotations

__all__ = ['CHASSIS_FRAME', 'CLOCK_TOPIC', 'CMD_VEL_TOPIC', 'CONTROLLER_STATE_TOPIC', 'DIAGNOSTICS_TOPIC',
           'DISTURBANCE_TOPIC', 'EFFORT_COMMANDS_TOPIC', 'EMERGENCY_STOP_TOPIC', 'ENERGY_TOPIC', 'FIXED_FRAME',
           'GROUND_TRUTH_ODOM_TOPIC', 'JOINT_STATES_TOPIC', 'ODOM_TOPIC',
           'ROBOT_DESCRIPTION_TOPIC', 'ROLLING_FORCES_TOPIC', 'STATE_TOPICS', 'TF_TOPIC', 'TORQUE_INTERFACES',
           'WHEEL_JOINTS', 'WHEEL_TORQUE_CMD_TOPIC', 'torque_topic', 'wheel_joint_names', 'wheel_link']

CLOCK_TOPIC = '/clock'
TF_TOPIC = '/tf'
DIAGNOSTICS_TOPIC = '/diagnostics'
CMD_VEL_TOPIC = 'cmd_vel'
JOINT_STATES_TOPIC = 'joint_states'
ODOM_TOPIC = 'odom'
ENERGY_TOPIC = 'energy'
ROLLING_FORCES_TOPIC = 'rolling_forces'
WHEEL_TORQUE_CMD_TOPIC = 'wheel_torque_cmd'
CONTROLLER_STATE_TOPIC = 'controller_state'
DISTURBANCE_TOPIC = 'disturbance'
ROBOT_DESCRIPTION_TOPIC = 'robot_description'
GROUND_TRUTH_ODOM_TOPIC = 'ground_truth/odom'
"""Where bringup puts the simulator's exact odometry when the controller publishes ``odom`` from the wheels."""
EFFORT_COMMANDS_TOPIC = 'effort_controller/commands'
"""ros2_control's ``effort_controllers/JointGroupEffortController`` named ``effort_controller``: a
std_msgs/Float64MultiArray of the wheel torques in joint order."""
TORQUE_INTERFACES = {'wheel_torque_cmd': WHEEL_TORQUE_CMD_TOPIC, 'float64_array': EFFORT_COMMANDS_TOPIC}
"""How wheel torques travel (the controller's ``torque_output``, the simulator's ``torque_input``),
with the default topic of each: omnibase_msgs/WheelTorqueCommand (stamped) or std_msgs/Float64MultiArray."""
EMERGENCY_STOP_TOPIC = 'emergency_stop'
"""std_msgs/Bool: true stops the base (the controller brakes to rest and holds zero torque)."""

STATE_TOPICS = (JOINT_STATES_TOPIC, ODOM_TOPIC, ENERGY_TOPIC, ROLLING_FORCES_TOPIC)
"""What the simulator publishes at each state instant (besides ``/clock`` and ``/tf``)."""


def torque_topic(interface: str, topic: str) -> str:
    """The topic of the wheel torques: ``topic``, or the default of ``interface`` (a key of
    :data:`TORQUE_INTERFACES`) when it is empty."""
    return topic or TORQUE_INTERFACES[interface]


FIXED_FRAME = 'odom'
"""REP 105's world-fixed frame: the pose, and fixed-frame velocity commands."""
CHASSIS_FRAME = 'base_link'
"""REP 105's chassis frame: the twist eta, and what ``cmd_vel`` means."""

WHEEL_JOINTS = ('wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint')
"""Wheel joints in the order of E."""


def wheel_joint_names(frame_prefix: str = '') -> tuple[str, str, str]:
    """The wheel joints as ``joint_states`` names them, after ``frame_prefix``."""
    first, second, third = (frame_prefix + name for name in WHEEL_JOINTS)
    return first, second, third


def wheel_link(joint_name: str) -> str:
    """The link a wheel joint turns (``wheel_1_joint`` -> ``wheel_1_link``)."""
    return joint_name.removesuffix('_joint') + '_link'
