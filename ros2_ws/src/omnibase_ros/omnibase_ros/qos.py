"""History depth of the suite's streams.

A reliable writer keeps its last ``depth`` samples for retransmission.  With rclpy's usual depth
of 10, a 1 kHz topic holds 10 ms: a reader (the recorder) that its machine holds up for longer (a
virtual CPU paused by the host, a burst of other work) finds the samples it missed already
overwritten, and loses them.  The suite's streams keep one second.
"""
from __future__ import annotations

__all__ = ['STREAM_DEPTH']

STREAM_DEPTH = 1000
"""Depth of the publishers of /clock, the state topics, commands and controller state (1 s at 1 kHz)."""
