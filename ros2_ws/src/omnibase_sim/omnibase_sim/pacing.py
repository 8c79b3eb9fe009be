"""Pacing fixed simulation steps against a monotonic wall clock at a real-time factor.

Step k after the anchor is due at ``anchor + k * dt / real_time_factor`` of wall time.  The
pacer wakes once per ``steps_per_wakeup`` steps: it sleeps until the first step of a wake-up is
due and lets the others of that wake-up run at once, so that sim time leads the wall clock by
at most ``steps_per_wakeup - 1`` steps (each wake-up of a virtual machine costs tens of
microseconds of CPU).  When the process has fallen behind it does not sleep, so the missed
steps run back to back (whole steps, dt unchanged) until it has caught up.  A step is *late*
when it starts after the deadline of the step that follows it, i.e. it missed its slot.  With a
real-time factor of 0 steps run as fast as possible and none is late; each such step then yields
the processor (and the interpreter lock) to the node's other threads, unless the stepping thread
blocks elsewhere anyway (``yield_unpaced=False``: in lockstep it waits for every control period's
answer, and a yield per step would hand the interpreter to the executor for up to a switch
interval each time).

The factor may change (and :meth:`Pacer.restart` run) in another thread while :meth:`Pacer.wait`
runs: a wake-up is due whenever the steps of the current one are used up, so that such a change
always ends in a sleep at the new rate.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable

__all__ = ['Pacer']


class Pacer:
    """Deadlines for steps of ``dt_ns`` sim nanoseconds at ``factor`` sim seconds per wall second.

    ``clock`` returns monotonic nanoseconds; ``sleep(seconds)`` waits and returns True when the
    wait was interrupted (e.g. ``threading.Event().wait``).
    """

    def __init__(self, dt_ns: float, factor: float, sleep: Callable[[float], bool],
                 clock: Callable[[], int] = time.monotonic_ns, steps_per_wakeup: int = 1,
                 yield_unpaced: bool = True) -> None:
        self._dt_ns = dt_ns
        self._yield_unpaced = yield_unpaced
        self._sleep = sleep
        self._clock = clock
        self.steps_per_wakeup = steps_per_wakeup
        """Steps run per wake-up (>= 1)."""
        self.paced_steps = 0
        """Steps run with a deadline (factor > 0)."""
        self.late_steps = 0
        """Of those, the steps that missed their slot."""
        self.wakeup = False
        """Whether the step last let run by :meth:`wait` is the first of its wake-up."""
        self.factor = factor

    @property
    def factor(self) -> float:
        """Sim seconds per wall second; 0 is as fast as possible."""
        return self._factor

    @factor.setter
    def factor(self, factor: float) -> None:
        self._factor = factor
        self._period_ns = self._dt_ns / factor if factor > 0 else 0.0
        self.restart()

    def restart(self) -> None:
        """Make the next step due one wall period from now (after a pause or a wait)."""
        self._anchor_ns = self._clock()
        self._index = 1
        self._batch_left = 0

    def wait(self) -> bool | None:
        """Sleep until the next step may run; return whether it is late, None when interrupted."""
        self.wakeup = self._batch_left <= 0
        if self._period_ns == 0.0:
            self._batch_left = (self.steps_per_wakeup if self.wakeup else self._batch_left) - 1
            if self._yield_unpaced:
                os.sched_yield()  # unpaced: still let the node's other threads take the interpreter lock
            return False
        due_ns = self._anchor_ns + round(self._index * self._period_ns)
        if self.wakeup:
            remaining_ns = due_ns - self._clock()
            if remaining_ns > 0 and self._sleep(remaining_ns / 1e9):
                return None
            self._batch_left = self.steps_per_wakeup
        self._batch_left -= 1
        self._index += 1
        late = self._clock() >= due_ns + self._period_ns
        self.paced_steps += 1
        self.late_steps += late
        return late
