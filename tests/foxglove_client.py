"""A minimal client of the Foxglove WebSocket protocol, for the live view's tests and benchmark.

It offers the subprotocols the Foxglove app offers, keeps the channels the server advertises,
subscribes by topic, and decodes CDR with a decoder built from the advertised ``ros2msg`` schema
(mcap_ros2's, independent of rclpy).
"""
from __future__ import annotations

import json
import re
import struct
import time
from collections.abc import Callable

import rclpy
from mcap_ros2._dynamic import generate_dynamic
from omnibase_ros.processes import NodeProcess
from websockets.sync import client as websockets_client

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']  # what the Foxglove app offers
MESSAGE_DATA = 0x01  # server binary opcode: uint32 subscription id, uint64 log time, payload


def live_view_port(process: NodeProcess, timeout: float = 20.0) -> int:
    """The port a live_view process logged that it listens on (polled from its output)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        match = re.search(r'live view on ws://[0-9.]+:(\d+)', process.output())
        if match:
            return int(match.group(1))
        assert process.running(), process.output()
        time.sleep(0.05)
    raise AssertionError(f'live_view logged no address:\n{process.output()}')


class FoxgloveClient:
    """A minimal client of the Foxglove WebSocket protocol."""

    def __init__(self, port: int) -> None:
        # max_queue None: with a bounded queue the reading thread stops at unread data, so close()
        # never saw the server's close frame behind the stream and waited out close_timeout (10 s)
        self.ws = websockets_client.connect(f'ws://127.0.0.1:{port}', subprotocols=SUBPROTOCOLS, proxy=None,
                                            open_timeout=10, max_queue=None)
        self.channels: dict[str, dict] = {}
        self.received: dict[int, list[tuple[int, bytes]]] = {}
        self.texts: list[dict] = []

    def pump(self, until: Callable[[], bool], timeout: float = 20.0, node=None) -> bool:
        """Read messages until ``until()`` holds or ``timeout`` s pass, spinning ``node`` meanwhile."""
        deadline = time.monotonic() + timeout
        while not until():
            if node is not None:
                rclpy.spin_once(node, timeout_sec=0.0)
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            try:
                message = self.ws.recv(timeout=min(left, 0.5))
            except TimeoutError:
                continue
            if isinstance(message, str):
                op = json.loads(message)
                self.texts.append(op)
                if op['op'] == 'advertise':
                    self.channels.update({channel['topic']: channel for channel in op['channels']})
                elif op['op'] == 'unadvertise':
                    gone = set(op['channelIds'])
                    self.channels = {t: c for t, c in self.channels.items() if c['id'] not in gone}
            else:
                opcode, subscription, log_time = struct.unpack_from('<BIQ', message)
                assert opcode == MESSAGE_DATA
                self.received.setdefault(subscription, []).append((log_time, message[13:]))
        return True

    def subscribe(self, topics: list[str]) -> dict[str, int]:
        """Subscribe to ``topics``; their subscription ids."""
        ids = {topic: k + 1 for k, topic in enumerate(topics)}
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': ids[topic], 'channelId': self.channels[topic]['id']} for topic in topics]}))
        return ids

    def count(self, subscription: int) -> int:
        """How many messages of ``subscription`` came so far."""
        return len(self.received.get(subscription, []))

    def decoder(self, topic: str) -> Callable[[bytes], object]:
        """Decoder of the topic's CDR, built from its advertised ros2msg schema."""
        channel = self.channels[topic]
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg'), channel
        return generate_dynamic(channel['schemaName'], channel['schema'])[channel['schemaName']]

    def close(self) -> None:
        self.ws.close()
