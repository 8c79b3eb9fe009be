"""The simulator's outgoing messages, filled from a :class:`~omnibase_sim.simulation.Snapshot`.

Frames follow REP 105 (``odom`` fixed, ``base_link`` chassis, both after ``frame_prefix``).
Messages are built once and refilled: rclpy serialises on ``publish``, and building an Odometry
costs more than integrating a hundred steps.
"""
from __future__ import annotations

from collections.abc import Sequence

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from omnibase_msgs.msg import EnergyState, RollingForces
from omnibase_ros.conversions import time_from_ns, yaw_to_quaternion
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from .simulation import Snapshot

__all__ = ['JOINT_NAMES', 'StateMessages', 'covariance_matrix']

JOINT_NAMES = ('wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint')
"""Wheel joints in the order of E."""


def covariance_matrix(diagonal: Sequence[float]) -> list[float]:
    """A row-major 6x6 covariance with ``diagonal`` (6 values) and zeros elsewhere."""
    matrix = [0.0] * 36
    for i, value in enumerate(diagonal):
        matrix[7 * i] = float(value)
    return matrix


class StateMessages:
    """Reused messages of one simulator: /clock, odom, joint_states, energy, rolling_forces, /tf."""

    def __init__(self, frame_prefix: str, pose_covariance: Sequence[float],
                 twist_covariance: Sequence[float]) -> None:
        odom_frame, base_frame = frame_prefix + 'odom', frame_prefix + 'base_link'
        self.clock = Clock()
        self.odometry = Odometry()
        self.odometry.header.frame_id = odom_frame
        self.odometry.child_frame_id = base_frame
        self.set_covariances(pose_covariance, twist_covariance)
        self.joint_state = JointState(name=[frame_prefix + name for name in JOINT_NAMES])
        self.energy = EnergyState()
        self.rolling_forces = RollingForces()
        self.rolling_forces.header.frame_id = odom_frame
        self.transform = TransformStamped()
        self.transform.header.frame_id = odom_frame
        self.transform.child_frame_id = base_frame

    def set_covariances(self, pose_covariance: Sequence[float], twist_covariance: Sequence[float]) -> None:
        """Diagonals (6 values each) of the odometry pose and twist covariances."""
        self.odometry.pose.covariance = covariance_matrix(pose_covariance)
        self.odometry.twist.covariance = covariance_matrix(twist_covariance)

    def set_clock(self, time_ns: int) -> Clock:
        """The /clock message at ``time_ns``."""
        self.clock.clock.sec, self.clock.clock.nanosec = divmod(time_ns, 1_000_000_000)
        return self.clock

    def fill(self, snap: Snapshot) -> None:
        """Refill odometry, joint state, energy, rolling forces and transform from ``snap``."""
        stamp = time_from_ns(snap.time_ns)
        x, y, yaw = snap.pose
        orientation = yaw_to_quaternion(yaw)
        vx, vy, wz = snap.twist.tolist()

        odom = self.odometry
        odom.header.stamp = stamp
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.orientation = orientation
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = vx, vy
        odom.twist.twist.angular.z = wz

        joints = self.joint_state
        joints.header.stamp = stamp
        joints.position = snap.wheel_angles
        joints.velocity = snap.wheel_rates.tolist()
        joints.effort = snap.torque

        energy = self.energy
        energy.header.stamp = stamp
        energy.hamiltonian = snap.hamiltonian
        energy.supplied_power = snap.supplied_power
        energy.dissipated_power = snap.dissipated_power
        energy.supplied_energy = snap.supplied_energy
        energy.dissipated_energy = snap.dissipated_energy
        energy.balance_residual = snap.balance_residual

        rolling = self.rolling_forces
        rolling.header.stamp = stamp
        rolling.multiplier = snap.rolling.multipliers.tolist()
        rolling.traction_force = snap.rolling.traction_forces.tolist()
        fx, fy, tz = snap.rolling.chassis_wrench.tolist()
        rolling.chassis_wrench.force.x, rolling.chassis_wrench.force.y = fx, fy
        rolling.chassis_wrench.torque.z = tz

        tf = self.transform
        tf.header.stamp = stamp
        tf.transform.translation.x, tf.transform.translation.y = x, y
        tf.transform.rotation = orientation
