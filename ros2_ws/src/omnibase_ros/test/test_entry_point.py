"""``shutdown_trigger`` shuts the context down on the executor's thread only; ``run_nodes`` ends a run of
several nodes with each node's last action, also when a node ends it."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from omnibase_ros.entry_point import run_nodes, shutdown_trigger  # noqa: E402


def test_a_trigger_from_another_thread_waits_for_the_executor() -> None:
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('trigger_test', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        requester = threading.Thread(target=shutdown_trigger(node))
        requester.start()
        requester.join()
        assert context.ok(), 'the context was shut down outside the executor'
        executor.spin_once(timeout_sec=5.0)
        assert not context.ok(), 'the executor did not act on the trigger'
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class _Recording:
    """Nodes for ``run_nodes`` that note their last actions; the first one ends the run as the scenario player does."""

    actions: list[tuple[str, bool]] = []

    @classmethod
    def node(cls, name: str, ends_run: bool = False, exit_code: int = 0):
        def make(**kwargs):
            node = rclpy.create_node(name, **kwargs)
            node.exit_code = exit_code
            publisher = node.create_publisher(String, 'last_action', 10)

            def on_shutdown() -> None:
                publisher.publish(String(data=name))  # raises if the context were shut down already
                cls.actions.append((name, node.context.ok()))

            node.on_shutdown = on_shutdown
            if ends_run:
                node.create_timer(0.05, lambda: rclpy.try_shutdown(context=node.context))
            return node
        return make


@pytest.fixture
def restored_signals():
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    _Recording.actions = []
    yield
    for sig, handler in handlers.items():
        signal.signal(sig, handler)


def test_a_node_ending_the_run_lets_every_node_take_its_last_action(restored_signals) -> None:
    makers = [_Recording.node('first'), _Recording.node('player', ends_run=True), _Recording.node('last')]
    assert run_nodes(makers, ['run_nodes_test']) == 0
    assert _Recording.actions == [('first', True), ('player', True), ('last', True)]


def test_the_exit_code_is_the_first_failure_a_node_reported(restored_signals) -> None:
    makers = [_Recording.node('fine'), _Recording.node('failed', ends_run=True, exit_code=3),
              _Recording.node('also_failed', exit_code=4)]
    assert run_nodes(makers, ['run_nodes_test']) == 3


def test_sigterm_during_the_spin_stops_every_node_with_its_last_action(restored_signals) -> None:
    # The handler only notes the signal: raised inside a call into rclpy's C extension it became a
    # RuntimeError and a traceback (a simulator stopped by the orchestrator under load).
    def signaller(**kwargs):
        node = rclpy.create_node('signaller', **kwargs)
        node.create_timer(0.05, lambda: os.kill(os.getpid(), signal.SIGTERM))
        return node

    assert run_nodes([_Recording.node('first'), signaller, _Recording.node('last')], ['run_nodes_test']) == 0
    assert _Recording.actions == [('first', True), ('last', True)]


def test_an_invalid_node_is_exit_code_two_and_the_others_still_stop(restored_signals, capsys) -> None:
    def invalid(**kwargs):
        raise ValueError('gain: must be positive')

    assert run_nodes([_Recording.node('built'), invalid], ['run_nodes_test']) == 2
    assert _Recording.actions == [('built', True)]
    assert capsys.readouterr().err.strip() == '[ERROR] gain: must be positive'


@pytest.mark.slow  # starts processes
def test_run_node_takes_a_maker_without_arguments() -> None:
    # A process of its own: run_node initialises rclpy's default context, as the executables'
    # main() do, and other tests of this session may hold that context already.
    script = textwrap.dedent("""
        import rclpy
        from omnibase_ros.entry_point import run_node

        def make():
            node = rclpy.create_node('single')
            node.create_timer(0.05, lambda: rclpy.try_shutdown(context=node.context))
            return node

        raise SystemExit(run_node(make, ['run_node_test']))
    """)
    assert subprocess.run([sys.executable, '-c', script], timeout=60).returncode == 0
