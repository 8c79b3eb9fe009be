"""Which parameters each omnibase node declares, by node name: one table for the docs and the checks."""
from __future__ import annotations

from omnibase_bag.live_view import LIVE_VIEW_PARAMETERS
from omnibase_bag.recorder_node import RECORDER_PARAMETERS
from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS
from omnibase_control.scenario_player import PLAYER_PARAMETERS
from omnibase_ros.parameters import ParameterSpec
from omnibase_sim.simulator_parameters import SIMULATOR_PARAMETERS

__all__ = ['DECLARED_PARAMETERS']

DECLARED_PARAMETERS: dict[str, tuple[ParameterSpec, ...]] = {
    'simulator': SIMULATOR_PARAMETERS,
    'controller': CONTROLLER_PARAMETERS,
    'scenario_player': PLAYER_PARAMETERS,
    'recorder': RECORDER_PARAMETERS,
    'live_view': LIVE_VIEW_PARAMETERS,
}
"""Node name -> its own parameters (besides rclpy's ``use_sim_time`` and the entry point's
``strict_parameters``), in the order of the README's tables."""
