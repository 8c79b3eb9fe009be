"""Transitional: controller_node.py imports these from here until it imports ``.velocity_commands`` and
``omnibase_ros.contract``."""
from omnibase_ros.contract import CHASSIS_FRAME, FIXED_FRAME  # noqa: F401

from .velocity_commands import VelocityCommand  # noqa: F401
