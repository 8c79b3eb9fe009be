"""The ``main()`` of omnibase nodes, one or several in one process: spin, stop cleanly, never end on a traceback for bad input."""
from __future__ import annotations

import functools
import signal
import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .executor import StaticSingleThreadedExecutor
from .unknown_parameters import check_parameters


SIGNAL_CHECK_PERIOD = 0.2  # s: how often the executor returns to Python, where signals are handled


class _Signals:
    """SIGINT or SIGTERM seen by this process's run."""

    spinning = False
    received = False


def _interrupt(signum: int, frame: object) -> None:
    """SIGINT/SIGTERM: end the spin when it next returns to Python; before the spin, at once.

    An exception raised from the handler during the spin can land inside a call into rclpy's C
    extension (taking a message), which pybind11 reports as a RuntimeError ('Unable to convert
    call argument'), a traceback instead of a clean stop; so the spin only notes it.
    """
    if not _Signals.spinning:
        raise KeyboardInterrupt
    _Signals.received = True


class RunContext(Context):
    """A context whose ``try_shutdown()`` from a node only asks the run to end.

    A node ends its process by shutting its context down (the scenario player when its scenario is
    done, the simulator through ``shutdown_trigger`` when its physics thread failed).  Shut down
    at once, the context would take the other nodes' publishers with it before their last action
    (a zero torque, a finished bag); so here the request only ends the spin, and ``finish()``
    shuts the context down after every node's ``on_shutdown()``.
    """

    def __init__(self) -> None:
        super().__init__()
        self._end_requested = False

    @property
    def end_requested(self) -> bool:
        """Whether a node asked the run to end."""
        return self._end_requested

    def try_shutdown(self) -> None:
        self._end_requested = True

    def finish(self) -> None:
        """Shut the context down, if not already shut down."""
        super().try_shutdown()


def _spin(context: Context, nodes: Sequence[Node], executor: Executor) -> None:
    """Spin like ``rclpy.spin``, but come back to Python now and then so that signals are seen."""
    for node in nodes:
        executor.add_node(node)
    _Signals.spinning = True
    try:
        while (context.ok() and not _Signals.received
               and not (isinstance(context, RunContext) and context.end_requested)):
            executor.spin_once(timeout_sec=SIGNAL_CHECK_PERIOD)
    finally:
        _Signals.spinning = False
        for node in nodes:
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
    """Create the node (in rclpy's default context), spin it until SIGINT/SIGTERM, run its
    ``on_shutdown()``, return an exit code: the ``main()`` of each node's executable.

    A node that shuts the context down ends the run at once (its ``on_shutdown()`` is skipped).
    Signals, a ValueError while the node is built and the exit code are handled as ``run_nodes``
    describes.
    """
    return _run(rclpy.get_default_context(), [make_node], args, StaticSingleThreadedExecutor)


def run_nodes(makers: Sequence[Callable[..., Node]], args: Sequence[str] | None = None,
              executor: Callable[..., Executor] = StaticSingleThreadedExecutor) -> int:
    """Create the nodes, spin them in one executor until SIGINT/SIGTERM or a node ends the run.

    Each maker is called with ``context=``, in order (a node class, or a function taking
    ``**kwargs``); the context is a :class:`RunContext`, so a node ending the run still lets every
    node take its last action.  At the end each node's ``on_shutdown()`` runs, in the same order
    (a zero command, a finished bag), then the nodes are destroyed and the context shut down.
    rclpy's own signal handlers would shut the context down before that, so SIGINT and SIGTERM
    raise KeyboardInterrupt here instead; the executor wakes every ``SIGNAL_CHECK_PERIOD`` so that
    Python sees the signal even on idle nodes.  Each node's overrides are checked once it is built
    (:func:`~omnibase_ros.unknown_parameters.check_parameters`: a warning per unknown name).  A
    ValueError while a node is built (an invalid parameter, or an unknown one under
    ``strict_parameters``) is logged as one line and gives exit code 2; otherwise the code is the first
    non-zero ``exit_code`` attribute of the nodes (a failure a node logged itself), else 0.
    """
    context = RunContext()
    return _run(context, [functools.partial(make, context=context) for make in makers], args, executor)


def _run(context: Context, makers: Sequence[Callable[[], Node]], args: Sequence[str] | None,
         executor: Callable[..., Executor]) -> int:
    rclpy.init(args=list(args) if args is not None else None, context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    _Signals.received = False
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    nodes: list[Node] = []
    code = 0
    try:
        for make_node in makers:
            nodes.append(make_node())
            check_parameters(nodes[-1], sys.argv if args is None else args)
        _spin(context, nodes, executor(context=context))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as error:
        print(f'[ERROR] {error}', file=sys.stderr)
        code = 2
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        for node in nodes:
            on_shutdown = getattr(node, 'on_shutdown', None)
            if on_shutdown is not None and context.ok():
                on_shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        if isinstance(context, RunContext):
            context.finish()
        else:
            rclpy.try_shutdown()
    return code or next((node.exit_code for node in nodes if getattr(node, 'exit_code', 0)), 0)
