"""Transitional: controller_node.py imports these from here until it imports ``.velocity_commands``."""
from .velocity_commands import CHASSIS_FRAME, FIXED_FRAME, VelocityCommand  # noqa: F401
