"""QoS profile YAML: Jazzy's names, older enum numbers, read back by rosbags."""
from __future__ import annotations

import pytest
import yaml

from omnibase_bag.offered_qos import INFINITE_NS, QosProfile, dump_profiles, parse_profiles

PROFILES = [
    QosProfile(),
    QosProfile(history='unknown', depth=0, reliability='best_effort', durability='transient_local',
               deadline_ns=1_500_000_000, lifespan_ns=10, liveliness='manual_by_topic',
               liveliness_lease_duration_ns=2_000_000_001, avoid_ros_namespace_conventions=True),
]


def test_dump_is_a_yaml_list_with_policy_names_and_sec_nsec_durations() -> None:
    entries = yaml.safe_load(dump_profiles(PROFILES))
    assert entries[0] == {
        'history': 'keep_last', 'depth': 10, 'reliability': 'reliable', 'durability': 'volatile',
        'deadline': {'sec': 9223372036, 'nsec': 854775807}, 'lifespan': {'sec': 9223372036, 'nsec': 854775807},
        'liveliness': 'automatic', 'liveliness_lease_duration': {'sec': 9223372036, 'nsec': 854775807},
        'avoid_ros_namespace_conventions': False}
    assert entries[1]['deadline'] == {'sec': 1, 'nsec': 500_000_000}
    assert entries[1]['liveliness_lease_duration'] == {'sec': 2, 'nsec': 1}
    assert dump_profiles([]) == ''


def test_round_trip_and_version_8_numbers() -> None:
    assert parse_profiles(dump_profiles(PROFILES)) == PROFILES
    version_8 = ('- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n'
                 '    nsec: 854775807\n  lifespan:\n    sec: 10\n    nsec: 0\n  liveliness: 1\n'
                 '  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n'
                 '  avoid_ros_namespace_conventions: false')
    assert parse_profiles(version_8) == [QosProfile(history='unknown', depth=0, durability='volatile',
                                                    lifespan_ns=10 * 10**9, deadline_ns=INFINITE_NS)]
    assert parse_profiles('') == []
    with pytest.raises(ValueError, match='offered_qos_profiles'):
        parse_profiles('- {history: keep_last}')


def test_rosbags_reads_the_profiles() -> None:
    metadata = pytest.importorskip('rosbags.rosbag2.metadata')
    enums = pytest.importorskip('rosbags.interfaces')
    read = metadata.parse_qos(dump_profiles(PROFILES))
    assert read[1].reliability == enums.QosReliability.BEST_EFFORT
    assert read[1].durability == enums.QosDurability.TRANSIENT_LOCAL
    assert read[1].liveliness == enums.QosLiveliness.MANUAL_BY_TOPIC
    assert (read[1].deadline.sec, read[1].deadline.nsec) == (1, 500_000_000)
    assert read[0].history == enums.QosHistory.KEEP_LAST and read[0].depth == 10
