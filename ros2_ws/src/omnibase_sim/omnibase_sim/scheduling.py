"""Real-time scheduling of the calling thread (Linux), as ros2_control's ``thread_priority`` does.

A paced physics thread under SCHED_FIFO is woken ahead of the ordinary processes that share its
core (a controller, a recorder, a build), so it keeps its 1 kHz slots on a loaded machine.  Needs
CAP_SYS_NICE or an ``rtprio`` limit; without them the thread keeps normal scheduling.
"""
from __future__ import annotations

import os

__all__ = ['set_thread_priority']


def set_thread_priority(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1-99) for the calling thread, or normal scheduling for 0.

    Returns None on success, else the reason it was refused (the scheduling is then unchanged).
    """
    try:
        if priority > 0:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        else:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError) as error:  # AttributeError: no sched_setscheduler (not Linux)
        return str(error) or type(error).__name__
    return None
