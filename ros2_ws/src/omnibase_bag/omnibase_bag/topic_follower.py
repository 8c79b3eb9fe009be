"""Raw subscriptions to the chosen topics of a graph, made as the topics appear, and polled.

What the recorder and the live view share: topics are subscribed raw (the serialized bytes as
received, never decoded) as soon as they appear in the graph, with a publisher or only a
subscriber, so topics that appear after the start are picked up and a topic known before its
publisher loses none of its first messages.  A topic seen before any publisher gets a reliable
volatile subscription (rosbag2's default), adapted to the publishers' QoS when they come (best
effort, transient local).  A thread of the node takes the messages of all subscriptions in
batches (:meth:`TopicFollower.poll`); the executor only discovers topics.
"""
from __future__ import annotations

import re
import threading
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile

from omnibase_ros.parameters import ParameterValueError
from omnibase_ros.polling import NeverExecuted, taken_messages

from .message_types import message_class
from .offered_qos import QosProfile
from .rclpy_qos import from_rclpy, subscription_qos

__all__ = ['TopicFollower', 'TopicTap', 'resolve_topics']

_POLL_MIN = 0.0005  # s between polls of the subscriptions while messages come
_POLL_MAX = 0.01  # s between polls when nothing comes


def resolve_topics(node: Node, text: str) -> set[str]:
    """The fully qualified names of the ``topics`` parameter (names separated by spaces or commas).

    Relative names resolve in the node namespace; an invalid name is a ParameterValueError.
    """
    names = set()
    for name in re.split(r'[\s,]+', text):
        if not name:
            continue
        try:
            names.add(node.resolve_topic_name(name))
        except RuntimeError as error:  # rclpy's RCLError
            reason = str(error).removeprefix('failed to resolve name: ').split(', at ')[0]
            raise ParameterValueError(f'topics: {name!r} is not a valid topic name ({reason})') from None
    return names


class TopicTap:
    """The raw subscription of one topic; ``sink`` is the user's per-topic object (a channel)."""

    def __init__(self, name: str, type_name: str, provisional: bool) -> None:
        self.name = name
        self.type_name = type_name
        self.provisional = provisional
        """Subscribed before the topic had publishers."""
        self.subscription: Any = None
        self.sink: Any = None


Deliver = Callable[[TopicTap, bytes, dict], None]
"""Called with the tap, the message bytes and the message info (poller thread)."""


class TopicFollower:
    """Subscribes ``node`` to the topics ``chosen`` picks, and hands their messages to ``deliver``.

    ``on_subscribed(tap)``, if given, runs when a topic is subscribed (executor thread).
    """

    def __init__(self, node: Node, chosen: Callable[[str], bool], depth: int, deliver: Deliver,
                 on_subscribed: Callable[[TopicTap], None] | None = None) -> None:
        self._node = node
        self._chosen = chosen
        self._depth = depth
        self._deliver = deliver
        self._on_subscribed = on_subscribed
        self._polled = NeverExecuted()
        self._lock = threading.Lock()
        self.taps: dict[str, TopicTap] = {}
        self._unknown_types: set[str] = set()

    def discover(self) -> None:
        """Subscribe to the chosen topics of the graph; adapt provisional subscriptions."""
        for name, types in self._node.get_topic_names_and_types():
            if not self._chosen(name):
                continue
            tap = self.taps.get(name)
            if tap is None:
                self._subscribe(name, types[0])
            elif tap.provisional:
                self._adapt(tap)

    def drain(self) -> int:
        """Deliver every message the subscriptions hold now; return how many."""
        count = 0
        with self._lock:
            for tap in self.taps.values():
                count += self._drain(tap)
        return count

    def poll(self, stop: threading.Event, busy_pause: float = _POLL_MIN) -> None:
        """Drain until ``stop`` is set (the node's poller thread).

        ``busy_pause`` s pass between drains while messages come, up to ``_POLL_MAX`` when none
        come: a longer pause takes larger batches, for less CPU and more latency.
        """
        pause = busy_pause
        while not stop.wait(pause):
            pause = busy_pause if self.drain() else min(2.0 * pause, max(_POLL_MAX, busy_pause))

    def offers(self, name: str) -> list[QosProfile]:
        """The QoS profiles the publishers of ``name`` offer now."""
        return [from_rclpy(info.qos_profile) for info in self._node.get_publishers_info_by_topic(name)]

    def _drain(self, tap: TopicTap) -> int:
        count = 0
        for data, info in taken_messages(tap.subscription):
            self._deliver(tap, data, info)
            count += 1
        return count

    def _subscribe(self, name: str, type_name: str) -> None:
        if type_name in self._unknown_types:
            return
        try:
            message_type = message_class(type_name)
        except LookupError:
            self._unknown_types.add(type_name)
            self._node.get_logger().warning(f"cannot subscribe to '{name}': type {type_name} is not installed here")
            return
        offers = self.offers(name)
        tap = TopicTap(name, type_name, provisional=not offers)
        tap.subscription = self._raw_subscription(message_type, name, subscription_qos(offers, self._depth))
        if self._on_subscribed is not None:
            self._on_subscribed(tap)
        with self._lock:
            self.taps[name] = tap
        self._node.get_logger().info(f"subscribed to '{name}' ({type_name})")

    def _adapt(self, tap: TopicTap) -> None:
        offers = self.offers(tap.name)
        if not offers:
            return
        tap.provisional = False
        wanted = subscription_qos(offers, self._depth)
        current = tap.subscription.qos_profile
        if (wanted.reliability, wanted.durability) != (current.reliability, current.durability):
            with self._lock:
                self._drain(tap)
                message_type = tap.subscription.msg_type
                self._node.destroy_subscription(tap.subscription)
                tap.subscription = self._raw_subscription(message_type, tap.name, wanted)
            self._node.get_logger().info(f"'{tap.name}': subscription adapted to its publishers' QoS")

    def _raw_subscription(self, message_type: type, name: str, qos: QoSProfile) -> Any:
        return self._node.create_subscription(message_type, name, _never_called, qos, raw=True,
                                              callback_group=self._polled)


def _never_called(data: bytes) -> None:
    """Callback of the polled subscriptions (rclpy requires one)."""
