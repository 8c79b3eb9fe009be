"""Session-wide ROS 2 test environment: an own domain, localhost discovery, logs in the build tree."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent


def _configure_ros_environment() -> None:
    # One domain per test session keeps parallel runs on one machine apart (ids 1-100 are safe for
    # DDS); the pytest-xdist workers (gw0, gw1, ...) each take one of the next ids.
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    worker = os.environ.get('PYTEST_XDIST_WORKER')
    if worker:
        os.environ['ROS_DOMAIN_ID'] = str((int(os.environ['ROS_DOMAIN_ID']) + int(worker[2:])) % 100 + 1)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    log_dir = ROOT / 'ros2_ws' / 'log' / 'test-ros'
    log_dir.mkdir(parents=True, exist_ok=True)
    os.environ['ROS_LOG_DIR'] = str(log_dir)
    os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')


_configure_ros_environment()


@pytest.fixture(scope='session')
def rclpy_context():
    """rclpy initialised once for the test process."""
    rclpy = pytest.importorskip('rclpy')
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


@pytest.fixture
def test_node(rclpy_context):
    """A fresh rclpy node in the test process, destroyed after the test."""
    node = rclpy_context.create_node(f'omnibase_test_{os.getpid()}_{id(object())}')
    yield node
    node.destroy_node()
