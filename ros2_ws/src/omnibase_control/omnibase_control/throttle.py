"""Warnings at most once per period per key, decided before the logger is called.

rclpy's ``throttle_duration_sec`` looks up the caller's source file on every call, even when it
then drops the message (about 1 ms here): on a hot path (a flood of bad commands, every control
tick without joint states) that costs more than the control step. This gate costs a dict lookup.
"""
from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ['Throttle']


class Throttle:
    """Calls ``emit(message)`` for a key at most once every ``period`` seconds (monotonic clock)."""

    def __init__(self, emit: Callable[[str], object], period: float) -> None:
        self._emit = emit
        self._period = period
        self._last: dict[str, float] = {}

    def __call__(self, key: str, message: str) -> bool:
        """Emit ``message`` unless ``key`` was emitted less than ``period`` ago; return whether it was."""
        now = time.monotonic()
        last = self._last.get(key)
        if last is not None and now - last < self._period:
            return False
        self._last[key] = now
        self._emit(message)
        return True
