"""``ros2 run omnibase_bag replay BAG``: republish a bag's topics, like ``ros2 bag play``.

Messages go out as recorded (the CDR bytes, no decoding) at their recorded log times, scaled by
``rate``, from ``start_offset`` seconds into the bag, once or in a ``loop``; ``topics`` selects,
ROS remapping (``--ros-args -r /odom:=/odom_replayed``) renames, ``clock`` publishes /clock with
the bag time.  The replay ends with the bag (after every reliable subscriber acknowledged).

With ``lockstep`` the replay follows the LOCKSTEP protocol instead of the log times: on each
/clock at time t it publishes, for every chosen topic, the recorded message valid at t (the latest
header stamp <= t) stamped t, and it ends after the last recorded stamp.  Driving a simulator and
controller in lockstep with the recorded ``cmd_vel`` reproduces the recorded run bit for bit.
"""
from __future__ import annotations

import re
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from omnibase_ros.contract import CLOCK_TOPIC
from omnibase_ros.conversions import time_from_ns, time_to_ns
from omnibase_ros.entry_point import run_node, shutdown_trigger
from omnibase_ros.parameters import ParameterSpec, declare_parameters
from omnibase_ros.qos import STREAM_DEPTH, use_fast_heartbeats

from .errors import BagError
from .message_types import decode, message_class
from .offered_qos import parse_profiles
from .reader import BagReader
from .rclpy_qos import publisher_qos

__all__ = ['REPLAY_PARAMETERS', 'Replay', 'due_time', 'main']

_ACK_TIMEOUT = Duration(seconds=5.0)
_POLL = 0.05  # s between looks for subscribers


def _required(value: str) -> str | None:
    return None if value else 'is required: the bag directory or .mcap file to play'


REPLAY_PARAMETERS = (
    ParameterSpec('bag', str, '', 'bag directory or .mcap file to play (required; also the first '
                  'command-line argument)', read_only=True, check=_required),
    ParameterSpec('topics', str, '', 'recorded topics to play, separated by spaces or commas; empty: all',
                  read_only=True),
    ParameterSpec('rate', float, 1.0, 'playback speed factor', minimum=0.0, exclusive_minimum=True,
                  maximum=1000.0, read_only=True),
    ParameterSpec('start_offset', float, 0.0, 'seconds of the bag skipped at the start', minimum=0.0,
                  maximum=1e9, read_only=True),
    ParameterSpec('loop', bool, False, 'play again from start_offset when the bag ends', read_only=True),
    ParameterSpec('clock', float, 0.0, 'publish /clock with the bag time at this rate (Hz) instead of '
                  'the recorded /clock; 0: off', minimum=0.0, maximum=10_000.0, read_only=True),
    ParameterSpec('wait_for_subscribers', bool, False, 'start once every played topic has a subscriber',
                  read_only=True),
    ParameterSpec('lockstep', bool, False, 'on /clock at t publish the recorded message valid at t stamped t '
                  '(stamped topics only) instead of following the log times', read_only=True),
)


def due_time(log_time: int, origin_log_time: int, origin_wall: float, rate: float) -> float:
    """Wall time (s) at which a message logged at ``log_time`` (ns) is due."""
    return origin_wall + (log_time - origin_log_time) * 1e-9 / rate


class Replay(Node):
    """Plays one bag: on a thread following the log times, or answering /clock in lockstep."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('replay', **kwargs)
        self.params = declare_parameters(self, REPLAY_PARAMETERS)
        self.exit_code = 0
        self._bag = BagReader(self.params['bag'])
        if not self._bag.message_count:
            raise BagError(f'{self._bag.path}: the bag holds no messages')
        chosen = [name for name in re.split(r'[\s,]+', self.params['topics']) if name]
        if missing := [name for name in chosen if name not in self._bag.topics]:
            raise BagError(f"{self._bag.path}: no topic {', '.join(missing)} in the bag "
                           f"(it has {', '.join(sorted(self._bag.topics))})")
        names = chosen or sorted(self._bag.topics)
        length = (self._bag.end_time - self._bag.start_time) * 1e-9
        if self.params['start_offset'] > length:
            raise BagError(f"{self._bag.path}: start_offset {self.params['start_offset']} s is past the end "
                           f'of the bag ({length:.3f} s long)')
        if self.params['clock'] > 0 or self.params['lockstep']:
            names = [name for name in names if name != CLOCK_TOPIC]
        self._outputs = {name: self._publisher(name) for name in names}
        self._stop = threading.Event()
        self._shut_down = shutdown_trigger(self)
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        if self.params['lockstep']:
            self._lockstep = _LockstepSchedule(self._bag, names)
            self.create_subscription(Clock, CLOCK_TOPIC, self.on_clock, 10)
            self._announcer = self.create_timer(_POLL, self._announce, clock=steady)
            self._thread = None
        else:
            self._clock_output = (self.create_publisher(Clock, CLOCK_TOPIC, 10) if self.params['clock'] > 0 else None)
            self._thread = threading.Thread(target=self._play, name='replay', daemon=True)
            self._thread.start()
        self.get_logger().info(f"playing {self._bag.path}: {', '.join(names)}"
                               + (' in lockstep with /clock' if self.params['lockstep'] else ''))

    def _publisher(self, name: str) -> Publisher:
        topic = self._bag.topics[name]
        try:
            offers = parse_profiles(topic.offered_qos_profiles)
            message_type = message_class(topic.type)
        except (ValueError, LookupError) as error:
            raise BagError(f'{self._bag.path}: cannot play {name}: {error}') from None
        return self.create_publisher(message_type, name, publisher_qos(offers, STREAM_DEPTH))

    def _announce(self) -> None:
        """Lockstep: the first recorded messages, once every output has a subscriber, before any /clock.

        A simulator may publish its first /clock before this node receives it; the controller then
        still finds the command of that first instant (the scenario player does the same).
        """
        if self._lockstep.started:
            self._announcer.cancel()
        elif self._all_subscribed():
            self._announcer.cancel()
            for name, message in self._lockstep.first():
                self._outputs[name].publish(message)

    def on_clock(self, clock: Clock) -> None:
        """Lockstep: publish the messages valid at the clock's time, stamped with it."""
        now = time_to_ns(clock.clock)
        for name, message in self._lockstep.valid_at(now):
            message.header.stamp = time_from_ns(now)
            self._outputs[name].publish(message)
        if now >= self._lockstep.end_stamp:
            self.get_logger().info(f'played the bag up to its last stamp, {now * 1e-9:.3f} s')
            self._finish()

    def _play(self) -> None:
        try:
            if self.params['wait_for_subscribers'] and not self._wait_for_subscribers():
                return
            while self._play_once() and self.params['loop']:
                pass
        except BagError as error:
            self.get_logger().error(str(error))
            self.exit_code = 1
        if not self._stop.is_set():
            self._finish()

    def _all_subscribed(self) -> bool:
        return all(publisher.get_subscription_count() for publisher in self._outputs.values())

    def _wait_for_subscribers(self) -> bool:
        while not self._all_subscribed():
            if self._stop.wait(_POLL):
                return False
        return True

    def _play_once(self) -> bool:
        """Play from the start offset to the end; False if stopped on the way or nothing was played.

        /clock ticks carry the bag time, never beyond the next message still to be published.
        """
        origin_log = self._bag.start_time + int(self.params['start_offset'] * 1e9)
        origin_wall = time.monotonic()
        rate = self.params['rate']
        period = 1.0 / self.params['clock'] if self._clock_output else None
        next_tick = origin_wall
        played = False
        for message in self._bag.messages(self._outputs, start_time=origin_log):
            due = due_time(message.log_time, origin_log, origin_wall, rate)
            while True:
                now = time.monotonic()
                if period and now >= next_tick:
                    bag_time = min(origin_log + int((now - origin_wall) * rate * 1e9), message.log_time)
                    self._clock_output.publish(Clock(clock=time_from_ns(bag_time)))
                    next_tick = next_tick + period if next_tick + period > now else now + period
                if now >= due:
                    break
                if self._stop.wait(min(due, next_tick) - now if period else due - now):
                    return False
            self._outputs[message.topic].publish(message.data)
            played = True
        return played

    def _finish(self) -> None:
        for publisher in self._outputs.values():
            publisher.wait_for_all_acked(_ACK_TIMEOUT)
        self._shut_down()

    def on_shutdown(self) -> None:
        """Stop the playback thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def destroy_node(self) -> None:
        self.on_shutdown()
        super().destroy_node()


class _LockstepSchedule:
    """The recorded messages of stamped topics, by header stamp, for the LOCKSTEP protocol."""

    def __init__(self, bag: BagReader, names: Sequence[str]) -> None:
        self._queues: dict[str, list[tuple[int, Any]]] = {name: [] for name in names}
        for message in bag.messages(names):
            decoded = decode(message)
            if not hasattr(decoded, 'header'):
                raise BagError(f'{bag.path}: lockstep replay needs stamped messages; {message.topic} '
                               f'is {message.type}')
            self._queues[message.topic].append((time_to_ns(decoded.header.stamp), decoded))
        for queue in self._queues.values():
            queue.sort(key=lambda item: item[0])
        self._next = {name: 0 for name in names}
        self._valid: dict[str, Any] = {}
        self.started = False
        """Whether a /clock came."""
        stamps = [queue[-1][0] for queue in self._queues.values() if queue]
        self.end_stamp = max(stamps) if stamps else 0

    def first(self) -> list[tuple[str, Any]]:
        """The first recorded message of each topic (as recorded)."""
        return [(name, queue[0][1]) for name, queue in self._queues.items() if queue]

    def valid_at(self, stamp: int) -> list[tuple[str, Any]]:
        """For each topic with a message stamped <= ``stamp``, the latest of them."""
        self.started = True
        for name, queue in self._queues.items():
            index = self._next[name]
            while index < len(queue) and queue[index][0] <= stamp:
                self._valid[name] = queue[index][1]
                index += 1
            self._next[name] = index
        return list(self._valid.items())


def main(args: list[str] | None = None) -> int:
    """Entry point: ``replay [BAG] [--ros-args -p rate:=2.0 ...]``."""
    argv = sys.argv if args is None else args
    positional = remove_ros_args(argv)[1:]
    overrides = [Parameter('bag', value=positional[0])] if positional else []
    use_fast_heartbeats()  # the end of the bag is acknowledged in 0.1 s, not 3 s
    return run_node(lambda: Replay(parameter_overrides=overrides), argv)
