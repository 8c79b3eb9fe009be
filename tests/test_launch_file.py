"""bringup.launch.py parses and yields the nodes it promises (where `launch` is importable)."""
from __future__ import annotations

import pytest

from ros_harness import INSTALL

launch = pytest.importorskip('launch', reason='the ROS `launch` package is not installed (stock installs have it)')
launch_ros = pytest.importorskip('launch_ros', reason='launch_ros is not installed (stock installs have it)')

LAUNCH_FILE = INSTALL / 'omnibase_bringup' / 'share' / 'omnibase_bringup' / 'launch' / 'bringup.launch.py'


def _nodes(arguments: dict[str, str]) -> list:
    from launch.launch_description_sources import get_launch_description_from_python_launch_file
    description = get_launch_description_from_python_launch_file(str(LAUNCH_FILE))
    context = launch.LaunchContext()
    context.launch_configurations.update(arguments)
    entities = []
    pending = list(description.entities)
    while pending:
        entity = pending.pop(0)
        if isinstance(entity, launch.actions.DeclareLaunchArgument):
            context.launch_configurations.setdefault(entity.name, entity.default_value[0].text
                                                     if entity.default_value else '')
            continue
        result = entity.visit(context) if not isinstance(entity, launch_ros.actions.Node) else None
        if isinstance(entity, launch_ros.actions.Node):
            entities.append(entity)
        pending = list(result or []) + pending
    return entities


def test_declares_its_arguments() -> None:
    from launch.launch_description_sources import get_launch_description_from_python_launch_file
    description = get_launch_description_from_python_launch_file(str(LAUNCH_FILE))
    names = {arg.name for arg in description.get_launch_arguments()}
    assert names == {'namespace', 'use_sim_time', 'params_file', 'record', 'bag', 'live_view',
                     'robot_state_publisher'}


def test_default_bringup_is_simulator_and_controller() -> None:
    nodes = _nodes({})
    assert [(n.node_package, n.node_executable) for n in nodes] == [
        ('omnibase_sim', 'simulator'), ('omnibase_control', 'controller'), ('omnibase_bag', 'recorder')]
    assert nodes[2].condition is not None  # the recorder only with record:=true


def test_namespace_reaches_every_node() -> None:
    nodes = _nodes({'namespace': 'robot1', 'record': 'true'})
    # launch_ros keeps the unexpanded namespace privately until the node is executed.
    assert [n._Node__node_namespace for n in nodes] == ['robot1'] * 3
    # each namespaced base keeps its own clock
    assert all([(src[0].text, dst[0].text) for src, dst in n._Node__remappings] == [('/clock', 'clock')]
               for n in nodes)


def test_live_view_and_robot_state_publisher_are_chosen_by_arguments() -> None:
    nodes = _nodes({'live_view': 'true', 'robot_state_publisher': 'true', 'namespace': 'robot1'})
    executables = [(n.node_package, n.node_executable) for n in nodes]
    assert executables[3] == ('robot_state_publisher', 'robot_state_publisher')
    assert executables[4] in (('foxglove_bridge', 'foxglove_bridge'), ('omnibase_bag', 'live_view'))
    assert len(nodes) == 5
