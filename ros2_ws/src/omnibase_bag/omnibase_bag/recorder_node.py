"""``ros2 run omnibase_bag recorder``: record topics of any ROS graph to a rosbag2 MCAP bag.

Topics are subscribed raw as soon as they appear in the graph and polled in batches by a poller
thread (:mod:`omnibase_bag.topic_follower`); a writer thread writes them
(:mod:`omnibase_bag.background`).  A topic's channel is registered at its first message, with the
QoS profiles its publishers offer by then.
The log time of a message is its reception time, or the node's clock when ``use_sim_time`` is
on; the publish time is the publisher's source timestamp, as ``ros2 bag record`` does.  SIGINT/SIGTERM finish the file; a write error (disk full, unwritable
path) is logged as one line, what was written is kept, and the recorder exits with status 2.
The bag carries the platform it was recorded on (:mod:`omnibase_bag.platform_info`) as an MCAP
metadata record and in ``metadata.yaml``'s ``custom_data``.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from omnibase_ros.contract import (CLOCK_TOPIC, CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, DISTURBANCE_TOPIC,
                                   STATE_TOPICS, WHEEL_TORQUE_CMD_TOPIC)
from omnibase_ros.entry_point import run_node
from omnibase_ros.parameters import ParameterSpec, declare_parameters
from omnibase_ros.realtime import prioritize_middleware_threads

from .background import BackgroundWriter
from .definitions import DefinitionSource
from .errors import BagError
from .platform_info import PLATFORM_RECORD, describe_platform
from .rclpy_qos import from_rclpy
from .topic_follower import TopicFollower, TopicTap, resolve_topics
from .writer import COMPRESSIONS, BagWriter

__all__ = ['DEFAULT_TOPICS', 'RECORDER_PARAMETERS', 'Recorder', 'main']

DEFAULT_TOPICS = ' '.join((CLOCK_TOPIC, CMD_VEL_TOPIC, *STATE_TOPICS, WHEEL_TORQUE_CMD_TOPIC, CONTROLLER_STATE_TOPIC,
                           DISTURBANCE_TOPIC))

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
        self._wanted = resolve_topics(self, self.params['topics'])
        self._definitions = DefinitionSource()
        self._follower = TopicFollower(self, self._chosen, self.params['queue_depth'], self._record)
        self._finished = False
        self._stop_polling = threading.Event()
        output = self.params['output'] or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        writer = BagWriter(Path(output).absolute(), chunk_size=self.params['chunk_size'],
                           max_chunk_duration=self.params['max_chunk_duration'],
                           compression=self.params['compression'], metadata={PLATFORM_RECORD: describe_platform()})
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
        self._poller = threading.Thread(target=self._follower.poll, args=(self._stop_polling,),
                                        name='recorder_poller', daemon=True)
        self._poller.start()

    def discover(self) -> None:
        """Subscribe to the chosen topics of the graph (publishers or subscribers); stop if writing failed."""
        if self._background.error is not None:
            raise BagError(self._background.error)
        self._follower.discover()

    def _chosen(self, name: str) -> bool:
        if self.params['all_topics']:
            return not any(part.startswith('_') for part in name.split('/'))
        return name in self._wanted

    def _record(self, tap: TopicTap, data: bytes, info: dict) -> None:
        """Queue one message for writing; its channel is registered at its first (poller thread)."""
        if tap.sink is None:
            tap.sink = self._register(tap.name, tap.type_name)
        self._background.put(tap.sink, self._log_time(info), data, info['source_timestamp'])

    def _register(self, name: str, type_name: str) -> int:
        """The topic's channel, at its first message (poller thread)."""
        publishers = self.get_publishers_info_by_topic(name)
        endpoints = publishers or self.get_subscriptions_info_by_topic(name)
        offers = [from_rclpy(info.qos_profile) for info in publishers]
        type_hash = str(endpoints[0].topic_type_hash) if endpoints else ''
        return self._background.add_topic(name, type_name, self._definitions.definition(type_name), offers, type_hash)

    def _clock_time(self, info: dict) -> int:
        return self.get_clock().now().nanoseconds

    def on_shutdown(self) -> None:
        """Record what the subscriptions still hold, then finish the bag."""
        self._stop_poller()
        self._follower.drain()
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


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag recorder``."""
    return run_node(Recorder, args)
