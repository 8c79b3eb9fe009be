"""History depth of the suite's streams, and the Fast DDS heartbeat of a process that must flush before it exits.

A reliable writer keeps its last ``depth`` samples for retransmission.  With rclpy's usual depth
of 10, a 1 kHz topic holds 10 ms: a reader (the recorder) that its machine holds up for longer (a
virtual CPU paused by the host, a burst of other work) finds the samples it missed already
overwritten, and loses them.  The suite's streams keep one second.
"""
from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import get_package_share_directory

__all__ = ['STREAM_DEPTH', 'use_fast_heartbeats']

PROFILES_VARIABLE = 'FASTRTPS_DEFAULT_PROFILES_FILE'

STREAM_DEPTH = 1000
"""Depth of the publishers of /clock, the state topics, commands and controller state (1 s at 1 kHz)."""


def use_fast_heartbeats() -> None:
    """Before ``rclpy.init``: this process's reliable writers heartbeat every 0.1 s, not every 3 s.

    Fast DDS readers acknowledge on heartbeats, so a process that waits for its last samples to be
    acknowledged before it exits (``replay`` at the end of a bag) waited 2.6 s each time.  Loads
    ``config/fastdds.xml`` of this package unless a Fast DDS profile file is set already.  Only for
    such processes: for nodes that a stall may hold up (the controller) a fast heartbeat replays
    their backlog to them at once when they go on.
    """
    profile = Path(get_package_share_directory('omnibase_ros')) / 'config' / 'fastdds.xml'
    os.environ.setdefault(PROFILES_VARIABLE, str(profile))
