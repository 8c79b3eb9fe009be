"""A fake monotonic clock for the tests of pacing and of the physics loop."""
from __future__ import annotations

import time


class FakeClock:
    """Monotonic nanoseconds that move only when slept or when a test makes time pass."""

    def __init__(self) -> None:
        self.now = 0
        self.sleeps: list[float] = []

    def __call__(self) -> int:
        return self.now

    def sleep(self, seconds: float) -> bool:
        """Move the time on by ``seconds``; never interrupted (False).

        It yields the interpreter, so that a test thread runs while a physics thread polls.
        """
        self.sleeps.append(seconds)
        self.now += round(seconds * 1e9)
        time.sleep(0)
        return False
