"""Transitional: simulator_node.py imports ``set_thread_priority`` from here until it imports omnibase_ros.realtime."""
from omnibase_ros.realtime import set_thread_priority  # noqa: F401
