"""The CDR bytes the simulator publishes decode, with rclpy, to the messages of the snapshot.

rclpy (Fast CDR) leaves alignment padding uninitialised, so bytes are compared through its
deserialiser and by length; rosbags zeroes the padding, and is compared byte for byte for TFMessage.
"""
from __future__ import annotations


import numpy as np
import pytest

pytest.importorskip('rclpy')

from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_model import BaseParameters, sin_cos  # noqa: E402
from omnibase_msgs.msg import EnergyState, RollingForces, WheelTorqueCommand  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from omnibase_ros.contract import WHEEL_JOINTS  # noqa: E402
from omnibase_ros.cdr import CdrError  # noqa: E402
from omnibase_ros.conversions import time_from_ns  # noqa: E402
from omnibase_sim.messages import StateMessages, clock_bytes, read_torque_command  # noqa: E402
from omnibase_sim.simulation import Simulation  # noqa: E402

POSE_COVARIANCE = [1e-3, 2e-3, 1e6, 1e6, 1e6, 3e-3]
TWIST_COVARIANCE = [4e-3, 5e-3, 1e6, 1e6, 1e6, 6e-3]


@pytest.mark.parametrize('time_ns', [0, 1_000_000, 1_999_999_999, 2**31 * 1_000_000_000 - 1])
def test_clock_bytes_equal_rclpy_serialisation(time_ns: int) -> None:
    sec, nanosec = divmod(time_ns, 1_000_000_000)
    message = Clock()
    message.clock.sec, message.clock.nanosec = sec, nanosec
    assert clock_bytes(time_ns) == serialize_message(message)


def _snapshots(count: int):
    """Snapshots of a randomly driven base, mid-run (non-zero everything)."""
    rng = np.random.default_rng(11)
    sim = Simulation(BaseParameters(wheel_friction=0.01), 1000, pose=(0.5, -1.5, 2.0), twist=(0.3, -0.2, 1.0))
    for _ in range(count):
        sim.command(rng.uniform(-0.5, 0.5, 3).tolist())
        sim.push(rng.uniform(-2.0, 2.0, 3).tolist(), 0.5)
        sim.latch()
        for _ in range(int(rng.integers(1, 700))):
            sim.step()
        yield sim.snapshot()


def _stamp(message, time_ns: int) -> None:
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(time_ns, 1_000_000_000)


def _expected(snap, prefix: str) -> dict[str, object]:
    """The rclpy messages of ``snap``, built field by field from the Snapshot's definitions."""
    x, y, yaw = snap.pose
    seen = snap.observed
    odom = Odometry()
    _stamp(odom, snap.time_ns)
    odom.header.frame_id, odom.child_frame_id = prefix + 'odom', prefix + 'base_link'
    odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
    odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = sin_cos(yaw / 2)  # (its accuracy: test_trigonometry)
    odom.pose.covariance = np.diag(POSE_COVARIANCE).ravel()
    odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.angular.z = seen.twist
    odom.twist.covariance = np.diag(TWIST_COVARIANCE).ravel()
    joints = JointState(name=[prefix + n for n in WHEEL_JOINTS], position=snap.wheel_angles,
                        velocity=list(seen.wheel_rates), effort=snap.torque)
    _stamp(joints, snap.time_ns)
    energy = EnergyState(hamiltonian=seen.hamiltonian, supplied_power=seen.supplied_power,
                         dissipated_power=seen.dissipated_power, supplied_energy=snap.supplied_energy,
                         dissipated_energy=snap.dissipated_energy, balance_residual=snap.balance_residual)
    _stamp(energy, snap.time_ns)
    rolling = RollingForces(multiplier=seen.multipliers, traction_force=seen.traction_forces)
    _stamp(rolling, snap.time_ns)
    rolling.header.frame_id = prefix + 'odom'
    wrench = rolling.chassis_wrench
    wrench.force.x, wrench.force.y, wrench.torque.z = seen.chassis_wrench
    return {'odometry': odom, 'joint_state': joints, 'energy': energy, 'rolling_forces': rolling}


@pytest.mark.parametrize('prefix', ['', 'robot_2/'])
def test_state_payloads_equal_rclpy_serialisation(prefix: str) -> None:
    messages = StateMessages(prefix, POSE_COVARIANCE, TWIST_COVARIANCE)
    for snap in _snapshots(20):
        payloads = messages.serialize(snap)
        for field, message in _expected(snap, prefix).items():
            data = getattr(payloads, field)
            assert deserialize_message(data, type(message)) == message, field
            assert len(data) == len(serialize_message(message)), field


def test_covariances_changed_at_run_time_reach_the_odometry() -> None:
    messages = StateMessages('', [0.0] * 6, [0.0] * 6)
    messages.set_covariances(POSE_COVARIANCE, TWIST_COVARIANCE)
    snap = next(_snapshots(1))
    odom = deserialize_message(messages.serialize(snap).odometry, Odometry)
    assert odom.pose.covariance.tolist() == np.diag(POSE_COVARIANCE).ravel().tolist()
    assert odom.twist.covariance.tolist() == np.diag(TWIST_COVARIANCE).ravel().tolist()


def test_transform_payload_equals_rosbags_serialisation() -> None:
    """tf2_msgs is not in the PyPI wheels: rosbags' own CDR serialiser is the reference here."""
    typestore = pytest.importorskip('rosbags.typesys').get_typestore(
        pytest.importorskip('rosbags.typesys').Stores.ROS2_JAZZY)
    t = typestore.types
    for snap in _snapshots(5):
        x, y, yaw = snap.pose
        qz, qw = sin_cos(yaw / 2)
        sec, nanosec = divmod(snap.time_ns, 1_000_000_000)
        transform = t['geometry_msgs/msg/TransformStamped'](
            header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec),
                                            frame_id='robot/odom'),
            child_frame_id='robot/base_link',
            transform=t['geometry_msgs/msg/Transform'](
                translation=t['geometry_msgs/msg/Vector3'](x=x, y=y, z=0.0),
                rotation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=qz, w=qw)))
        expected = typestore.serialize_cdr(t['tf2_msgs/msg/TFMessage'](transforms=[transform]), 'tf2_msgs/msg/TFMessage')
        messages = StateMessages('robot/', [0.0] * 6, [0.0] * 6)
        assert messages.serialize(snap).transform == bytes(expected)
        assert messages.serialize(snap, transform=False).transform is None


@pytest.mark.parametrize('frame', ['base_link', 'r1/base_link', ''])
def test_torque_command_reader_reads_what_rclpy_wrote(frame) -> None:
    msg = WheelTorqueCommand(torque=[0.5, -1e-9, 3.0])
    msg.header.stamp, msg.header.frame_id = time_from_ns(6_005_000_000), frame
    whole = serialize_message(msg)
    assert read_torque_command(whole) == (6_005_000_000, (0.5, -1e-9, 3.0))
    for end in range(len(whole)):  # every truncation is refused
        with pytest.raises(CdrError):
            read_torque_command(whole[:end])


def _array(data, dims=()):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    msg = Float64MultiArray(data=list(data))
    msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride) for label, size, stride in dims]
    msg.layout.data_offset = 7 if dims else 0
    return msg


@pytest.mark.parametrize('data, dims', [
    ([0.5, -1e-9, 3.0], ()),
    ([0.5, -1e-9, 3.0], [('wheels', 3, 3)]),
    ([1.0, 2.0], [('', 2, 2)]),
    ([], ()),
    ([1.0, 2.0, 3.0, 4.0, 5.0], [('rows', 1, 5), ('joints with a longer label', 5, 1)]),
    ([float('nan'), 1e308, -0.0], [('x', 3, 3)]),
], ids=['bare', 'one-dim', 'two-entries', 'empty', 'two-dims', 'non-finite'])
def test_effort_array_reader_reads_what_rclpy_wrote(data, dims) -> None:
    from omnibase_sim.messages import read_effort_array
    whole = serialize_message(_array(data, dims))
    values = read_effort_array(whole)
    assert [v.hex() for v in values] == [float(v).hex() for v in data]
    for end in range(len(whole)):  # every truncation is refused, but of the alignment Fast CDR puts
        try:                           # after an empty sequence of doubles (no field of its own)
            read_effort_array(whole[:end])
        except CdrError:
            continue
        assert not data and end >= len(whole) - 4, end


@pytest.mark.parametrize('garbage', [
    b'', b'\x00\x01', b'\x01\x00\x00\x00' + bytes(16), b'\x00\x01\x00\x00' + b'\xff' * 12,
    serialize_message(WheelTorqueCommand(torque=[0.1, 0.2, 0.3])),
], ids=['empty', 'short', 'big-endian', 'huge-count', 'wheel-torque-command'])
def test_effort_array_reader_and_check_refuse_garbage_naming_the_field(garbage) -> None:
    from omnibase_sim.input_checks import validate_effort_array
    from omnibase_sim.messages import read_effort_array
    with pytest.raises(ValueError, match='data|layout|CDR'):  # CdrError, or InputError naming data
        validate_effort_array(read_effort_array(garbage))


def test_a_wheel_torque_command_read_as_an_array_has_one_entry_and_is_refused() -> None:
    # Stamp 0 reads as no dims and data_offset 0, the frame id's length 1 as one double: the first torque.
    from omnibase_model import InputError
    from omnibase_sim.input_checks import validate_effort_array
    from omnibase_sim.messages import read_effort_array
    values = read_effort_array(serialize_message(WheelTorqueCommand(torque=[0.1, 0.2, 0.3])))
    assert values == (0.1,)
    with pytest.raises(InputError, match="'data': needs 3 entries"):
        validate_effort_array(values)


def test_measured_joint_states_pack_as_rclpy_and_the_exact_one_as_serialize() -> None:
    from omnibase_sim.joint_state_sensor import JointReading
    messages = StateMessages('r1/', POSE_COVARIANCE, TWIST_COVARIANCE)
    for snap in _snapshots(5):
        exact = JointReading(snap.time_ns, tuple(snap.wheel_angles), snap.observed.wheel_rates, tuple(snap.torque))
        assert messages.joint_state(exact) == messages.serialize(snap).joint_state  # byte for byte
        reading = JointReading(snap.time_ns + 5, (0.5, -0.25, 1e-300), (1.0, -2.0, 3.0), (0.1, 0.2, -0.3))
        expected = JointState(name=['r1/' + n for n in WHEEL_JOINTS], position=list(reading.position),
                              velocity=list(reading.velocity), effort=list(reading.effort))
        _stamp(expected, reading.time_ns)
        assert deserialize_message(messages.joint_state(reading), JointState) == expected
