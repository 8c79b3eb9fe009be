"""Transitional: simulator_node.py imports these from here until it imports ``.input_checks``."""
from .input_checks import InputBounds, validate_reset, validate_torque, validate_wrench  # noqa: F401
