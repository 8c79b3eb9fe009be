"""QoS profiles of recorded publishers, in the YAML form rosbag2 (Jazzy, metadata version 9) writes.

rosbag2 keeps, per topic, the profiles the publishers offered (``offered_qos_profiles``): in the
MCAP channel metadata as YAML text, and in ``metadata.yaml`` as a YAML list.  From version 9 the
policies are names (``keep_last``, ``reliable``, ``transient_local``, ``automatic``, ...) and the
durations ``{sec, nsec}`` with 2^63 - 1 ns meaning infinite.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

__all__ = ['INFINITE_NS', 'QosProfile', 'dump_profiles', 'parse_profiles']

INFINITE_NS = 2**63 - 1
"""RMW_DURATION_INFINITE in nanoseconds."""


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile; policies by their rmw names, durations in nanoseconds."""

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def as_dict(self) -> dict[str, Any]:
        """The profile as one entry of ``offered_qos_profiles`` (version 9)."""
        return {
            'history': self.history,
            'depth': self.depth,
            'reliability': self.reliability,
            'durability': self.durability,
            'deadline': _duration(self.deadline_ns),
            'lifespan': _duration(self.lifespan_ns),
            'liveliness': self.liveliness,
            'liveliness_lease_duration': _duration(self.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, entry: dict[str, Any]) -> QosProfile:
        """Read one entry of version 9 (names) or version 8 and older (rmw enum numbers)."""
        return cls(
            history=_policy(entry['history'], _HISTORY),
            depth=int(entry['depth']),
            reliability=_policy(entry['reliability'], _RELIABILITY),
            durability=_policy(entry['durability'], _DURABILITY),
            deadline_ns=_nanoseconds(entry['deadline']),
            lifespan_ns=_nanoseconds(entry['lifespan']),
            liveliness=_policy(entry['liveliness'], _LIVELINESS),
            liveliness_lease_duration_ns=_nanoseconds(entry['liveliness_lease_duration']),
            avoid_ros_namespace_conventions=bool(entry['avoid_ros_namespace_conventions']),
        )


# rmw enum numbers (rmw/types.h), used by metadata version 8 and older.
_HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
_RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
_DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
_LIVELINESS = ('system_default', 'automatic', 'deprecated', 'manual_by_topic', 'unknown', 'best_available')


def _policy(value: Any, names: Sequence[str]) -> str:
    if isinstance(value, int) and 0 <= value < len(names):
        return names[value]
    if isinstance(value, str) and value in names:
        return value
    return 'unknown'


def _duration(nanoseconds: int) -> dict[str, int]:
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def _nanoseconds(duration: dict[str, int]) -> int:
    return min(int(duration['sec']) * 1_000_000_000 + int(duration['nsec']), INFINITE_NS)


def dump_profiles(profiles: Iterable[QosProfile]) -> str:
    """The YAML text of the ``offered_qos_profiles`` channel metadata (empty for no profiles)."""
    entries = [profile.as_dict() for profile in profiles]
    return yaml.safe_dump(entries, sort_keys=False).strip() if entries else ''


def parse_profiles(text: str) -> list[QosProfile]:
    """Profiles from the channel metadata text; ValueError if it is not such a list."""
    if not text.strip():
        return []
    try:
        entries = yaml.safe_load(text)
        return [QosProfile.from_dict(entry) for entry in entries]
    except (yaml.YAMLError, TypeError, KeyError, ValueError) as error:
        raise ValueError(f'offered_qos_profiles is not a list of QoS profiles: {error}') from None
