"""Every package's ``config/*.yaml`` reaches its node when the node runs under a namespace.

Each file is given, unchanged, to the installed node started with ``-r __ns:=/robot1``, followed by
a second file under the same key that changes one value; a parameter client then reads every
value of the file back from ``/robot1/<node>``, and the changed one.  A file keyed ``recorder:``
instead of ``/**/recorder:`` matches no namespaced node: the changed value then reads back as the
default and the test fails.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from ros_harness import ROOT, NodeProcess, call_until_answered

CONFIG_FILES = sorted((ROOT / 'ros2_ws' / 'src').glob('*/config/*.yaml'))
NAMESPACE = '/robot1'


CHANGED = {'simulator': ('start_paused', True), 'controller': ('cmd_vel_timeout', 0.75),
           'recorder': ('discovery_period', 0.35)}
"""The one value set apart from the file's, per node: each differs from its default."""
PACKAGES = {'simulator': 'omnibase_sim', 'controller': 'omnibase_control', 'recorder': 'omnibase_bag'}
"""The package of each node (omnibase_bringup's files are overlays for them)."""


def _command_line(node: str, tmp_path: Path) -> dict[str, Any]:
    """What the command line sets whatever the files say: the recorder's bag goes into tmp_path."""
    return {'output': str(tmp_path / 'bag')} if node == 'recorder' else {}


def _section(path: Path) -> tuple[str, dict[str, Any]]:
    document = yaml.safe_load(path.read_text())
    assert len(document) == 1, f'{path}: one node section expected, got {list(document)}'
    (key, section), = document.items()
    return key, section['ros__parameters']


def test_every_config_file_is_covered() -> None:
    assert {path.stem for path in CONFIG_FILES} == {'simulator', 'controller', 'recorder', 'simulated_hardware'}
    assert all(_section(path)[0].rsplit('/', 1)[-1] in CHANGED for path in CONFIG_FILES)


@pytest.mark.slow
@pytest.mark.parametrize('path', CONFIG_FILES, ids=lambda path: path.stem)
def test_config_file_reaches_the_namespaced_node(path: Path, tmp_path: Path, test_node) -> None:
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    key, values = _section(path)
    node = key.rsplit('/', 1)[-1]
    name, value = CHANGED[node]
    fixed = _command_line(node, tmp_path)
    assert values.get(name) != value, f'{path}: {name} is already {value!r}'
    override = tmp_path / 'override.yaml'
    override.write_text(yaml.safe_dump({key: {'ros__parameters': {name: value}}}))
    package = PACKAGES[node]
    args = ['--ros-args', '--params-file', str(path), '--params-file', str(override), '-r', f'__ns:={NAMESPACE}',
            *(item for key, text in fixed.items() for item in ('-p', f'{key}:={text}'))]
    with NodeProcess(package, node, args=args) as process:
        client = AsyncParameterClient(test_node, f'{NAMESPACE}/{node}')
        assert client.wait_for_services(timeout_sec=60.0), process.output()
        names = sorted({*values, name})
        response = call_until_answered(test_node, lambda: client.get_parameters(names))
        assert response is not None, process.output()
        read = dict(zip(names, map(parameter_value_to_python, response.values)))
    assert read[name] == value, f'{path}: {name} did not reach {NAMESPACE}/{node}'
    kept = set(values) - {name, *fixed}
    assert {n: read[n] for n in kept} == {n: values[n] for n in kept}
    assert {n: read[n] for n in fixed} == fixed
