"""Random messages of every type the suite records, and a field-by-field comparison across decoders.

``random_message(cls, rng)`` fills every field of a generated ROS message class from its
``SLOT_TYPES`` (nested messages, arrays, sequences, strings, all number kinds);
``assert_same(expected, actual)`` walks the fields of the rclpy message ``expected`` and compares
them exactly with the same fields of ``actual``, which may come from any decoder (rclpy, rosbags,
mcap-ros2-support).
"""
from __future__ import annotations

import importlib
import math
import random
from typing import Any

import numpy as np

SUITE_TOPICS = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    'joint_states': 'sensor_msgs/msg/JointState',
    'odom': 'nav_msgs/msg/Odometry',
    'energy': 'omnibase_msgs/msg/EnergyState',
    'rolling_forces': 'omnibase_msgs/msg/RollingForces',
    'wheel_torque_cmd': 'omnibase_msgs/msg/WheelTorqueCommand',
    'controller_state': 'omnibase_msgs/msg/ControllerState',
    'cmd_vel': 'geometry_msgs/msg/TwistStamped',
    'cmd_vel_unstamped': 'geometry_msgs/msg/Twist',
    'disturbance': 'geometry_msgs/msg/WrenchStamped',
}
"""Topic (relative to the test namespace, /clock absolute) -> type: every message type of the suite."""

_INTEGER_BITS = {'int8': 8, 'int16': 16, 'int32': 32, 'int64': 64, 'uint8': 8, 'uint16': 16, 'uint32': 32,
                 'uint64': 64, 'octet': 8, 'char': 8}


def message_type(type_name: str) -> type:
    """The class of ``pkg/msg/Type``."""
    package, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def random_message(cls: type, rng: random.Random) -> Any:
    """An instance of ``cls`` with every field random."""
    msg = cls()
    for name, slot in zip(msg.get_fields_and_field_types(), cls.SLOT_TYPES):
        setattr(msg, name, _value(slot, rng))
    return msg


def _value(slot: Any, rng: random.Random) -> Any:
    from rosidl_parser.definition import AbstractSequence, AbstractString, Array, BasicType, NamespacedType
    if isinstance(slot, Array):
        return [_value(slot.value_type, rng) for _ in range(slot.size)]
    if isinstance(slot, AbstractSequence):
        limit = getattr(slot, 'maximum_size', 5)
        return [_value(slot.value_type, rng) for _ in range(rng.randint(0, min(5, limit)))]
    if isinstance(slot, AbstractString):
        return ''.join(rng.choice('abcxyz_019 /') for _ in range(rng.randint(0, 12)))
    if isinstance(slot, NamespacedType):
        return random_message(message_type('/'.join(slot.namespaces + [slot.name])), rng)
    assert isinstance(slot, BasicType), slot
    kind = slot.typename
    if kind == 'boolean':
        return rng.random() < 0.5
    if kind in ('float', 'double'):
        value = rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-6, 6)
        return float(np.float32(value)) if kind == 'float' else value
    if kind in ('byte', 'octet'):
        return bytes([rng.randrange(256)])
    bits = _INTEGER_BITS[kind]
    if kind.startswith('u') or kind in ('char',):
        return rng.randrange(2**bits)
    return rng.randrange(-2**(bits - 1), 2**(bits - 1))


def assert_same(expected: Any, actual: Any, path: str = 'msg') -> None:
    """Every field of the rclpy message ``expected`` equals the same field of ``actual``."""
    if hasattr(expected, 'get_fields_and_field_types'):
        for name in expected.get_fields_and_field_types():
            assert_same(getattr(expected, name), getattr(actual, name), f'{path}.{name}')
        return
    if isinstance(expected, (bytes, bytearray)) or hasattr(expected, '__len__') and not isinstance(expected, str):
        expected_items, actual_items = list(expected), list(actual)
        assert len(expected_items) == len(actual_items), f'{path}: {len(actual_items)} items, expected {len(expected_items)}'
        for i, (e, a) in enumerate(zip(expected_items, actual_items)):
            assert_same(e, a, f'{path}[{i}]')
        return
    if isinstance(expected, float):
        assert float(actual) == expected or (math.isnan(expected) and math.isnan(float(actual))), \
            f'{path}: {actual!r} != {expected!r}'
        return
    assert expected == actual, f'{path}: {actual!r} != {expected!r}'
