"""cmd_vel and /clock CDR against rclpy's own serialisation (the other route), and the readers'
refusal of truncated and garbage bytes."""
from __future__ import annotations

import random

import pytest

pytest.importorskip('rclpy')
from geometry_msgs.msg import Twist, TwistStamped, Vector3  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from omnibase_control.twist_messages import TwistWriter, read_clock, read_twist, read_twist_stamped  # noqa: E402
from omnibase_ros.cdr import CdrError  # noqa: E402
from omnibase_ros.conversions import time_from_ns, time_to_ns  # noqa: E402

VELOCITY = (0.25, -1.5, 3.0e-7)


def twist(vx: float, vy: float, wz: float) -> Twist:
    """A Twist whose out-of-plane components are set too (they must not leak into the planar part)."""
    return Twist(linear=Vector3(x=vx, y=vy, z=5.0), angular=Vector3(x=6.0, y=7.0, z=wz))


@pytest.mark.parametrize('frame', ['odom', 'r1/base_link', '', 'x' * 37], ids=['odom', 'prefixed', 'empty', 'odd'])
def test_twist_stamped_reader_reads_what_rclpy_wrote(frame) -> None:
    msg = TwistStamped(twist=twist(*VELOCITY))
    msg.header.stamp, msg.header.frame_id = time_from_ns(1_234_567_890_123), frame
    assert read_twist_stamped(serialize_message(msg)) == (1_234_567_890_123, frame, VELOCITY)


def test_twist_reader_takes_x_y_and_yaw() -> None:
    assert read_twist(serialize_message(twist(*VELOCITY))) == (None, '', VELOCITY)


@pytest.mark.parametrize('frame', ['odom', 'r1/base_link', ''])
def test_writer_bytes_deserialise_in_rclpy_to_the_command(frame) -> None:
    writer = TwistWriter(stamped=True)
    for stamp in (0, 5_000_000, 1_234_567_890_123):  # the second and third pack reuse the frame's struct
        msg = deserialize_message(writer.pack(stamp, frame, VELOCITY), TwistStamped)
        assert (time_to_ns(msg.header.stamp), msg.header.frame_id) == (stamp, frame)
        assert (msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z) == VELOCITY
        assert (msg.twist.linear.z, msg.twist.angular.x, msg.twist.angular.y) == (0.0, 0.0, 0.0)
    bare = deserialize_message(TwistWriter(stamped=False).pack(7, frame, VELOCITY), Twist)
    assert (bare.linear.x, bare.linear.y, bare.angular.z, bare.linear.z) == (*VELOCITY, 0.0)


def test_clock_reader_reads_what_rclpy_wrote() -> None:
    for t in (0, 999_999_999, 6_000_000_000, 2**31 * 1_000_000_000 - 1):
        assert read_clock(serialize_message(Clock(clock=time_from_ns(t)))) == t


def test_truncated_and_garbage_bytes_are_refused_naming_the_field() -> None:
    msg = TwistStamped(twist=twist(*VELOCITY))
    msg.header.frame_id = 'odom'
    whole = serialize_message(msg)
    for end in range(len(whole)):  # every truncation
        with pytest.raises(CdrError):
            read_twist_stamped(whole[:end])
    with pytest.raises(CdrError, match='header.frame_id'):
        read_twist_stamped(whole[:12] + b'\xff\xff\xff\x7f' + whole[16:])  # a length beyond the message
    with pytest.raises(CdrError, match='clock'):
        read_clock(serialize_message(Clock())[:6])
    rng = random.Random(7)
    for _ in range(2000):  # garbage: refused with CdrError or read as some numbers, never anything else
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
        for read in (read_twist_stamped, read_twist, read_clock):
            try:
                read(data)
            except CdrError:
                pass
