"""The controller's CDR readers and writers against rclpy's own serialisation (the other route),
and the readers' refusal of truncated and garbage bytes."""
from __future__ import annotations

import math
import random

import pytest

pytest.importorskip('rclpy')
from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_msgs.msg import ControllerState, WheelTorqueCommand  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from omnibase_control.controller_messages import (ControllerStateWriter, JointStateBytes, OdometryBytes,  # noqa: E402
                                                  TorqueCommandWriter)
from omnibase_ros.cdr import CdrError  # noqa: E402
from omnibase_ros.conversions import time_from_ns  # noqa: E402


def joint_state_bytes(names, velocity, stamp=1_234_567_890_123, frame='base', position=None, effort=None) -> bytes:
    msg = JointState(name=names, position=[0.5 + i for i in range(len(names))] if position is None else position,
                     velocity=velocity, effort=[1.0] * len(names) if effort is None else effort)
    msg.header.stamp, msg.header.frame_id = time_from_ns(stamp), frame
    return serialize_message(msg)


@pytest.mark.parametrize('names', [['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'], ['a', 'bb', 'ccc', 'dddd'], []],
                         ids=['wheels', 'odd-lengths', 'empty'])
def test_joint_state_reader_reads_what_rclpy_wrote(names) -> None:
    reader = JointStateBytes()
    velocity = [0.1 * (i + 1) for i in range(len(names))]
    for stamp in (1_234_567_890_123, 5):  # the second read takes the cached names
        state = reader.read(joint_state_bytes(names, velocity, stamp))
        assert state == (stamp, tuple(names), tuple(velocity), tuple(0.5 + i for i in range(len(names))))
    other = reader.read(joint_state_bytes(['x'] + names, [9.0] + velocity))  # names changed: parsed again
    assert other.names == ('x', *names)


def test_joint_states_as_joint_state_broadcaster_sends_them() -> None:
    """Every joint of a robot in its own order, positions and velocities, efforts empty: the wheel rates and
    angles of the three named wheels come out in the order of E."""
    from omnibase_control.inputs import JointStateReader
    names = ['arm_joint', 'right_wheel', 'caster', 'front_wheel', 'left_wheel']
    state = JointStateBytes().read(joint_state_bytes(names, [9.0, 3.0, 8.0, 1.0, 2.0], position=[90.0, 30.0, 80.0,
                                                                                                10.0, 20.0], effort=[]))
    reader = JointStateReader(['front_wheel', 'left_wheel', 'right_wheel'], 100.0)
    assert reader.wheel_rates(state.names, state.velocity) == (1.0, 2.0, 3.0)
    assert reader.wheel_positions(state.names, state.position) == (10.0, 20.0, 30.0)
    assert reader.wheel_positions(state.names, ()) is None  # a driver without encoders' positions
    with pytest.raises(ValueError, match='NaN or Inf'):
        reader.wheel_positions(state.names, [0.0, 0.0, 0.0, float('nan'), 0.0])
    with pytest.raises(ValueError, match='4 positions for 5 joints'):
        reader.wheel_positions(state.names, [0.0] * 4)


def test_the_array_command_is_rclpys_float64_multi_array() -> None:
    from std_msgs.msg import Float64MultiArray
    from omnibase_control.controller_messages import ArrayCommandWriter
    data = ArrayCommandWriter().pack(123, (0.25, -1.5, 3e-3))
    expected = serialize_message(Float64MultiArray(data=[0.25, -1.5, 3e-3]))
    assert len(data) == len(expected) and data[:16] == expected[:16] and data[20:] == expected[20:]  # 16-20: padding
    message = deserialize_message(data, Float64MultiArray)
    assert list(message.data) == [0.25, -1.5, 3e-3]
    assert list(message.layout.dim) == [] and message.layout.data_offset == 0


def test_odometry_reader_reads_stamp_and_orientation() -> None:
    msg = Odometry(child_frame_id='r1/base_link')
    msg.header.stamp, msg.header.frame_id = time_from_ns(42), 'r1/odom'
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(0.3), math.cos(0.3)
    assert OdometryBytes().read(serialize_message(msg)) == (42, (0.0, 0.0, math.sin(0.3), math.cos(0.3)))


def test_writers_give_messages_rclpy_reads() -> None:
    torque = deserialize_message(TorqueCommandWriter('r1/base_link').pack(3_000_000_007, (0.1, -0.2, 0.3)),
                                 WheelTorqueCommand)
    assert (torque.header.stamp.sec, torque.header.stamp.nanosec, torque.header.frame_id) == (3, 7, 'r1/base_link')
    assert list(torque.torque) == [0.1, -0.2, 0.3]
    rows = [[float(3 * k + i) for i in range(3)] for k in range(6)]
    state = deserialize_message(ControllerStateWriter('base_link').pack(
        9, (1.0, 2.0, 3.0), *rows, (True, False, True), 4.5, -0.5), ControllerState)
    assert (state.command.linear.x, state.command.linear.y, state.command.angular.z) == (1.0, 2.0, 3.0)
    assert state.command.linear.z == state.command.angular.x == state.command.angular.y == 0.0
    fields = (state.reference, state.measured, state.error, state.error_integral, state.error_derivative, state.torque)
    assert [list(f) for f in fields] == rows
    assert list(state.saturated) == [True, False, True] and (state.lyapunov, state.lyapunov_rate) == (4.5, -0.5)


def test_truncated_and_garbage_bytes_are_refused_never_misread() -> None:
    good = joint_state_bytes(['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'], [0.1, 0.2, 0.3])
    reader = JointStateBytes()
    for end in range(len(good)):
        with pytest.raises(CdrError):
            reader.read(good[:end])
    rng = random.Random(3)
    for _ in range(2000):  # random bytes behind a valid header: refused or read, never another exception
        data = b'\x00\x01\x00\x00' + bytes(rng.randrange(256) for _ in range(rng.randrange(120)))
        try:
            reader.read(data)
        except CdrError:
            pass
    odom = serialize_message(Odometry())
    for end in range(0, len(odom), 7):
        with pytest.raises(CdrError):
            OdometryBytes().read(odom[:end])
