"""Shared helpers for tests that run ROS 2 nodes as separate processes.

Tests start the installed executables (``ros2_ws/install/<pkg>/lib/<pkg>/<exe>``, the files
``ros2 run`` starts) in their own process group, talk to them from an rclpy node in the test
process, poll for discovery and messages instead of sleeping, and stop every process group they
started.  The environment (``ROS_DOMAIN_ID``, localhost discovery, ``ROS_LOG_DIR`` in the build
tree) is set once per test session by ``conftest.py``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from omnibase_ros.processes import NodeProcess, executable  # noqa: F401  (re-exported for tests)
from omnibase_ros.spinning import call_until_answered, spin_until  # noqa: F401  (re-exported for tests)

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'


class Collector:
    """Subscription callback that keeps every message received."""

    def __init__(self) -> None:
        self.messages: list[Any] = []

    def __call__(self, msg: Any) -> None:
        self.messages.append(msg)

    def __len__(self) -> int:
        return len(self.messages)
