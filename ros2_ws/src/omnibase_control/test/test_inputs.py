"""Input messages: wheel rates by joint name, the odom yaw, the cmd_vel type choice."""
from __future__ import annotations

import math

import pytest

from omnibase_control.inputs import TWIST, TWIST_STAMPED, JointStateReader, choose_cmd_vel_type, odometry_heading
from omnibase_control.throttle import Throttle

NAMES = ['r1_wheel_1_joint', 'r1_wheel_2_joint', 'r1_wheel_3_joint']


def test_wheel_rates_follow_the_names_not_the_order() -> None:
    reader = JointStateReader(NAMES, 100.0)
    assert reader.wheel_rates(['caster', NAMES[2], NAMES[0], NAMES[1]], [9.0, 3.0, 1.0, 2.0]) == (1.0, 2.0, 3.0)
    assert reader.wheel_rates(NAMES, [4.0, 5.0, 6.0]) == (4.0, 5.0, 6.0)
    assert reader.wheel_rates(NAMES, [-100.0, 0.0, 100.0]) == (-100.0, 0.0, 100.0)  # the bound itself is believed


@pytest.mark.parametrize('names, velocity, words', [
    (NAMES[:2], [1.0, 2.0], 'lacks r1_wheel_3_joint'),
    (NAMES, [1.0, 2.0], '2 velocities for 3 joints'),
    (NAMES, [1.0, 2.0, 3.0, 4.0], '4 velocities for 3 joints'),
    (NAMES + [NAMES[1]], [1.0, 2.0, 3.0, 4.0], 'names r1_wheel_2_joint more than once'),
    (NAMES, [1.0, math.nan, 2.0], 'r1_wheel_2_joint is nan'),
    (NAMES, [1.0, 2.0, -math.inf], 'r1_wheel_3_joint is -inf'),
    (NAMES, [1e308, 2.0, 3.0], 'r1_wheel_1_joint = 1e[+]308 rad/s is beyond max_joint_rate = 100'),
    (NAMES, [1.0, 100.5, 3.0], 'r1_wheel_2_joint = 100.5 rad/s is beyond max_joint_rate'),
], ids=['missing-joint', 'short-velocity', 'long-velocity', 'duplicate-name', 'nan', 'inf', 'huge', 'just-beyond'])
def test_unusable_joint_states_are_named(names, velocity, words) -> None:
    with pytest.raises(ValueError, match=words):
        JointStateReader(NAMES, 100.0).wheel_rates(names, velocity)


@pytest.mark.parametrize('quaternion', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1e308, 1e308), (0.0, 0.0, 3.4e38, 1.0),
                                        (math.nan, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.1), (5e-324, 0.0, 0.0, 0.5)],
                         ids=['zero', 'overflow', 'huge', 'nan', 'long', 'denormal-short'])
def test_odometry_heading_refuses_what_is_not_a_unit_quaternion(quaternion) -> None:
    with pytest.raises(ValueError, match='pose.pose.orientation .* is not a unit quaternion'):
        odometry_heading(quaternion)


def test_odometry_heading_refuses_a_quaternion_without_a_yaw() -> None:
    with pytest.raises(ValueError, match='pose.pose.orientation .* has no yaw'):
        odometry_heading((0.0, 0.5**0.5, 0.0, 0.5**0.5))  # pitched 90 degrees: the x axis vertical


def test_odometry_heading_of_a_unit_quaternion() -> None:
    for yaw in (2.5, -3.1, 0.0, 1e-9):
        heading = odometry_heading((0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
        assert heading == pytest.approx((math.cos(yaw), math.sin(yaw)), abs=2e-16)


@pytest.mark.parametrize('current, publishers, chosen', [
    (None, [], None),
    (None, [TWIST], TWIST),
    (TWIST, [TWIST_STAMPED], TWIST_STAMPED),
    (TWIST, [TWIST, TWIST_STAMPED], TWIST),
    (None, [TWIST, TWIST_STAMPED], TWIST_STAMPED),
    (TWIST_STAMPED, [], TWIST_STAMPED),
    (None, ['std_msgs/msg/String'], None),
], ids=['nobody', 'twist', 'switch', 'both-keep', 'both-first', 'left', 'other-type'])
def test_cmd_vel_type_follows_the_publishers(current, publishers, chosen) -> None:
    assert choose_cmd_vel_type(current, publishers) == chosen


def test_throttle_lets_one_message_per_key_and_period_through(monkeypatch) -> None:
    emitted, now = [], [100.0]
    monkeypatch.setattr('omnibase_control.throttle.time.monotonic', lambda: now[0])
    warn = Throttle(emitted.append, 2.0)
    assert warn('a', 'first') and not warn('a', 'again') and warn('b', 'other key')
    now[0] += 1.999
    assert not warn('a', 'still too soon')
    now[0] += 0.001
    assert warn('a', 'after the period')
    assert emitted == ['first', 'other key', 'after the period']
