"""Subscriptions that no executor runs: a thread of the node takes their messages itself.

rclpy's executor wakes once per message and rebuilds its wait set each time, all in Python, in
the thread that spins; a node with its own worker thread (the simulator's physics, the recorder's
poller) can instead put a subscription in :class:`NeverExecuted` and drain it with
:func:`taken_messages` when it suits it, as ``rclpy.wait_for_message`` takes its message.
"""
from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.subscription import Subscription

__all__ = ['NeverExecuted', 'taken_messages']


class NeverExecuted(CallbackGroup):
    """A callback group the executors neither wait for nor run."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        pass


def taken_messages(subscription: Subscription) -> Iterator[tuple[Any, dict]]:
    """Every message waiting in ``subscription`` now, with its message info, oldest first.

    Messages are deserialised to ``subscription.msg_type`` (bytes for a raw subscription).
    """
    with subscription.handle:
        while (taken := subscription.handle.take_message(subscription.msg_type, subscription.raw)) is not None:
            yield taken
