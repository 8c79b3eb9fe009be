"""The wiring of omnibase on a real base, and of the simulator behind the same interfaces.

A real three-omni-wheel base under ros2_control offers two topics: ``joint_states`` from
``joint_state_broadcaster`` (every joint, any order, position and velocity) and an effort
``JointGroupEffortController`` taking ``std_msgs/Float64MultiArray`` on ``<name>/commands``.  Nobody
there publishes ``odom`` but the drive controller, so the controller computes it from the wheels.
The simulator, to stand in for such a base, takes the same arrays and puts its exact odometry out
of the way on ``ground_truth/odom`` (no /tf), where the analysis finds it to measure the drift of
the wheel odometry.  The launch file and the demo both take their values from here.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory

from omnibase_bag.recorder_node import DEFAULT_TOPICS
from omnibase_ros.contract import EFFORT_COMMANDS_TOPIC, EMERGENCY_STOP_TOPIC, GROUND_TRUTH_ODOM_TOPIC

__all__ = ['CONTROLLER_ON_HARDWARE', 'CONTROLLER_WITH_WHEEL_ODOMETRY', 'RECORDER_ON_HARDWARE',
           'SIMULATED_HARDWARE_FILE', 'SIMULATOR_AS_HARDWARE', 'SIMULATOR_TRUTH_ASIDE', 'simulated_hardware',
           'simulated_hardware_file']

CONTROLLER_WITH_WHEEL_ODOMETRY = {'publish_odom': True, 'publish_odom_tf': True}
"""The controller publishes odom and odom -> base_link from the wheels and steers by that pose."""
CONTROLLER_ON_HARDWARE = {**CONTROLLER_WITH_WHEEL_ODOMETRY, 'torque_output': 'float64_array'}
"""... and sends the torques as a JointGroupEffortController takes them (effort_controller/commands)."""
SIMULATOR_TRUTH_ASIDE = {'odom_topic': GROUND_TRUTH_ODOM_TOPIC, 'publish_tf': False}
"""The simulator's exact odometry on ground_truth/odom, without /tf (the controller's is the odom)."""
SIMULATOR_AS_HARDWARE = {**SIMULATOR_TRUTH_ASIDE, 'torque_input': 'float64_array'}
"""... taking the torques as that effort controller does."""
RECORDER_ON_HARDWARE = {'topics': ' '.join((DEFAULT_TOPICS, EFFORT_COMMANDS_TOPIC, EMERGENCY_STOP_TOPIC,
                                            GROUND_TRUTH_ODOM_TOPIC))}
"""The recorder also takes the array torques, the emergency stop and (simulated) the ground truth."""

SIMULATED_HARDWARE_FILE = 'simulated_hardware.yaml'
"""Parameter file (in this package's ``config``) of the simulator as a base with real sensors."""


def simulated_hardware_file() -> Path:
    """The installed :data:`SIMULATED_HARDWARE_FILE`."""
    return Path(get_package_share_directory('omnibase_bringup')) / 'config' / SIMULATED_HARDWARE_FILE


def simulated_hardware() -> dict[str, Any]:
    """The simulator's parameters of :data:`SIMULATED_HARDWARE_FILE` (its sensors and watchdog) with the
    wiring of :data:`SIMULATOR_AS_HARDWARE`."""
    document = yaml.safe_load(simulated_hardware_file().read_text()) or {}
    return {**document['/**/simulator']['ros__parameters'], **SIMULATOR_AS_HARDWARE}
