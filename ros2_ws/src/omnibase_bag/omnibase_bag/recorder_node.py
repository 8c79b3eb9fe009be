"""``ros2 run omnibase_bag recorder``: record topics of any ROS graph to a rosbag2 MCAP bag.

Topics are subscribed raw (the serialized bytes as received, never decoded) as soon as they
appear in the graph, with a publisher or only a subscriber, so topics that appear after the start
are picked up and a topic known before its publisher loses none of its first messages.  A poller
thread takes the messages of all subscriptions in batches (the executor only discovers topics,
:mod:`omnibase_ros.polling`) and a writer thread writes them (:mod:`omnibase_bag.background`).
The log time of a message is its reception time, or the node's clock when ``use_sim_time`` is
on; the publish time is the publisher's source timestamp, as ``ros2 bag record`` does.  SIGINT/SIGTERM finish the file; a write error (disk full, unwritable
path) is logged as one line, what was written is kept, and the recorder exits with status 2.
"""
from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile

from omnibase_ros.entry_point import run_node
from omnibase_ros.parameters import ParameterSpec, ParameterValueError, declare_parameters
from omnibase_ros.polling import NeverExecuted, taken_messages

from .background import BackgroundWriter
from .definitions import DefinitionSource
from .errors import BagError
from .message_types import message_class
from .qos import QosProfile
from .ros_qos import from_rclpy, subscription_qos
from .scheduling import prioritize_middleware_threads
from .writer import COMPRESSIONS, BagWriter

__all__ = ['DEFAULT_TOPICS', 'RECORDER_PARAMETERS', 'Recorder', 'main']

DEFAULT_TOPICS = ('/clock cmd_vel joint_states odom energy rolling_forces wheel_torque_cmd '
                  'controller_state disturbance')

_POLL_MIN = 0.0005  # s between polls of the subscriptions while messages come
_POLL_MAX = 0.01  # s between polls when nothing comes

RECORDER_PARAMETERS = (
    ParameterSpec('output', str, '', 'bag directory to create; empty: rosbag2_YYYY_MM_DD-HH_MM_SS '
                  'in the working directory', read_only=True),
    ParameterSpec('topics', str, DEFAULT_TOPICS, 'topics to record, separated by spaces or commas; '
                  'relative names resolve in the node namespace', read_only=True),
    ParameterSpec('all_topics', bool, False, 'record every topic but hidden ones (ignores topics)',
                  read_only=True),
    ParameterSpec('discovery_period', float, 0.2, 'wall time (s) between looks for new topics',
                  minimum=0.01, maximum=60.0, read_only=True),
    ParameterSpec('queue_depth', int, 10000, 'history depth of each subscription (messages): '
                  'absorbs bursts while the recorder is busy', minimum=1, maximum=1_000_000, read_only=True),
    ParameterSpec('chunk_size', int, 1 << 20, 'MCAP chunk size (bytes)', minimum=1, maximum=1 << 30,
                  read_only=True),
    ParameterSpec('max_chunk_duration', float, 0.5, 'wall time (s) after which an open chunk is '
                  'written anyway: at most this much is lost when the process is killed',
                  minimum=0.01, maximum=3600.0, read_only=True),
    ParameterSpec('compression', str, 'none', 'chunk compression', choices=tuple(COMPRESSIONS),
                  read_only=True),
    ParameterSpec('thread_priority', int, 20, 'SCHED_FIFO priority (1-99) of the middleware threads that '
                  'receive the messages, so that a loaded machine does not delay them; 0: normal '
                  'scheduling (needs CAP_SYS_NICE or an rtprio limit, else one log line)',
                  minimum=0, maximum=99, read_only=True),
)


class _TopicTap:
    """The raw subscription of one topic and where its messages go.

    The topic's channel is registered at its first message, with the QoS profiles its publishers
    offer by then.  ``provisional`` marks a subscription made before the topic had publishers.
    """

    def __init__(self, register: Callable[[], int], put: Callable[[int, int, bytes, int], None],
                 log_time: Callable[[dict], int], provisional: bool) -> None:
        self.subscription = None
        self.provisional = provisional
        self._channel_id: int | None = None
        self._register = register
        self._put = put
        self._log_time = log_time

    def drain(self) -> int:
        """Record every message the subscription holds now; return how many."""
        count = 0
        for data, info in taken_messages(self.subscription):
            if self._channel_id is None:
                self._channel_id = self._register()
            self._put(self._channel_id, self._log_time(info), data, info['source_timestamp'])
            count += 1
        return count


class Recorder(Node):
    """Records the chosen topics to one bag directory."""

    def __init__(self, **kwargs) -> None:
        super().__init__('recorder', **kwargs)
        self.params = declare_parameters(self, RECORDER_PARAMETERS)
        if self.params['thread_priority'] > 0:
            refused = prioritize_middleware_threads(self.params['thread_priority'])
            if refused:
                self.get_logger().info(f'middleware threads keep normal scheduling (SCHED_FIFO '
                                       f"{self.params['thread_priority']} refused: {refused})")
        self._wanted = {self._resolve(name) for name in re.split(r'[\s,]+', self.params['topics']) if name}
        self._definitions = DefinitionSource()
        self._taps: dict[str, _TopicTap] = {}
        self._unknown_types: set[str] = set()
        self._finished = False
        self._polled = NeverExecuted()  # the poller thread takes their messages
        self._taps_lock = threading.Lock()
        self._stop_polling = threading.Event()
        output = self.params['output'] or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        writer = BagWriter(Path(output).absolute(), chunk_size=self.params['chunk_size'],
                           max_chunk_duration=self.params['max_chunk_duration'],
                           compression=self.params['compression'])
        self._background = BackgroundWriter(writer, lambda reason: self.get_logger().error(reason))
        if self.get_parameter('use_sim_time').value:
            self._log_time = self._clock_time
        else:
            self._log_time = _received_time
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params['discovery_period'], self.discover, clock=wall)
        self.get_logger().info(f'recording to {writer.directory}: '
                               + ('all topics' if self.params['all_topics'] else ' '.join(sorted(self._wanted))))
        self.discover()
        self._poller = threading.Thread(target=self._poll, name='recorder_poller', daemon=True)
        self._poller.start()

    def _poll(self) -> None:
        """Take the messages of every subscription, more often while they come (poller thread)."""
        pause = _POLL_MIN
        while not self._stop_polling.wait(pause):
            with self._taps_lock:
                taken = sum(tap.drain() for tap in self._taps.values())
            pause = _POLL_MIN if taken else min(2.0 * pause, _POLL_MAX)

    def discover(self) -> None:
        """Subscribe to the chosen topics of the graph (publishers or subscribers); stop if writing failed.

        A topic seen before any publisher gets a reliable subscription (rosbag2's default), made
        best effort when the publishers that come offer only that.
        """
        if self._background.error is not None:
            raise BagError(self._background.error)
        for name, types in self.get_topic_names_and_types():
            if not self._chosen(name):
                continue
            tap = self._taps.get(name)
            if tap is None:
                self._subscribe(name, types[0])
            elif tap.provisional:
                self._adapt(name, tap)

    def _chosen(self, name: str) -> bool:
        if self.params['all_topics']:
            return not any(part.startswith('_') for part in name.split('/'))
        return name in self._wanted

    def _offers(self, name: str) -> list[QosProfile]:
        return [from_rclpy(info.qos_profile) for info in self.get_publishers_info_by_topic(name)]

    def _subscribe(self, name: str, type_name: str) -> None:
        if type_name in self._unknown_types:
            return
        try:
            message_type = message_class(type_name)
        except LookupError:
            self._unknown_types.add(type_name)
            self.get_logger().warning(f"cannot record '{name}': type {type_name} is not installed here")
            return
        offers = self._offers(name)
        tap = _TopicTap(lambda: self._register(name, type_name), self._background.put, self._log_time,
                        provisional=not offers)
        qos = subscription_qos(offers, self.params['queue_depth'])
        tap.subscription = self._raw_subscription(message_type, name, qos)
        with self._taps_lock:
            self._taps[name] = tap
        self.get_logger().info(f"subscribed to '{name}' ({type_name})")

    def _adapt(self, name: str, tap: _TopicTap) -> None:
        offers = self._offers(name)
        if not offers:
            return
        tap.provisional = False
        wanted = subscription_qos(offers, self.params['queue_depth'])
        current = tap.subscription.qos_profile
        if (wanted.reliability, wanted.durability) != (current.reliability, current.durability):
            with self._taps_lock:
                tap.drain()
                message_type = tap.subscription.msg_type
                self.destroy_subscription(tap.subscription)
                tap.subscription = self._raw_subscription(message_type, name, wanted)
            self.get_logger().info(f"'{name}': subscription adapted to its publishers' QoS")

    def _raw_subscription(self, message_type: type, name: str, qos: QoSProfile):
        return self.create_subscription(message_type, name, _never_called, qos, raw=True,
                                        callback_group=self._polled)

    def _register(self, name: str, type_name: str) -> int:
        """The topic's channel, at its first message (poller thread)."""
        publishers = self.get_publishers_info_by_topic(name)
        endpoints = publishers or self.get_subscriptions_info_by_topic(name)
        offers = [from_rclpy(info.qos_profile) for info in publishers]
        type_hash = str(endpoints[0].topic_type_hash) if endpoints else ''
        return self._background.add_topic(name, type_name, self._definitions.definition(type_name), offers, type_hash)

    def _clock_time(self, info: dict) -> int:
        return self.get_clock().now().nanoseconds

    def _resolve(self, name: str) -> str:
        """The fully qualified name of a ``topics`` entry; an invalid name is a ValueError."""
        try:
            return self.resolve_topic_name(name)
        except RuntimeError as error:  # rclpy's RCLError
            reason = str(error).removeprefix('failed to resolve name: ').split(', at ')[0]
            raise ParameterValueError(f'topics: {name!r} is not a valid topic name ({reason})') from None

    def on_shutdown(self) -> None:
        """Record what the subscriptions still hold, then finish the bag."""
        self._stop_poller()
        for tap in self._taps.values():
            tap.drain()
        self.finish()

    def _stop_poller(self) -> None:
        self._stop_polling.set()
        self._poller.join()

    def finish(self) -> None:
        """Finish the bag (once) and log what it holds."""
        if self._finished:
            return
        self._finished = True
        self._stop_poller()
        background = self._background
        try:
            background.close()
        except BagError as error:
            self.get_logger().error(str(error))
        writer = background.writer
        lost = background.received - writer.message_count
        self.get_logger().info(f'{writer.message_count} messages on {len(writer.topics)} topics in '
                               f'{writer.directory}' + (f' ({lost} received but not written)' if lost else ''))

    def destroy_node(self) -> None:
        self.finish()
        super().destroy_node()


def _received_time(info: dict) -> int:
    return info['received_timestamp']


def _never_called(data: bytes) -> None:
    """Callback of the polled subscriptions (rclpy requires one)."""


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag recorder``."""
    return run_node(Recorder, args)
