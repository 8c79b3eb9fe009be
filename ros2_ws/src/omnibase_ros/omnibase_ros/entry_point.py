"""The ``main()`` of an omnibase node: spin, stop cleanly, never end on a traceback for bad input."""
from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence
from typing import Protocol

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


class StoppableNode(Protocol):
    """A node that may have a last action before it is destroyed (a zero command, a closed file)."""

    def get_logger(self): ...
    def destroy_node(self) -> None: ...


SIGNAL_CHECK_PERIOD = 0.2  # s: how often the executor returns to Python, where signals are handled


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _spin(node: Node) -> None:
    """Spin like ``rclpy.spin``, but come back to Python now and then so that signals are seen."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=SIGNAL_CHECK_PERIOD)
    finally:
        executor.remove_node(node)
        executor.shutdown()


def shutdown_trigger(node: Node) -> Callable[[], None]:
    """A function that any thread may call to have the node's executor shut the context down.

    A context shut down from another thread can vanish between the executor's ``ok()`` check and
    its next wait, which then fails with RCLError; a guard condition moves the shutdown onto the
    executor's own thread.  Nothing happens until the node is spun.
    """
    guard = node.create_guard_condition(node.context.try_shutdown)
    return guard.trigger


def run_node(make_node: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Create the node, spin it until SIGINT/SIGTERM, run its ``on_shutdown()``, return an exit code.

    rclpy's own signal handlers would shut the context down before a node could publish its last
    message, so SIGINT and SIGTERM raise KeyboardInterrupt here instead, and the context is shut
    down after ``on_shutdown()``; the executor wakes every ``SIGNAL_CHECK_PERIOD`` so that Python
    sees the signal even on an idle node.  A ValueError while the node is built (an invalid parameter) is
    logged as one line and gives exit code 2; otherwise the code is the node's ``exit_code``
    attribute (a failure it logged itself), 0 when it has none.
    """
    rclpy.init(args=list(args) if args is not None else None,
               signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    node = None
    code = 0
    try:
        node = make_node()
        _spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as error:
        print(f'[ERROR] {error}', file=sys.stderr)
        code = 2
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            on_shutdown = getattr(node, 'on_shutdown', None)
            if on_shutdown is not None and rclpy.ok():
                on_shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return code or getattr(node, 'exit_code', 0)
