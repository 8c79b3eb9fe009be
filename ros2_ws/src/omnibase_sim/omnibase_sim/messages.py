"""The simulator's outgoing messages, serialised from a :class:`~omnibase_sim.simulation.Snapshot`; its commands read.

Frames follow REP 105 (``odom`` fixed, ``base_link`` chassis, both after ``frame_prefix``).
Every message is packed here as CDR bytes (:mod:`omnibase_ros.cdr`) and published as such:
rclpy's conversion of message objects would cost more than the physics at these rates.
"""
from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

from omnibase_model.trigonometry import sin_cos
from omnibase_ros.cdr import ENCAPSULATION, CdrLayout, CdrReader
from omnibase_ros.contract import CHASSIS_FRAME, FIXED_FRAME, wheel_joint_names
from omnibase_ros.odometry_message import OdometryWriter
from omnibase_ros.transforms import Joint, TransformMessage

from .simulation import Snapshot

if TYPE_CHECKING:  # the simulator imports the sensor only when its effects are on
    from .joint_state_sensor import JointReading

__all__ = ['StateMessages', 'StatePayloads', 'clock_bytes', 'read_effort_array', 'read_torque_command']

_CLOCK = CdrLayout().stamp().build()  # rosgraph_msgs/Clock
_TORQUE = struct.Struct('<3d')  # WheelTorqueCommand.torque: float64[3]


def clock_bytes(time_ns: int) -> bytes:
    """rosgraph_msgs/Clock at ``time_ns`` (>= 0) as CDR bytes."""
    return _CLOCK.pack(ENCAPSULATION, *divmod(time_ns, 1_000_000_000))


def read_torque_command(data: bytes) -> tuple[int, tuple[float, float, float]]:
    """(header stamp in ns, the three torques) of omnibase_msgs/WheelTorqueCommand CDR bytes.

    Raises :class:`omnibase_ros.cdr.CdrError` (a ValueError) naming the field for truncated or
    garbage bytes; the values are checked by :func:`omnibase_sim.input_checks.validate_torque`.
    """
    reader = CdrReader(data)
    stamp = reader.stamp_ns()
    reader.string('header.frame_id')
    return stamp, reader.unpack(_TORQUE, 'torque', 8)


_DIMENSION = struct.Struct('<2I')  # MultiArrayDimension: uint32 size, uint32 stride (after the label)
_MIN_DIMENSION = 4 + 1 + 3 + 8  # label length, its NUL, at most 3 bytes of padding, size and stride
_U32 = struct.Struct('<I')


def read_effort_array(data: bytes) -> tuple[float, ...]:
    """The ``data`` of std_msgs/Float64MultiArray CDR bytes (any layout; ros2_control's
    JointGroupEffortController reads only the data, too).

    Raises :class:`omnibase_ros.cdr.CdrError` (a ValueError) naming the field for truncated or
    garbage bytes; the values, whatever their number, are checked by
    :func:`omnibase_sim.input_checks.validate_effort_array`.
    """
    reader = CdrReader(data)
    for i in range(reader.count('layout.dim', _MIN_DIMENSION)):
        reader.string(f'layout.dim[{i}].label')
        reader.unpack(_DIMENSION, f'layout.dim[{i}]', 4)
    reader.unpack(_U32, 'layout.data_offset', 4)
    return reader.doubles('data')


class StatePayloads(NamedTuple):
    """CDR bytes of the state messages of one instant."""

    odometry: bytes
    """nav_msgs/Odometry."""
    joint_state: bytes
    """sensor_msgs/JointState: the exact wheel angles and rates."""
    energy: bytes
    """omnibase_msgs/EnergyState."""
    rolling_forces: bytes
    """omnibase_msgs/RollingForces."""
    transform: bytes | None
    """tf2_msgs/TFMessage: odom -> base_link, then base_link -> each wheel link (None unless asked for)."""


class StateMessages:
    """Layouts and constant parts of one simulator's odom, joint_states, energy, rolling_forces, /tf."""

    def __init__(self, frame_prefix: str, pose_covariance: Sequence[float],
                 twist_covariance: Sequence[float], wheel_joints: Sequence[Joint] = ()) -> None:
        odom_frame, base_frame = frame_prefix + FIXED_FRAME, frame_prefix + CHASSIS_FRAME

        self._odometry = OdometryWriter(odom_frame, base_frame, pose_covariance, twist_covariance)

        layout = CdrLayout().stamp()  # sensor_msgs/JointState
        joints = wheel_joint_names(frame_prefix)
        names = (*layout.string(''), *layout.count(len(joints)))
        for name in joints:
            names += layout.string(name)
        self._joint_names = names
        for _ in ('position', 'velocity', 'effort'):
            layout.count(3)
            layout.values('d', 3)
        self._joint_state = layout.build()

        layout = CdrLayout().stamp()  # omnibase_msgs/EnergyState
        self._energy_frame = layout.string('')
        self._energy = layout.values('d', 6).build()

        layout = CdrLayout().stamp()  # omnibase_msgs/RollingForces: multiplier[3], traction_force[3], Wrench
        self._rolling_frame = layout.string(odom_frame)
        self._rolling_forces = layout.values('d', 3 + 3 + 6).build()

        self._transform = TransformMessage(odom_frame, base_frame, wheel_joints)

    def set_covariances(self, pose_covariance: Sequence[float], twist_covariance: Sequence[float]) -> None:
        """Diagonals (6 values each) of the odometry pose and twist covariances."""
        self._odometry.set_covariances(pose_covariance, twist_covariance)

    def joint_state(self, reading: JointReading) -> bytes:
        """sensor_msgs/JointState of ``reading`` (a measured joint state, :mod:`omnibase_sim.joint_state_sensor`)."""
        return self._joint_state.pack(
            ENCAPSULATION, *divmod(reading.time_ns, 1_000_000_000), *self._joint_names, 3, *reading.position,
            3, *reading.velocity, 3, *reading.effort)

    def serialize(self, snap: Snapshot, transform: bool = True) -> StatePayloads:
        """The state messages at ``snap`` as CDR bytes; the TFMessage only with ``transform``."""
        stamp = divmod(snap.time_ns, 1_000_000_000)
        x, y, yaw = snap.pose
        qz, qw = sin_cos(0.5 * yaw)  # rotation about z by yaw
        seen = snap.observed
        vx, vy, wz = seen.twist
        fx, fy, tz = seen.chassis_wrench
        return StatePayloads(
            odometry=self._odometry.pack(*stamp, x, y, qz, qw, vx, vy, wz),
            joint_state=self._joint_state.pack(
                ENCAPSULATION, *stamp, *self._joint_names, 3, *snap.wheel_angles, 3, *seen.wheel_rates,
                3, *snap.torque),
            energy=self._energy.pack(
                ENCAPSULATION, *stamp, *self._energy_frame, seen.hamiltonian, seen.supplied_power,
                seen.dissipated_power, snap.supplied_energy, snap.dissipated_energy, snap.balance_residual),
            rolling_forces=self._rolling_forces.pack(
                ENCAPSULATION, *stamp, *self._rolling_frame, *seen.multipliers, *seen.traction_forces,
                fx, fy, 0.0, 0.0, 0.0, tz),
            transform=self._transform.pack(*stamp, x, y, qz, qw, snap.wheel_angles)
            if transform else None,
        )
