"""Time series of an omnibase run, read from a bag: the arrays the analysis plots and measures.

Topics are found by their contract name (last name component) and type, so a bag recorded
under a namespace is read the same way; ``namespace`` picks one robot when there are several.
Times are header stamps in seconds (log times for unstamped ``cmd_vel``).  A stamped ``cmd_vel``
whose frame is the fixed frame (``odom``, after any prefix) is a fixed-frame velocity qdot*; the
others are chassis-frame velocities eta*.  A controller sending its torques as Float64MultiArray
(unstamped) records no ``wheel_torque_cmd``: its ``controller_state`` torques stand in for them.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from omnibase_ros.contract import (CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC, FIXED_FRAME,
                                   GROUND_TRUTH_ODOM_TOPIC, JOINT_STATES_TOPIC, ODOM_TOPIC, ROLLING_FORCES_TOPIC,
                                   WHEEL_TORQUE_CMD_TOPIC)
from omnibase_ros.conversions import quaternion_to_yaw, time_to_ns

from .errors import BagError
from .message_types import decode
from .reader import BagReader, TopicSummary

__all__ = ['CONTRACT_TOPICS', 'OPTIONAL_TOPICS', 'RunSeries', 'Series', 'find_topics', 'read_series']

Array = NDArray[np.float64]

CONTRACT_TOPICS: Mapping[str, tuple[str, ...]] = {
    ODOM_TOPIC: ('nav_msgs/msg/Odometry',),
    CMD_VEL_TOPIC: ('geometry_msgs/msg/TwistStamped', 'geometry_msgs/msg/Twist'),
    WHEEL_TORQUE_CMD_TOPIC: ('omnibase_msgs/msg/WheelTorqueCommand',),
    JOINT_STATES_TOPIC: ('sensor_msgs/msg/JointState',),
    ENERGY_TOPIC: ('omnibase_msgs/msg/EnergyState',),
    CONTROLLER_STATE_TOPIC: ('omnibase_msgs/msg/ControllerState',),
    ROLLING_FORCES_TOPIC: ('omnibase_msgs/msg/RollingForces',),
}
"""Contract name -> accepted types, of the topics the analysis uses."""

OPTIONAL_TOPICS: Mapping[str, tuple[str, ...]] = {GROUND_TRUTH_ODOM_TOPIC: ('nav_msgs/msg/Odometry',)}
"""Topics read when the bag has them, never reported missing: the simulator's exact odometry beside
the controller's wheel odometry."""


@dataclass(frozen=True)
class Series:
    """Samples of one topic: stamps ``t`` and log times ``log_t`` (s, shape (n,)), named values (n, ...).

    ``stamp_ns`` holds the stamps as integer nanoseconds, for exact matching across topics.
    """

    topic: str
    t: Array
    log_t: Array
    stamp_ns: NDArray[np.int64]
    values: dict[str, Array] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Array:
        return self.values[name]

    def __len__(self) -> int:
        return len(self.t)

    def until(self, stamp_ns: int) -> Series:
        """The samples stamped at or before ``stamp_ns``."""
        keep = self.stamp_ns <= stamp_ns
        values = {name: value[keep] if np.ndim(value) else value for name, value in self.values.items()}
        return Series(self.topic, self.t[keep], self.log_t[keep], self.stamp_ns[keep], values)


@dataclass(frozen=True)
class RunSeries:
    """The series found in a bag (by contract name) and the contract topics it lacks."""

    series: dict[str, Series]
    missing: tuple[str, ...]

    def get(self, name: str) -> Series | None:
        return self.series.get(name)

    def until(self, stamp_ns: int) -> RunSeries:
        """The run up to ``stamp_ns``: each series' samples stamped at or before it (a series left
        without samples counts as missing)."""
        kept = {name: series.until(stamp_ns) for name, series in self.series.items()}
        series = {name: part for name, part in kept.items() if len(part)}
        return RunSeries(series, _missing(series))


def find_topics(topics: Mapping[str, TopicSummary], namespace: str | None = None) -> dict[str, str]:
    """Contract name -> bag topic, for the contract (and optional) topics present in the bag.

    A topic goes to the longest name it ends with (``/robot1/ground_truth/odom`` is the ground truth, not
    the odometry), in ``namespace`` when given.
    """
    known = {**CONTRACT_TOPICS, **OPTIONAL_TOPICS}
    candidates: dict[str, list[str]] = {}
    for topic in topics.values():
        names = [name for name, types in known.items() if topic.type in types
                 and ('/' + topic.name.lstrip('/')).endswith('/' + name)
                 and (namespace is None or topic.name == f"/{namespace.strip('/')}/{name}".replace('//', '/'))]
        if names:
            candidates.setdefault(max(names, key=len), []).append(topic.name)
    for name, matches in candidates.items():
        if len(matches) > 1:
            raise BagError(f"several '{name}' topics ({', '.join(sorted(matches))}); choose a namespace")
    return {name: matches[0] for name, matches in candidates.items()}


def read_series(bag: BagReader, namespace: str | None = None) -> RunSeries:
    """Decode the contract topics of ``bag`` into arrays."""
    topics = find_topics(bag.topics, namespace)
    samples: dict[str, list] = {name: [] for name in topics}
    by_topic = {topic: name for name, topic in topics.items()}
    for message in bag.messages(by_topic):
        samples[by_topic[message.topic]].append((message.log_time, decode(message)))
    series = {name: _EXTRACT[name](topics[name], rows) for name, rows in samples.items() if rows}
    state = series.get(CONTROLLER_STATE_TOPIC)
    if WHEEL_TORQUE_CMD_TOPIC not in series and state is not None:
        # A controller sending Float64MultiArray (torque_output) records no stamped torque command; its
        # controller_state carries the same torques, stamped.
        series[WHEEL_TORQUE_CMD_TOPIC] = Series(state.topic, state.t, state.log_t, state.stamp_ns,
                                                {'torque': state['torque']})
    return RunSeries(series, _missing(series))


def _missing(series: Mapping[str, Series]) -> tuple[str, ...]:
    return tuple(name for name in CONTRACT_TOPICS if name not in series)


def _series(topic: str, rows: list, values: dict[str, Array], stamped: bool = True) -> Series:
    log_ns = np.array([log_time for log_time, _ in rows], dtype=np.int64)
    stamp_ns = np.array([time_to_ns(msg.header.stamp) for _, msg in rows], dtype=np.int64) if stamped else log_ns
    return Series(topic, stamp_ns * 1e-9, log_ns * 1e-9, stamp_ns, values)


def _per_wheel(topic: str, rows: list, fields: tuple[str, ...]) -> dict[str, Array]:
    """The JointState ``fields`` as (n, 3) arrays; a field empty in every message is left out.

    BagError when a field holds other than one value per wheel (3) in some message.
    """
    arrays = {}
    for name in fields:
        values = [list(getattr(msg, name)) for _, msg in rows]
        if not any(values):
            continue
        if any(len(row) != 3 for row in values):
            raise BagError(f'{topic}: {name} does not hold one value per wheel (3) in every message')
        arrays[name] = np.array(values, dtype=float)
    return arrays


def _odom(topic: str, rows: list) -> Series:
    pose = [msg.pose.pose for _, msg in rows]
    twist = [msg.twist.twist for _, msg in rows]
    return _series(topic, rows, {
        'position': np.array([[p.position.x, p.position.y] for p in pose]),
        'yaw': np.array([quaternion_to_yaw(p.orientation) for p in pose]),
        'orientation': np.array([[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] for p in pose]),
        'twist': np.array([[v.linear.x, v.linear.y, v.angular.z] for v in twist]),
    })


def _cmd_vel(topic: str, rows: list) -> Series:
    stamped = hasattr(rows[0][1], 'header')
    twists = [msg.twist if stamped else msg for _, msg in rows]
    fixed = [stamped and msg.header.frame_id.endswith(FIXED_FRAME) for _, msg in rows]
    return _series(topic, rows, {'twist': np.array([[v.linear.x, v.linear.y, v.angular.z] for v in twists]),
                                 'fixed_frame': np.array(fixed), 'stamped': np.array(stamped)}, stamped)


def _torque(topic: str, rows: list) -> Series:
    return _series(topic, rows, {'torque': np.array([list(msg.torque) for _, msg in rows])})


def _joint_states(topic: str, rows: list) -> Series:
    return _series(topic, rows, _per_wheel(topic, rows, ('position', 'velocity', 'effort')))


def _energy(topic: str, rows: list) -> Series:
    fields = ('hamiltonian', 'supplied_power', 'dissipated_power', 'supplied_energy', 'dissipated_energy',
              'balance_residual')
    return _series(topic, rows, {name: np.array([getattr(msg, name) for _, msg in rows]) for name in fields})


def _controller_state(topic: str, rows: list) -> Series:
    return _series(topic, rows, {
        'lyapunov': np.array([msg.lyapunov for _, msg in rows]),
        'reference': np.array([list(msg.reference) for _, msg in rows]),
        'torque': np.array([list(msg.torque) for _, msg in rows]),
        'command': np.array([[msg.command.linear.x, msg.command.linear.y, msg.command.angular.z]
                             for _, msg in rows]),
    })


def _rolling_forces(topic: str, rows: list) -> Series:
    return _series(topic, rows, {
        'multiplier': np.array([list(msg.multiplier) for _, msg in rows]),
        'traction_force': np.array([list(msg.traction_force) for _, msg in rows]),
    })


_EXTRACT = {
    ODOM_TOPIC: _odom,
    GROUND_TRUTH_ODOM_TOPIC: _odom,
    CMD_VEL_TOPIC: _cmd_vel,
    WHEEL_TORQUE_CMD_TOPIC: _torque,
    JOINT_STATES_TOPIC: _joint_states,
    ENERGY_TOPIC: _energy,
    CONTROLLER_STATE_TOPIC: _controller_state,
    ROLLING_FORCES_TOPIC: _rolling_forces,
}
