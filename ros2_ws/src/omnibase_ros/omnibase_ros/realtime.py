"""SCHED_FIFO for the threads of this process that must keep their time on a loaded machine (Linux).

A thread under SCHED_FIFO is woken ahead of the ordinary processes sharing its core, as
ros2_control's ``thread_priority`` does: the simulator's paced physics thread keeps its 1 kHz
slots (:func:`set_thread_priority`), a controller answers each state in time
(:func:`prioritize_node_threads`: its executor thread and the middleware's), a recorder's
middleware threads (Fast DDS, Jazzy's default, names them ``dds.*``) receive every sample before a
publisher's history runs out (:func:`prioritize_middleware_threads`).  Only those threads are
raised: the math libraries' pools that spin while they wait keep normal scheduling, so that an
overloaded node never starves the others.  Needs CAP_SYS_NICE or an ``rtprio`` limit; without
them the threads keep normal scheduling and the reason is returned.
"""
from __future__ import annotations

import os
import threading

__all__ = ['MIDDLEWARE_THREAD_PREFIXES', 'prioritize_middleware_threads', 'prioritize_node_threads',
           'set_thread_priority']

MIDDLEWARE_THREAD_PREFIXES = ('dds.',)


def _refusal(error: Exception) -> str:
    return str(error) or type(error).__name__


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
        return _refusal(error)
    return None


def _prioritize_threads(priority: int, with_calling_thread: bool) -> tuple[int, str | None]:
    """SCHED_FIFO for the middleware threads (and the calling one): how many, and why not."""
    own = threading.get_native_id() if with_calling_thread else None
    raised = 0
    try:
        for entry in os.listdir('/proc/self/task'):
            try:
                with open(f'/proc/self/task/{entry}/comm') as comm:
                    if int(entry) != own and not comm.read().startswith(MIDDLEWARE_THREAD_PREFIXES):
                        continue
                os.sched_setscheduler(int(entry), os.SCHED_FIFO, os.sched_param(priority))
                raised += 1
            except (FileNotFoundError, ProcessLookupError):  # the thread ended meanwhile
                continue
    except (AttributeError, OSError) as error:  # AttributeError: no sched_setscheduler (not Linux)
        return raised, _refusal(error)
    return raised, None


def prioritize_node_threads(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1-99) for the calling thread and the middleware threads.

    Returns None on success, else why it was refused.
    """
    return _prioritize_threads(priority, with_calling_thread=True)[1]


def prioritize_middleware_threads(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1-99) for the middleware threads of this process.

    Returns None on success, else why it was refused (or that there were none).
    """
    raised, refused = _prioritize_threads(priority, with_calling_thread=False)
    if refused is None and not raised:
        return f"no middleware threads named {', '.join(MIDDLEWARE_THREAD_PREFIXES)}*"
    return refused
