"""``shutdown_trigger``: another thread's request shuts the context down on the executor's thread only."""
from __future__ import annotations

import threading

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from omnibase_ros.entry_point import shutdown_trigger  # noqa: E402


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
