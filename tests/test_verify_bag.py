"""``verify_bag`` as a user's CI runs it: the CI bags agree; a bag with one float changed in its last bit
is caught, naming the message, the field and the last stamp that was equal; tolerances relax the
comparison; bad arguments end in one line with exit status 2."""
from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import pytest

from ros_harness import executable

DATA = Path(__file__).resolve().parent / 'data'
BAG = DATA / 'drive_and_stop'
TAMPERED_NS = 1_000_000_000  # the message changed is the one stamped 1 s

pytest.importorskip('rclpy')


def _verify(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    tool = executable('omnibase_bringup', 'verify_bag')
    if not tool.exists():
        pytest.skip('omnibase_bringup is not installed')
    return subprocess.run([str(tool), *args], capture_output=True, text=True, timeout=timeout)


def _next_float(value: float) -> float:
    """The float after ``value``: one bit of difference."""
    return struct.unpack('<d', struct.pack('<q', struct.unpack('<q', struct.pack('<d', value))[0] + 1))[0]


def _tampered(tmp_path: Path, topic: str, change) -> Path:
    """A copy of the CI bag whose message on ``topic`` stamped TAMPERED_NS is ``change``d (decoded, then
    serialised again), with the bag's run parameters; every other message as recorded."""
    from rclpy.serialization import serialize_message
    from omnibase_bag.definitions import MessageDefinition
    from omnibase_bag.message_types import decode
    from omnibase_bag.reader import BagReader
    from omnibase_bag.writer import BagWriter
    from omnibase_ros.conversions import time_to_ns
    reader = BagReader(BAG)
    output = tmp_path / 'tampered'
    channels: dict[str, int] = {}
    changed = 0
    with BagWriter(output, metadata=reader.records) as bag:
        for message in reader.messages():
            if message.topic not in channels:
                summary = reader.topics[message.topic]
                channels[message.topic] = bag.add_topic(message.topic, summary.type,
                                                        MessageDefinition('ros2msg', summary.definition))
            data = message.data
            if message.topic == topic:
                decoded = decode(message)
                if time_to_ns(decoded.header.stamp) == TAMPERED_NS and not changed:
                    change(decoded)
                    data, changed = serialize_message(decoded), 1
            bag.write(channels[message.topic], message.log_time, data, message.publish_time)
    assert changed, f'no {topic} stamped {TAMPERED_NS} ns'
    shutil.copy(BAG / 'run_parameters.yaml', output / 'run_parameters.yaml')
    return output


def _torque_bit(message) -> None:
    torque = list(message.torque)
    torque[1] = _next_float(torque[1])
    message.torque = torque


@pytest.mark.slow  # starts the tool
def test_the_ci_bags_agree_offline() -> None:
    bags = sorted(str(path.parent) for path in DATA.glob('*/metadata.yaml'))
    result = _verify('--offline', *bags)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.count('torque commands equal') == len(bags) >= 3
    assert f'{len(bags)} bag(s): {len(bags)} agree, 0 differ' in result.stdout
    assert 'recorded on: cpu ' in result.stdout  # the platform each bag was recorded on


@pytest.mark.slow  # starts the tool
def test_one_bit_of_one_torque_is_caught_and_named(tmp_path: Path) -> None:
    bag = _tampered(tmp_path, '/wheel_torque_cmd', _torque_bit)
    result = _verify('--offline', str(bag))
    assert result.returncode == 1, result.stdout + result.stderr
    assert 'DIFFERS: /wheel_torque_cmd stamped 1.000 s, field torque[1]' in result.stdout
    assert 'last stamp equal everywhere before it: 0.990 s' in result.stdout
    assert 'recorded on: cpu ' in result.stdout and 'replaying on: cpu ' in result.stdout
    relaxed = _verify('--offline', '--tolerance', 'wheel_torque_cmd=1e-12', str(bag))
    assert relaxed.returncode == 0 and '1 bag(s): 1 agree' in relaxed.stdout, relaxed.stdout + relaxed.stderr


@pytest.mark.slow  # starts the simulator and the controller
def test_one_bit_of_the_odometry_is_caught_by_the_live_replay(tmp_path: Path) -> None:
    def position_bit(message) -> None:
        message.pose.pose.position.x = _next_float(message.pose.pose.position.x)
    bag = _tampered(tmp_path, '/odom', position_bit)
    result = _verify(str(bag))
    assert result.returncode == 1, result.stdout + result.stderr
    assert 'torque commands equal' in result.stdout  # the controller reads the odometry's heading, not its position
    assert 'DIFFERS: /odom stamped 1.000 s, field pose.pose.position.x: recorded ' in result.stdout
    assert 'last stamp equal everywhere before it: 0.990 s' in result.stdout


@pytest.mark.slow  # starts the tool
@pytest.mark.parametrize('args, words', [
    (['/no/such/bag'], 'no such bag directory'),
    (['--tolerance', 'odom=abc', str(BAG)], "--tolerance 'odom=abc'"),
    (['--tolerance', 'odom=-1', str(BAG)], 'a finite number >= 0'),
    (['--tolerance', 'odom=inf', str(BAG)], 'a finite number >= 0'),
], ids=['missing-bag', 'not-a-number', 'negative', 'infinite'])
def test_bad_arguments_end_in_one_line(args: list[str], words: str) -> None:
    result = _verify(*args)
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.slow  # starts the tool
def test_a_bag_without_run_parameters_cannot_be_checked(tmp_path: Path) -> None:
    bag = tmp_path / 'bare'
    shutil.copytree(BAG, bag)
    (bag / 'run_parameters.yaml').unlink()
    result = _verify('--offline', str(bag))
    assert result.returncode == 2, result.stdout + result.stderr
    assert 'cannot be checked' in result.stderr and 'run_parameters.yaml' in result.stderr
