"""Commands: refused values, and the latest command stamped <= t (the LOCKSTEP rule)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from omnibase_control.velocity_commands import CommandBuffer, VelocityCommand, command_problem, velocity_problem


def command(stamp: int, vx: float = 0.0) -> VelocityCommand:
    return VelocityCommand(stamp, 'base_link', (vx, 0.0, 0.0))


@pytest.mark.parametrize('velocity, kind, words', [
    ((math.nan, 0.0, 0.0), 'non-finite', 'NaN'),
    ((0.0, 0.0, math.inf), 'non-finite', 'Inf'),
    ((8.0, 8.0, 0.0), 'too fast', 'reject_linear_velocity'),
    ((0.0, 0.0, -40.0), 'too fast', 'reject_angular_velocity'),
    ((1e308, 1e308, 0.0), 'too fast', 'reject_linear_velocity'),
    ((10**400, 0.0, 0.0), 'non-finite', 'NaN or Inf'),
    ((0.1, 0.2), 'malformed', 'not 3 numbers'),
    ((0.1, 'x', 0.2), 'malformed', 'not 3 numbers'),
    ((True, 0.0, 0.0), 'malformed', 'not 3 numbers'),
    (None, 'malformed', 'not 3 numbers'),
], ids=['nan', 'inf', 'absurd-speed', 'absurd-yaw', 'huge-finite', 'huge-int', 'two-values', 'string', 'bool',
        'none'])
def test_unusable_velocities_are_named(velocity, kind, words) -> None:
    refusal = velocity_problem(velocity, 10.0, 30.0)
    assert refusal.kind == kind and words in refusal.reason


@pytest.mark.parametrize('bad', [VelocityCommand(1.5, 'base_link', (0.0, 0.0, 0.0)),
                                 VelocityCommand(True, 'base_link', (0.0, 0.0, 0.0)),
                                 VelocityCommand(1, None, (0.0, 0.0, 0.0))], ids=['float-stamp', 'bool-stamp', 'no-frame'])
def test_malformed_commands_are_named(bad) -> None:
    assert command_problem(bad).kind == 'malformed'
    assert command_problem(VelocityCommand(np.int64(5), 'odom', (0.0, 0.0, 0.0))) is None


def test_usable_velocity_has_no_problem() -> None:
    assert velocity_problem((6.0, 7.9, -29.0), 10.0, 30.0) is None


def test_latest_command_at_a_time_and_out_of_order_arrivals() -> None:
    buffer = CommandBuffer()
    for stamp in (30, 10, 20):
        buffer.add(command(stamp, vx=stamp))
    assert buffer.latest_at(5) is None
    assert buffer.latest_at(25).velocity[0] == 20
    assert buffer.newest_stamp == 30
    assert buffer.latest_at(30).velocity[0] == 30
    assert len(buffer) == 1  # older commands are forgotten once time has passed them


def test_equal_stamp_replaces_and_capacity_drops_the_oldest() -> None:
    buffer = CommandBuffer(capacity=3)
    buffer.add(command(1, vx=1.0))
    buffer.add(command(1, vx=2.0))
    assert len(buffer) == 1 and buffer.latest_at(1).velocity[0] == 2.0
    for stamp in (2, 3, 4):
        buffer.add(command(stamp))
    assert len(buffer) == 3 and buffer.latest_at(1) is None
