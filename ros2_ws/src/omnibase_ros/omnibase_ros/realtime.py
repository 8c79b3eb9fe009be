"""SCHED_FIFO for the threads of this process that must keep their time on a loaded machine (Linux).

A node whose executor thread and middleware threads (Fast DDS, Jazzy's default, names them
``dds.*``) run under SCHED_FIFO is woken ahead of the ordinary processes sharing its core: a
controller then answers each state in time although CPU burners or builds run beside it. Only the
calling thread and the middleware's threads are raised (a math library's pool that spins while it
waits keeps normal scheduling). Needs CAP_SYS_NICE or an ``rtprio`` limit; without them the
threads keep normal scheduling and the reason is returned.
"""
from __future__ import annotations

import os
import threading

__all__ = ['MIDDLEWARE_THREAD_PREFIXES', 'prioritize_node_threads']

MIDDLEWARE_THREAD_PREFIXES = ('dds.',)


def prioritize_node_threads(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1-99) for the calling thread and the middleware threads.

    Returns None on success, else why it was refused (the scheduling is then unchanged).
    """
    own = threading.get_native_id()
    try:
        for entry in os.listdir('/proc/self/task'):
            try:
                with open(f'/proc/self/task/{entry}/comm') as comm:
                    if int(entry) != own and not comm.read().startswith(MIDDLEWARE_THREAD_PREFIXES):
                        continue
                os.sched_setscheduler(int(entry), os.SCHED_FIFO, os.sched_param(priority))
            except (FileNotFoundError, ProcessLookupError):  # the thread ended meanwhile
                continue
    except (AttributeError, OSError) as error:  # AttributeError: no sched_setscheduler (not Linux)
        return str(error) or type(error).__name__
    return None
