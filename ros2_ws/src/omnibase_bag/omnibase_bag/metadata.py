"""The bag description rosbag2 keeps: ``metadata.yaml`` and the MCAP ``rosbag2`` metadata record.

Both hold the same ``BagMetadata`` (rosbag2_storage, version 9 in Jazzy): storage, start time and
duration, message counts, per topic the name, type, serialization format, offered QoS profiles
and type hash, the files.  ``metadata.yaml`` wraps it in ``rosbag2_bagfile_information``; the MCAP
record named ``rosbag2`` carries it as YAML text under ``serialized_metadata`` (with
``ROS_DISTRO`` beside it, as older rosbag2 versions wrote).
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .offered_qos import QosProfile

__all__ = ['METADATA_FILE', 'METADATA_RECORD', 'METADATA_VERSION', 'TopicRecord', 'bag_information',
           'metadata_record', 'ros_distro', 'write_metadata_file']

METADATA_FILE = 'metadata.yaml'
METADATA_RECORD = 'rosbag2'
METADATA_VERSION = 9
_NO_START = 2**63 - 1  # rosbag2's starting time of a bag without messages


@dataclass
class TopicRecord:
    """One recorded topic and how many of its messages the bag holds."""

    name: str
    type: str
    offered_qos_profiles: Sequence[QosProfile] = ()
    type_description_hash: str = ''
    message_count: int = 0
    serialization_format: str = 'cdr'

    def as_dict(self) -> dict[str, Any]:
        """An entry of ``topics_with_message_count``."""
        return {
            'topic_metadata': {
                'name': self.name,
                'type': self.type,
                'serialization_format': self.serialization_format,
                'offered_qos_profiles': [profile.as_dict() for profile in self.offered_qos_profiles],
                'type_description_hash': self.type_description_hash,
            },
            'message_count': self.message_count,
        }


def ros_distro() -> str:
    """The ROS distribution named by the environment (the suite targets Jazzy)."""
    return os.environ.get('ROS_DISTRO', 'jazzy')


def bag_information(file_name: str, topics: Sequence[TopicRecord], start_ns: int | None,
                    end_ns: int | None, distro: str, custom_data: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The ``BagMetadata`` mapping of a single-file MCAP bag.

    ``start_ns`` and ``end_ns`` are the first and last log times (None without messages);
    ``custom_data`` is rosbag2's map of strings for whatever the bag's maker adds.
    """
    count = sum(topic.message_count for topic in topics)
    start = _NO_START if start_ns is None else start_ns
    duration = 0 if start_ns is None or end_ns is None else end_ns - start_ns
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [topic.as_dict() for topic in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{
            'path': file_name,
            'starting_time': {'nanoseconds_since_epoch': start},
            'duration': {'nanoseconds': duration},
            'message_count': count,
        }],
        'custom_data': dict(custom_data or {}),
        'ros_distro': distro,
    }


def metadata_record(information: dict[str, Any]) -> dict[str, str]:
    """The key-value data of the MCAP ``rosbag2`` metadata record."""
    return {'serialized_metadata': _dump(information), 'ROS_DISTRO': information['ros_distro']}


def write_metadata_file(directory: Path, information: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` into the bag directory; return its path."""
    path = directory / METADATA_FILE
    path.write_text(_dump({'rosbag2_bagfile_information': information}) + '\n')
    return path


def _dump(data: dict[str, Any]) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False).strip()
