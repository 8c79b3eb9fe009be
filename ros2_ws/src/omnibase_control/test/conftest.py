"""Fixtures of the omnibase_control tests: the model's integrator as the plant, offline or over ROS."""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pytest

from omnibase_model import BaseParameters, MidpointIntegrator, chassis_to_wheel_rates, heading, world_to_chassis

PHYSICS_RATE = 1000
"""Hz: the plant steps five times per 200 Hz control period, the torque held (as the simulator does)."""


def plant_state(params: BaseParameters, pose=(0.0, 0.0, 0.0), eta=(0.0, 0.0, 0.0)) -> list[float]:
    """Integrator state [q, p, theta_r] at ``pose`` moving with the chassis twist ``eta``."""
    phi = pose[2]
    qdot = np.array([math.cos(phi) * eta[0] - math.sin(phi) * eta[1],
                     math.sin(phi) * eta[0] + math.cos(phi) * eta[1], eta[2]])  # R^T eta, written out (1)
    return [*pose, *(np.array(params.mass_matrix_diagonal) * qdot), 0.0, 0.0, 0.0]


def plant_twist(params: BaseParameters, state) -> np.ndarray:
    """Chassis twist eta of an integrator state."""
    qdot = np.array(state[3:6]) / np.array(params.mass_matrix_diagonal)
    return world_to_chassis(state[2], qdot)


def plant_wheel_rates(params: BaseParameters, state) -> np.ndarray:
    """Omega_r = E eta of an integrator state (1)."""
    return chassis_to_wheel_rates(params, plant_twist(params, state))


class Sample(NamedTuple):
    t: float
    state: list[float]
    step: object  # ControlStep


class OfflineLoop:
    """A WheelController driving the model's MidpointIntegrator, torque held over each period."""

    def __init__(self, controller, params: BaseParameters, state, control_rate: int = 200) -> None:
        self.controller, self.params, self.state = controller, params, list(state)
        self.dt = 1.0 / control_rate
        self.substeps = PHYSICS_RATE // control_rate
        self.integrator = MidpointIntegrator(params, 1.0 / PHYSICS_RATE)
        self.k = 0

    @property
    def now_ns(self) -> int:
        return round(self.k * self.dt * 1e9)

    def run(self, duration: float, command: Callable[[int], object] | None = None) -> list[Sample]:
        """Advance ``duration`` s; ``command(now_ns)`` may return a VelocityCommand to submit first."""
        samples = []
        for _ in range(round(duration / self.dt)):
            now = self.now_ns
            if command is not None and (cmd := command(now)) is not None:
                self.controller.submit(cmd, now)
            step = self.controller.step(plant_wheel_rates(self.params, self.state), now, heading(self.state[2]),
                                        self.dt)
            samples.append(Sample(now * 1e-9, list(self.state), step))
            u = [0.0, 0.0, 0.0, *step.pid.torque]
            for _ in range(self.substeps):
                self.integrator.step(self.state, u)
            self.k += 1
        return samples


@pytest.fixture
def params() -> BaseParameters:
    return BaseParameters()


@pytest.fixture
def default_settings():
    """Keyword arguments of WheelController from the node's parameter defaults."""
    from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS, command_limits, pid_gains
    values = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
    return dict(gains=pid_gains(values), limits=command_limits(values), torque_limit=values['max_wheel_torque'],
                anti_windup=values['anti_windup'], derivative_time_constant=values['derivative_time_constant'],
                command_timeout=values['cmd_vel_timeout'], reject_linear_velocity=values['reject_linear_velocity'],
                reject_angular_velocity=values['reject_angular_velocity'])


@pytest.fixture
def offline():
    """The OfflineLoop class, and the state helpers, for the tests."""
    return OfflineLoop


@pytest.fixture
def plant():
    """Helpers on integrator states: (plant_state, plant_twist, plant_wheel_rates)."""
    return plant_state, plant_twist, plant_wheel_rates



# ---------------------------------------------------------------------------------------- over ROS

class LockstepPlant:
    """The simulator's side of the LOCKSTEP protocol, played in the test process by the model.

    Each :meth:`advance` period publishes ``/clock``, ``odom`` and ``joint_states`` stamped t,
    waits for the WheelTorqueCommand stamped t and holds it over ``PHYSICS_RATE / rate`` steps of
    the MidpointIntegrator. ``on_clock(t_ns)`` runs right after /clock, where a command source
    publishes.
    """

    def __init__(self, node, params: BaseParameters, state=None, rate: int = 200) -> None:
        from geometry_msgs.msg import Twist  # noqa: F401  (import check: ROS present)
        from nav_msgs.msg import Odometry
        from omnibase_msgs.msg import ControllerState, WheelTorqueCommand
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        self.node, self.params = node, params
        self.state = list(state) if state is not None else plant_state(params)
        self.period_ns = 1_000_000_000 // rate
        self.substeps = PHYSICS_RATE // rate
        self.integrator = MidpointIntegrator(params, 1.0 / PHYSICS_RATE)
        self.t_ns = 0
        self.torques: dict[int, list[float]] = {}
        self.controller_states: list = []
        self.history: list[tuple[int, list[float], list[float]]] = []  # (t, state, torque)
        self._clock_pub = node.create_publisher(Clock, '/clock', 10)
        self._odom_pub = node.create_publisher(Odometry, 'odom', 10)
        self._joint_pub = node.create_publisher(JointState, 'joint_states', 10)
        node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', self._on_torque, 100)
        node.create_subscription(ControllerState, 'controller_state', self.controller_states.append, 100)
        self._types = (Clock, Odometry, JointState)

    def _on_torque(self, msg) -> None:
        self.torques[msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec] = list(msg.torque)

    def wait_for_controller(self, timeout: float = 20.0) -> None:
        from ros_harness import spin_until
        ok = spin_until(self.node, lambda: self.node.count_subscribers('joint_states') > 0
                        and self.node.count_publishers('wheel_torque_cmd') > 0
                        and self.node.count_publishers('controller_state') > 0, timeout)
        assert ok, 'the controller did not appear on the graph'

    def publish_state(self, on_clock=None) -> None:
        from omnibase_ros.conversions import time_from_ns, yaw_to_quaternion
        Clock, Odometry, JointState = self._types
        stamp = time_from_ns(self.t_ns)
        self._clock_pub.publish(Clock(clock=stamp))
        if on_clock is not None:
            on_clock(self.t_ns)
        eta = plant_twist(self.params, self.state)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, 'odom', 'base_link'
        odom.pose.pose.position.x, odom.pose.pose.position.y = self.state[0], self.state[1]
        odom.pose.pose.orientation = yaw_to_quaternion(self.state[2])
        odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.angular.z = eta.tolist()
        self._odom_pub.publish(odom)
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']
        joints.position = list(self.state[6:9])
        joints.velocity = plant_wheel_rates(self.params, self.state).tolist()
        self._joint_pub.publish(joints)

    def advance(self, periods: int, on_clock=None, timeout: float = 10.0) -> None:
        """Run ``periods`` lockstep periods; the first one re-sends its state until it is answered (the
        controller may not have matched this node's writers yet), the others wait up to ``timeout`` s."""
        from ros_harness import spin_until
        for _ in range(periods):
            t = self.t_ns
            if self.history:
                self.publish_state(on_clock)
                answered = spin_until(self.node, lambda: t in self.torques, timeout)
            else:
                answered = False
                for _attempt in range(int(timeout / 0.5)):
                    self.publish_state(on_clock)
                    if spin_until(self.node, lambda: t in self.torques, 0.5):
                        answered = True
                        break
            assert answered, f'no torque command stamped {t * 1e-9:.3f} s within {timeout} s'
            torque = self.torques[t]
            self.history.append((t, list(self.state), torque))
            for _ in range(self.substeps):
                self.integrator.step(self.state, [0.0, 0.0, 0.0, *torque])
            self.t_ns += self.period_ns

    def twist(self) -> np.ndarray:
        return plant_twist(self.params, self.state)

    def last_controller_state(self):
        """The controller_state of the last answered period (it follows the torque)."""
        from ros_harness import spin_until
        t = self.history[-1][0]
        stamp_of = lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec  # noqa: E731
        assert spin_until(self.node, lambda: any(stamp_of(m) == t for m in self.controller_states[-5:]), 5.0)
        return next(m for m in reversed(self.controller_states) if stamp_of(m) == t)


def wait_for_output(process, text: str, timeout: float = 20.0) -> bool:
    """Poll a NodeProcess's output for ``text`` (no ROS spinning)."""
    import time
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in process.output():
            return True
        time.sleep(0.05)
    return text in process.output()


@pytest.fixture
def lockstep_plant(test_node, params):
    """A LockstepPlant factory on the test node (or on ``node``, for a namespaced controller)."""
    return lambda state=None, rate=200, node=None: LockstepPlant(node or test_node, params, state, rate)


@pytest.fixture
def output_waiter():
    return wait_for_output


@pytest.fixture
def controller():
    """Start the installed controller with parameters (in ``namespace``); every one started is stopped after the test."""
    from ros_harness import NodeProcess
    started = []

    def start(namespace: str | None = None, **params) -> NodeProcess:
        process = NodeProcess('omnibase_control', 'controller', params=params, namespace=namespace)
        started.append(process)
        return process

    yield start
    for process in started:
        process.stop()


@pytest.fixture
def set_parameters(test_node):
    """``set_parameters(*parameters)``: the controller's SetParametersResult list for one request."""
    from rcl_interfaces.srv import SetParameters
    from ros_harness import call_until_answered

    def call(*parameters):
        client = test_node.create_client(SetParameters, '/controller/set_parameters')
        assert client.wait_for_service(timeout_sec=20.0)
        request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in parameters])
        response = call_until_answered(test_node, lambda: client.call_async(request))
        assert response is not None, 'set_parameters did not answer'
        test_node.destroy_client(client)
        return response.results
    return call
