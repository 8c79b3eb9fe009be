"""The node parameters a bag was recorded with, kept beside it as a ROS 2 parameter file.

``run_parameters.yaml`` in the bag directory (rosbag2 ignores other files there) maps
``/**/<node name>`` to ``ros__parameters``: the same file restarts the nodes as they were
(``--ros-args --params-file``), and the offline replay reads the model's parameters from it.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import BagError

__all__ = ['RUN_PARAMETERS_FILE', 'read_run_parameters', 'write_run_parameters']

RUN_PARAMETERS_FILE = 'run_parameters.yaml'


def write_run_parameters(bag_directory: Path, nodes: Mapping[str, Mapping[str, Any]], header: str) -> Path:
    """Write ``{node: {parameter: value}}`` beside the bag, under the comment ``header``."""
    document = {f'/**/{node}': {'ros__parameters': dict(sorted(values.items()))} for node, values in nodes.items()}
    path = Path(bag_directory) / RUN_PARAMETERS_FILE
    comment = ''.join(f'# {line}\n' for line in header.splitlines())
    path.write_text(comment + yaml.safe_dump(document, sort_keys=False))
    return path


def read_run_parameters(bag_directory: Path) -> dict[str, dict[str, Any]]:
    """``{node: {parameter: value}}`` of the nodes that recorded the bag."""
    path = Path(bag_directory) / RUN_PARAMETERS_FILE
    try:
        document = yaml.safe_load(path.read_text())
        return {key.removeprefix('/**/'): dict(entry['ros__parameters']) for key, entry in document.items()}
    except (OSError, yaml.YAMLError, AttributeError, KeyError, TypeError) as error:
        raise BagError(f'{path}: no parameter file of the recording ({error})') from None
