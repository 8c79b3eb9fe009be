"""A custom omnibase_msgs message crosses from one process to another over DDS."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from ros_harness import Collector, spin_until

pytestmark = pytest.mark.slow  # starts processes

PUBLISHER = textwrap.dedent('''
    import rclpy
    from omnibase_msgs.msg import WheelTorqueCommand
    rclpy.init()
    node = rclpy.create_node('transport_publisher')
    pub = node.create_publisher(WheelTorqueCommand, 'transport_check', 10)
    def publish():
        msg = WheelTorqueCommand()
        msg.header.frame_id = 'base_link'
        msg.header.stamp.sec = 42
        msg.torque = [0.25, -1.5, 3.0e-3]
        pub.publish(msg)
    node.create_timer(0.05, publish)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
''')


def test_wheel_torque_command_is_received_from_another_process(test_node) -> None:
    msgs = pytest.importorskip('omnibase_msgs.msg')
    received = Collector()
    test_node.create_subscription(msgs.WheelTorqueCommand, 'transport_check', received, 10)
    publisher = subprocess.Popen([sys.executable, '-c', PUBLISHER], start_new_session=True)
    try:
        assert spin_until(test_node, lambda: len(received) >= 3, timeout=20.0), 'no message arrived'
    finally:
        publisher.terminate()
        publisher.wait(10)
    msg = received.messages[-1]
    assert msg.header.frame_id == 'base_link' and msg.header.stamp.sec == 42
    assert list(msg.torque) == [0.25, -1.5, 3.0e-3]
