"""StaticSingleThreadedExecutor runs what rclpy's SingleThreadedExecutor runs: the same script of
messages, timers, services, clients, guard conditions and entities added while spinning gives the
same calls with either executor."""
from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.event_handler import SubscriptionEventCallbacks  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Int32, String  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

from omnibase_ros.executor import StaticSingleThreadedExecutor  # noqa: E402
from omnibase_ros.polling import NeverExecuted  # noqa: E402


def _spin_until(executor, predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


@contextmanager
def _nodes(executor_type, *names: str) -> Iterator[tuple[Any, list[Any]]]:
    """An executor of ``executor_type`` spinning nodes of these names in a context of their own."""
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = [rclpy.create_node(name, context=context) for name in names]
    executor = executor_type(context=context)
    for node in nodes:
        executor.add_node(node)
    try:
        yield executor, nodes
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def _script(executor_type) -> list:
    """What the callbacks saw, in order of kind: the same list from either executor."""
    calls: list = []
    with _nodes(executor_type, 'talker', 'listener') as (executor, (talker, listener)):
        publisher = talker.create_publisher(String, 'chatter', 10)
        listener.create_subscription(String, 'chatter', lambda msg: calls.append(('message', msg.data)), 10)
        listener.create_subscription(String, 'chatter', lambda msg: calls.append(('never', msg.data)), 10,
                                     callback_group=NeverExecuted())
        listener.create_service(SetBool, 'flip', lambda request, response: (
            setattr(response, 'success', not request.data), response)[1])
        client = talker.create_client(SetBool, 'flip')
        guard = talker.create_guard_condition(lambda: calls.append(('guard', None)))
        ticks: list[int] = []
        timer = listener.create_timer(0.01, lambda: ticks.append(1))

        assert _spin_until(executor, lambda: publisher.get_subscription_count() == 2)
        for text in ('a', 'b', 'c'):
            publisher.publish(String(data=text))
        assert _spin_until(executor, lambda: len([c for c in calls if c[0] == 'message']) == 3)
        assert _spin_until(executor, lambda: len(ticks) >= 3)
        timer.cancel()
        guard.trigger()
        assert _spin_until(executor, lambda: ('guard', None) in calls)
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(SetBool.Request(data=True))
        future.add_done_callback(lambda done: calls.append(('done callback', done.result().success)))  # a task
        assert _spin_until(executor, lambda: ('done callback', False) in calls)
        calls.append(('response', future.result().success))
        # a QoS event (a task too): a best-effort writer for a reliable reader
        listener.create_subscription(String, 'strict', lambda msg: None, QoSProfile(depth=10), event_callbacks=(
            SubscriptionEventCallbacks(incompatible_qos=lambda event: calls.append(('incompatible', None))
                                       if ('incompatible', None) not in calls else None)))
        talker.create_publisher(String, 'strict', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        assert _spin_until(executor, lambda: ('incompatible', None) in calls)
        # an entity created while spinning (the recorder subscribes to topics as they appear)
        talker.create_subscription(String, 'late', lambda msg: calls.append(('late', msg.data)), 10)
        late = listener.create_publisher(String, 'late', 10)
        assert _spin_until(executor, lambda: late.get_subscription_count() == 1)
        late.publish(String(data='d'))
        assert _spin_until(executor, lambda: ('late', 'd') in calls)
    return calls


def test_the_static_executor_runs_what_rclpys_runs() -> None:
    expected = [('message', 'a'), ('message', 'b'), ('message', 'c'), ('guard', None), ('done callback', False),
                ('response', False), ('incompatible', None), ('late', 'd')]
    assert _script(SingleThreadedExecutor) == expected
    assert _script(StaticSingleThreadedExecutor) == expected


def test_a_service_is_answered_while_a_1_khz_timer_keeps_the_static_executor_busy() -> None:
    """Services join a wait only now and then: a steady stream of other work must not starve them."""
    with _nodes(StaticSingleThreadedExecutor, 'server', 'caller') as (executor, (server, caller)):
        ticks: list[int] = []
        server.create_timer(0.001, lambda: ticks.append(1))
        server.create_service(SetBool, 'flip', lambda request, response: (
            setattr(response, 'success', not request.data), response)[1])
        client = caller.create_client(SetBool, 'flip')
        assert client.wait_for_service(timeout_sec=10.0)
        answers = []
        for data in (True, False, True):
            future = client.call_async(SetBool.Request(data=data))
            assert _spin_until(executor, future.done)
            answers.append(future.result().success)
        assert answers == [False, True, False]
        assert len(ticks) > 0  # the timer ran between the requests


def test_a_subscription_swapped_in_a_callback_for_one_of_another_type_receives() -> None:
    """The controller swaps its cmd_vel subscription from a timer, for one of another type: the old
    one must be gone at once, or the new one cannot be made."""
    with _nodes(StaticSingleThreadedExecutor, 'talker', 'listener') as (executor, (talker, listener)):
        publisher = talker.create_publisher(String, 'chatter', 10)
        heard: list[int] = []
        subscriptions = [listener.create_subscription(String, 'chatter', lambda msg: heard.append('old'), 10)]

        def swap() -> None:
            if len(subscriptions) == 1:
                listener.destroy_subscription(subscriptions[0])
                subscriptions.append(listener.create_subscription(Int32, 'chatter',
                                                                  lambda msg: heard.append(msg.data), 10))
        assert _spin_until(executor, lambda: publisher.get_subscription_count() == 1)
        talker.destroy_publisher(publisher)  # a String publisher in this process would hold the topic's type
        timer = listener.create_timer(0.01, swap)
        assert _spin_until(executor, lambda: len(subscriptions) == 2)  # the Int32 one could be made
        timer.cancel()
        numbers = talker.create_publisher(Int32, 'chatter', 10)
        assert _spin_until(executor, lambda: numbers.get_subscription_count() == 1)
        numbers.publish(Int32(data=7))
        assert _spin_until(executor, lambda: heard == [7])

