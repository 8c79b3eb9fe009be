"""``ros2 run omnibase_bag live_view``: watch the base live in Foxglove, over its WebSocket protocol.

A Foxglove WebSocket server (the official SDK, ``foxglove-sdk``; subprotocol ``foxglove.sdk.v1``)
on ``address``:``port`` advertises the chosen topics as they appear in the graph, followed as the
recorder follows them (:mod:`omnibase_bag.topic_follower`), each as a channel of raw CDR with the
``ros2msg`` schema the recorder writes (:mod:`omnibase_bag.definitions`), and forwards the bytes
as received to the clients that subscribe.  Where nothing publishes ``/tf`` (no tf2_msgs in the
PyPI wheels) it sends the frames itself, derived from odom, joint_states and robot_description
(:mod:`omnibase_bag.live_frames`).

The live view only reads: its subscriptions are the recorder's (reliable, deep history, taken by
a poller thread), so a slow or vanished client costs the watched nodes nothing; the SDK drops the
oldest messages of a client that falls more than its backlog behind.  A port in use or an address
that is not this machine's ends the node with one line (exit code 2); a client that disconnects
or sends garbage is the SDK's to ignore.
"""
from __future__ import annotations

import threading
from typing import Any

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message

from omnibase_ros.contract import (CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, JOINT_STATES_TOPIC, ODOM_TOPIC,
                                   ROBOT_DESCRIPTION_TOPIC, STATE_TOPICS, TF_TOPIC, WHEEL_TORQUE_CMD_TOPIC)
from omnibase_ros.entry_point import run_node
from omnibase_ros.parameters import ParameterSpec, ParameterValueError, declare_parameters

from .definitions import DefinitionSource
from .live_frames import TF_MESSAGE, TF_MESSAGE_TEXT, DerivedFrames
from .message_types import message_class
from .topic_follower import TopicFollower, TopicTap, resolve_topics

__all__ = ['LIVE_TOPICS', 'LIVE_VIEW_PARAMETERS', 'LiveView', 'main']

LIVE_TOPICS = ' '.join((TF_TOPIC, ROBOT_DESCRIPTION_TOPIC, *STATE_TOPICS, CONTROLLER_STATE_TOPIC, CMD_VEL_TOPIC,
                        WHEEL_TORQUE_CMD_TOPIC))
_THROTTLE_S = 5.0
_BATCH_PAUSE_S = 0.01  # s between takes while messages come: batches of a state period, unseen in a view

LIVE_VIEW_PARAMETERS = (
    ParameterSpec('address', str, '127.0.0.1', 'address the WebSocket server listens on (0.0.0.0: every '
                  'interface of this machine)', read_only=True),
    ParameterSpec('port', int, 8765, "TCP port of the WebSocket server (8765: the Foxglove app's default; "
                  '0: any free port, logged)', minimum=0, maximum=65535, read_only=True),
    ParameterSpec('topics', str, LIVE_TOPICS, 'topics to show, separated by spaces or commas; relative names '
                  'resolve in the node namespace', read_only=True),
    ParameterSpec('discovery_period', float, 0.5, 'wall time (s) between looks for new topics',
                  minimum=0.01, maximum=60.0, read_only=True),
    ParameterSpec('queue_depth', int, 1000, 'history depth of each subscription (messages)',
                  minimum=1, maximum=1_000_000, read_only=True),
)


class _LatchedReplay(ServerListener):
    """Sends a client that subscribes to a latched topic (transient local) its last message, as
    ROS does for a late subscriber (robot_description is published once)."""

    def __init__(self) -> None:
        self.last: dict[int, tuple[foxglove.Channel, bytes, int]] = {}  # by channel id

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        entry = self.last.get(channel.id)
        if entry is not None:
            target, data, log_time = entry
            target.log(data, log_time=log_time, sink_id=client.id)


class LiveView(Node):
    """A Foxglove WebSocket server showing the chosen topics of the graph."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('live_view', **kwargs)
        self.params = declare_parameters(self, LIVE_VIEW_PARAMETERS)
        self._wanted = resolve_topics(self, self.params['topics'])
        self._odom, self._joint_states, self._description = (
            self.resolve_topic_name(name) for name in (ODOM_TOPIC, JOINT_STATES_TOPIC, ROBOT_DESCRIPTION_TOPIC))
        self._sources = {self._odom: 'nav_msgs/msg/Odometry', self._joint_states: 'sensor_msgs/msg/JointState',
                         self._description: 'std_msgs/msg/String'}  # of the derived /tf
        self._definitions = DefinitionSource(fallback_texts={TF_MESSAGE: TF_MESSAGE_TEXT})
        self._foxglove = foxglove.Context()
        self._latched = _LatchedReplay()
        try:
            self._server = foxglove.start_server(name=self.get_fully_qualified_name(), host=self.params['address'],
                                                 port=self.params['port'], context=self._foxglove,
                                                 server_listener=self._latched)
        except RuntimeError as error:
            raise ParameterValueError(f"live view cannot listen on {self.params['address']}:"
                                      f"{self.params['port']}: {str(error).removeprefix('FoxgloveError: ')}") from None
        self._frames = DerivedFrames()
        self._derived_tf: foxglove.Channel | None = None  # while nothing publishes /tf
        self._follower = TopicFollower(self, self._chosen, self.params['queue_depth'], self._forward,
                                       on_subscribed=self._advertise)
        self.forwarded = 0
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params['discovery_period'], self.discover, clock=wall)
        self.discover()
        self._stop_polling = threading.Event()
        self._poller = threading.Thread(target=self._follower.poll, args=(self._stop_polling, _BATCH_PAUSE_S),
                                        name='live_view_poller', daemon=True)
        self._poller.start()
        self.get_logger().info(f"live view on ws://{self.params['address']}:{self._server.port} "
                               f"(Foxglove: Open connection > Foxglove WebSocket): {' '.join(sorted(self._wanted))}")

    def discover(self) -> None:
        """Follow new topics; send derived /tf frames while nothing publishes /tf."""
        published = bool(self.count_publishers(TF_TOPIC)) and TF_TOPIC in self._wanted
        if published and self._derived_tf is not None:
            self._derived_tf.close()
            self._derived_tf = None
            self.get_logger().info(f'{TF_TOPIC} has publishers: forwarding theirs')
        elif not published and self._derived_tf is None and TF_TOPIC not in self._follower.taps \
                and TF_TOPIC in self._wanted:
            self._derived_tf = self._channel(TF_TOPIC, TF_MESSAGE)
            self.get_logger().info(f'nothing publishes {TF_TOPIC}: sending frames derived from '
                                   f'{self._odom}, {self._joint_states} and {self._description}')
        self._follower.discover()

    def _chosen(self, name: str) -> bool:
        return name in self._wanted and (name != TF_TOPIC or self._derived_tf is None)

    def _channel(self, topic: str, type_name: str) -> foxglove.Channel:
        definition = self._definitions.definition(type_name)
        schema = foxglove.Schema(name=type_name, encoding=definition.encoding, data=definition.text.encode())
        return foxglove.Channel(topic, message_encoding='cdr', schema=schema, context=self._foxglove)

    def _advertise(self, tap: TopicTap) -> None:
        tap.sink = self._channel(tap.name, tap.type_name)

    def _forward(self, tap: TopicTap, data: bytes, info: dict) -> None:
        """Send one message to the clients that subscribed to it (poller thread)."""
        log_time = info['received_timestamp']
        channel = tap.sink
        if tap.subscription.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            self._latched.last[channel.id()] = (channel, data, log_time)
        if channel.has_sinks():
            channel.log(data, log_time=log_time)
            self.forwarded += 1
        derived = self._derived_tf
        if self._sources.get(tap.name) == tap.type_name and (
                tap.name == self._description or (derived is not None and derived.has_sinks())):
            frames = self._derive(tap, data)
            if frames is not None and derived is not None:
                derived.log(frames, log_time=log_time)
                self.forwarded += 1

    def _derive(self, tap: TopicTap, data: bytes) -> bytes | None:
        try:
            if tap.name == self._description:
                self._frames.set_description(deserialize_message(data, message_class(tap.type_name)).data)
                return None
            if tap.name == self._odom:
                return self._frames.odometry(data)
            return self._frames.joint_state(data)
        except (ValueError, RuntimeError, AttributeError, LookupError) as error:
            self.get_logger().warning(f"'{tap.name}' gives no frames: {error}", throttle_duration_sec=_THROTTLE_S)
            return None

    def on_shutdown(self) -> None:
        """Stop polling and close the server (called by run_node before the node is destroyed)."""
        self._stop()

    def destroy_node(self) -> None:
        self._stop()
        super().destroy_node()

    def _stop(self) -> None:
        if self._stop_polling.is_set():
            return
        self._stop_polling.set()
        self._poller.join()
        self._server.stop()
        self.get_logger().info(f'live view stopped after forwarding {self.forwarded} messages')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag live_view``."""
    return run_node(LiveView, args)
