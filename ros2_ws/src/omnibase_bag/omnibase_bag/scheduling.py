"""Real-time scheduling for the middleware's receiving threads of this process (Linux).

The DDS threads that receive samples work in short bursts; when a loaded machine delays them for
longer than a publisher's history lasts (10 messages at 1 kHz: 10 ms), reliable delivery cannot
repeat what was lost.  Under SCHED_FIFO they preempt the ordinary processes sharing their core.
Only the middleware's threads are raised (Fast DDS, Jazzy's default, names them ``dds.*``): the
Python threads, and the math libraries' pools that spin while they wait, keep normal scheduling,
so that an overloaded recorder never starves the nodes it records.  Needs CAP_SYS_NICE or an
``rtprio`` limit; without them the threads keep normal scheduling.
"""
from __future__ import annotations

import os

__all__ = ['MIDDLEWARE_THREAD_PREFIXES', 'prioritize_middleware_threads']

MIDDLEWARE_THREAD_PREFIXES = ('dds.',)


def prioritize_middleware_threads(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1-99) for the middleware threads of this process.

    Returns None on success, else why it was refused (or that there were none).
    """
    raised = 0
    try:
        for entry in os.listdir('/proc/self/task'):
            try:
                with open(f'/proc/self/task/{entry}/comm') as comm:
                    if not comm.read().startswith(MIDDLEWARE_THREAD_PREFIXES):
                        continue
                os.sched_setscheduler(int(entry), os.SCHED_FIFO, os.sched_param(priority))
                raised += 1
            except (FileNotFoundError, ProcessLookupError):  # the thread ended meanwhile
                continue
    except (AttributeError, OSError) as error:  # AttributeError: no sched_setscheduler (not Linux)
        return str(error) or type(error).__name__
    return None if raised else f"no middleware threads named {', '.join(MIDDLEWARE_THREAD_PREFIXES)}*"
