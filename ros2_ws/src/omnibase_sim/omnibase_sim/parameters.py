"""Transitional: simulator_node.py imports these from here until it imports ``.simulator_parameters``
and ``omnibase_ros.physical_parameters``."""
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS  # noqa: F401

from .simulator_parameters import SIMULATOR_PARAMETERS, rate_conflict  # noqa: F401
