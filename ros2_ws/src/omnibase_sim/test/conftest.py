"""Fixtures for the simulator node tests: a simulator process and a client that talks to it."""
from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from ros_harness import Collector, NodeProcess, call_until_answered, spin_until

_names = itertools.count()


class SimClient:
    """The test node's side of one simulator: its topics, services and parameters."""

    def __init__(self, node: Any, namespace: str) -> None:
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from omnibase_msgs.msg import EnergyState, RollingForces, WheelTorqueCommand
        from omnibase_msgs.srv import ResetState, StepSimulation
        from rclpy.parameter_client import AsyncParameterClient
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger

        self.node = node
        self.namespace = namespace
        keep_all = QoSProfile(depth=10_000)  # reliable; the test reads every message
        self.odom, self.joints, self.energy, self.clock = Collector(), Collector(), Collector(), Collector()
        self.rolling = Collector()
        self._subscriptions = [
            node.create_subscription(Odometry, f'/{namespace}/odom', self.odom, keep_all),
            node.create_subscription(JointState, f'/{namespace}/joint_states', self.joints, keep_all),
            node.create_subscription(EnergyState, f'/{namespace}/energy', self.energy, keep_all),
            node.create_subscription(RollingForces, f'/{namespace}/rolling_forces', self.rolling, keep_all),
            node.create_subscription(Clock, '/clock', self.clock, keep_all),
        ]
        self.torque_pub = node.create_publisher(WheelTorqueCommand, f'/{namespace}/wheel_torque_cmd', 10)
        self.disturbance_pub = node.create_publisher(WrenchStamped, f'/{namespace}/disturbance', 10)
        self._services = {
            'reset': node.create_client(ResetState, f'/{namespace}/reset'),
            'pause': node.create_client(Trigger, f'/{namespace}/pause'),
            'resume': node.create_client(Trigger, f'/{namespace}/resume'),
            'step': node.create_client(StepSimulation, f'/{namespace}/step'),
        }
        self._types = {'reset': ResetState, 'pause': Trigger, 'resume': Trigger, 'step': StepSimulation}
        self.parameters = AsyncParameterClient(node, f'/{namespace}/simulator')
        self._torque_type = WheelTorqueCommand

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 30.0) -> bool:
        return spin_until(self.node, predicate, timeout)

    def wait_for_services(self, timeout: float = 30.0) -> None:
        """Until the simulator's services are ready and its publishers matched to our subscriptions.

        A stepped simulator publishes only when stepped, and a publisher that has not yet matched a
        subscription never sends it what it published before.  A ready client and a publisher count
        show only our side's matches.  The simulator's side: an answer to a parameter call reached
        our response reader, so the simulator had matched it, and with it every subscription this
        node announced before it (endpoint announcements arrive in order).
        """
        assert self.spin_until(lambda: all(c.service_is_ready() for c in self._services.values()), timeout), \
            'simulator services did not appear'
        assert self.spin_until(lambda: all(s.get_publisher_count() for s in self._subscriptions), timeout), \
            'the simulator does not publish all its state topics'
        assert self.parameters.wait_for_services(timeout_sec=timeout), 'no simulator parameter services'
        assert call_until_answered(self.node, self.parameters.list_parameters) is not None, \
            'the simulator did not answer a parameter call'

    def wait_for_command_link(self, timeout: float = 30.0) -> None:
        """Until our torque publisher is matched by the simulator's subscription."""
        assert self.spin_until(lambda: self.torque_pub.get_subscription_count() > 0, timeout)

    def call(self, name: str, timeout: float = 30.0, **fields: Any) -> Any:
        """Call service ``name`` with request ``fields``; return the response.

        The request is sent again when its answer is lost, except a step, which must not run twice.
        """
        request = self._types[name].Request(**fields)
        attempts = 1 if name == 'step' else 4
        response = call_until_answered(self.node, lambda: self._services[name].call_async(request),
                                       timeout / attempts, attempts)
        assert response is not None, f'{name} did not answer'
        return response

    def message_at(self, collector: Collector, time_ns: int, timeout: float = 30.0) -> Any:
        """The message in ``collector`` stamped ``time_ns``, waiting for it."""
        def find() -> Any:
            return next((m for m in collector.messages if _stamp_ns(m) == time_ns), None)
        assert self.spin_until(lambda: find() is not None, timeout), f'no message stamped {time_ns} ns'
        return find()

    def step(self, steps: int) -> Any:
        response = self.call('step', steps=steps)
        assert response.success, response.message
        return response

    def publish_torque(self, torque: list[float], stamp: Any = None) -> None:
        msg = self._torque_type()
        msg.torque = torque
        if stamp is not None:
            msg.header.stamp = stamp
        self.torque_pub.publish(msg)

    def set_parameters(self, **values: Any) -> list[Any]:
        from rclpy.parameter import Parameter
        assert self.parameters.wait_for_services(timeout_sec=30.0)
        parameters = [Parameter(k, value=v) for k, v in values.items()]
        response = call_until_answered(self.node, lambda: self.parameters.set_parameters(parameters))
        assert response is not None, 'set_parameters did not answer'
        return response.results


def _stamp_ns(msg: Any) -> int:
    stamp = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.fixture
def simulator(test_node) -> Iterator[Callable[..., tuple[NodeProcess, SimClient]]]:
    """``simulator(args=(), **params)`` starts a simulator in a fresh namespace; returns (process, client)."""
    started: list[NodeProcess] = []

    def start(args: tuple[str, ...] = (), **params: Any) -> tuple[NodeProcess, SimClient]:
        namespace = f'sim{os.getpid()}_{next(_names)}'
        client = SimClient(test_node, namespace)
        process = NodeProcess('omnibase_sim', 'simulator', args=args, params=params, namespace='/' + namespace)
        started.append(process)
        return process, client

    yield start
    for process in started:
        process.stop()
