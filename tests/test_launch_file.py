"""bringup.launch.py parses and yields the nodes it promises (where `launch` is importable)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from ros_harness import INSTALL, Collector, spin_until

launch = pytest.importorskip('launch', reason='the ROS `launch` package is not installed (stock installs have it)')
launch_ros = pytest.importorskip('launch_ros', reason='launch_ros is not installed (stock installs have it)')

LAUNCH_FILE = INSTALL / 'omnibase_bringup' / 'share' / 'omnibase_bringup' / 'launch' / 'bringup.launch.py'


def _nodes(arguments: dict[str, str], argv: tuple[str, ...] = ()) -> list:
    """The nodes the file yields for ``arguments``; ``argv``: ros2 launch's command line, as it passes it."""
    from launch.launch_description_sources import get_launch_description_from_python_launch_file
    description = get_launch_description_from_python_launch_file(str(LAUNCH_FILE))
    context = launch.LaunchContext(argv=list(argv))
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
                     'robot_state_publisher', 'hardware', 'simulate_hardware', 'strict_parameters'}


def _executables(nodes: list) -> list[tuple[str, str]]:
    return [(n.node_package, n.node_executable) for n in nodes]


def _parameters(node, context=None) -> dict:
    """The parameters a launched node gets: its files and dictionaries merged in order, as rcl applies them."""
    import yaml
    node._perform_substitutions(context or launch.LaunchContext())
    merged = {}
    for entry, is_file in node._Node__expanded_parameter_arguments:
        if is_file:
            for key, section in (yaml.safe_load(open(entry)) or {}).items():
                if key.split('/')[-1] in (node.node_name.split('/')[-1], '**'):
                    merged.update(section.get('ros__parameters', {}))
        else:
            merged.update(yaml.safe_load(open(entry)) if isinstance(entry, str) else entry)
    return merged


def test_default_bringup_is_simulator_and_controller() -> None:
    assert _executables(_nodes({})) == [('omnibase_sim', 'simulator'), ('omnibase_control', 'controller')]
    assert _executables(_nodes({'record': 'true'}))[2] == ('omnibase_bag', 'recorder')


def test_namespace_reaches_every_node() -> None:
    nodes = _nodes({'namespace': 'robot1', 'record': 'true'})
    # launch_ros keeps the unexpanded namespace privately until the node is executed.
    assert [n._Node__node_namespace for n in nodes] == ['robot1'] * 3
    # each namespaced base keeps its own clock
    assert all([(src[0].text, dst[0].text) for src, dst in n._Node__remappings] == [('/clock', 'clock')]
               for n in nodes)


def test_live_view_and_robot_state_publisher_are_chosen_by_arguments() -> None:
    nodes = _nodes({'live_view': 'true', 'robot_state_publisher': 'true', 'namespace': 'robot1'})
    executables = _executables(nodes)
    assert executables[2] == ('robot_state_publisher', 'robot_state_publisher')
    assert executables[3] in (('foxglove_bridge', 'foxglove_bridge'), ('omnibase_bag', 'live_view'))
    assert len(nodes) == 4
    assert _parameters(nodes[0])['publish_wheel_tf'] is False  # robot_state_publisher does it


def test_hardware_drives_a_real_base_without_simulator() -> None:
    from omnibase_bringup.hardware import CONTROLLER_ON_HARDWARE, RECORDER_ON_HARDWARE
    nodes = _nodes({'hardware': 'true'})
    executables = _executables(nodes)
    assert ('omnibase_sim', 'simulator') not in executables
    assert executables[:2] == [('omnibase_control', 'controller'), ('omnibase_bag', 'recorder')]
    assert executables[-1] in (('foxglove_bridge', 'foxglove_bridge'), ('omnibase_bag', 'live_view'))
    controller, recorder = (_parameters(node) for node in nodes[:2])
    assert CONTROLLER_ON_HARDWARE.items() <= controller.items()
    assert controller['use_sim_time'] is False  # nobody publishes /clock on a real base
    assert recorder['topics'] == RECORDER_ON_HARDWARE['topics']


def test_simulated_hardware_puts_the_simulator_behind_the_same_interfaces() -> None:
    import yaml
    from omnibase_bringup.hardware import SIMULATOR_AS_HARDWARE, simulated_hardware_file
    nodes = _nodes({'hardware': 'true', 'simulate_hardware': 'true', 'live_view': 'false'})
    assert _executables(nodes)[:3] == [('omnibase_sim', 'simulator'), ('omnibase_control', 'controller'),
                                       ('omnibase_bag', 'recorder')]
    simulator, controller = _parameters(nodes[0]), _parameters(nodes[1])
    sensors = yaml.safe_load(simulated_hardware_file().read_text())['/**/simulator']['ros__parameters']
    assert {**sensors, **SIMULATOR_AS_HARDWARE}.items() <= simulator.items()
    assert simulator['use_sim_time'] is False and controller['use_sim_time'] is True


_LAUNCH = """
import sys
from launch import LaunchDescription, LaunchService
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
service = LaunchService(argv=sys.argv[2:])
service.include_launch_description(IncludeLaunchDescription(
    PythonLaunchDescriptionSource(sys.argv[1]), launch_arguments=[arg.split(':=') for arg in sys.argv[2:]]))
sys.exit(service.run())
"""
"""What ``ros2 launch <file> name:=value ...`` does, without ros2cli."""


@pytest.mark.slow
def test_hardware_launch_drives_the_simulated_base_behind_the_array_interfaces(test_node, tmp_path) -> None:
    """hardware:=true simulate_hardware:=true, run: a Twist drives the base; the controller's odom (from
    quantised, noisy, late joint states) follows the simulator's ground_truth/odom; the bag holds the
    array torques and both odometries; Ctrl-C (SIGINT to the group) ends it."""
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    from omnibase_bag.reader import BagReader
    odom, truth = Collector(), Collector()
    test_node.create_subscription(Odometry, 'odom', odom, 100)
    test_node.create_subscription(Odometry, 'ground_truth/odom', truth, 100)
    cmd_vel = test_node.create_publisher(Twist, 'cmd_vel', 10)
    bag = tmp_path / 'bag'
    process = subprocess.Popen([sys.executable, '-c', _LAUNCH, str(LAUNCH_FILE), 'hardware:=true',
                                'simulate_hardware:=true', 'live_view:=false', 'robot_state_publisher:=false',
                                f'bag:={bag}'], start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(test_node, lambda: cmd_vel.get_subscription_count() >= 2 and len(truth) and len(odom),
                          60.0), 'the launched nodes did not come up'
        command = Twist()
        command.linear.x = 0.2

        def driven() -> bool:
            cmd_vel.publish(command)
            return odom.messages[-1].pose.pose.position.x > 0.3

        assert spin_until(test_node, driven, 30.0)
        truths = {(m.header.stamp.sec, m.header.stamp.nanosec): m.pose.pose.position for m in truth.messages}
        pairs = [(m.pose.pose.position, truths[key]) for m in odom.messages
                 if (key := (m.header.stamp.sec, m.header.stamp.nanosec)) in truths]
        assert pairs, 'no odom stamp matches a ground-truth stamp'
        assert max(abs(a.x - b.x) + abs(a.y - b.y) for a, b in pairs) < 0.01  # m: encoder counts, no drift
    finally:
        os.killpg(process.pid, signal.SIGINT)
        output = process.communicate(timeout=30)[0]
    assert process.returncode == 0, output[-3000:]
    topics = set(BagReader(bag).topics)
    assert {'/effort_controller/commands', '/ground_truth/odom', '/odom', '/joint_states'} <= topics


def test_omnibase_nodes_are_strict_and_only_those_declaring_it_get_the_frame_prefix() -> None:
    """strict_parameters reaches every omnibase node; a namespace's frame_prefix only the simulator and the
    controller (the recorder declares none, and strict it would refuse to start)."""
    nodes = _nodes({'namespace': 'robot1', 'record': 'true'})
    simulator, controller, recorder = (_parameters(node) for node in nodes)
    assert all(values['strict_parameters'] is True for values in (simulator, controller, recorder))
    assert simulator['frame_prefix'] == controller['frame_prefix'] == 'robot1/'
    assert 'frame_prefix' not in recorder
    relaxed = _nodes({'strict_parameters': 'false'})
    assert all(_parameters(node)['strict_parameters'] is False for node in relaxed)


def test_an_unknown_launch_argument_is_named_with_the_closest_and_refused_when_strict() -> None:
    with pytest.raises(ValueError, match="unknown launch argument 'simulat_hardware'; did you mean simulate_hardware"):
        _nodes({'simulat_hardware': 'true'}, argv=('simulat_hardware:=true',))
    # what ros2 launch adds for --launch-prefix is its own, not a typo
    assert len(_nodes({}, argv=('launch-prefix:=gdb -ex run', 'launch-prefix-filter:=simulator'))) == 2
    nodes = _nodes({'simulat_hardware': 'true', 'strict_parameters': 'false'},
                   argv=('simulat_hardware:=true', 'strict_parameters:=false'))  # a warning, and the launch goes on
    assert _executables(nodes) == [('omnibase_sim', 'simulator'), ('omnibase_control', 'controller')]


def test_a_params_file_section_for_no_launched_node_is_named(tmp_path) -> None:
    """`/**/simulatr` matches no node: refused with the closest name; `/**/simulator` with hardware:=true too
    (no simulator runs), and without strictness both are warnings."""
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**/simulatr:\n  ros__parameters:\n    publish_rate: 200\n')
    with pytest.raises(ValueError, match=r"section '/\*\*/simulatr' applies to no node of this launch "
                                         r"\(/simulator, /controller\); did you mean simulator\?"):
        _nodes({'params_file': str(typo)})
    assert len(_nodes({'params_file': str(typo), 'strict_parameters': 'false'})) == 2
    base = tmp_path / 'my_base.yaml'
    base.write_text('/**/simulator:\n  ros__parameters:\n    wheel_radius: 0.05\n')
    assert len(_nodes({'params_file': str(base)})) == 2  # applies to the simulator
    with pytest.raises(ValueError, match="applies to no node of this launch"):
        _nodes({'params_file': str(base), 'hardware': 'true', 'live_view': 'false'})


@pytest.mark.slow  # starts the launch service
def test_a_launch_with_an_unknown_argument_ends_on_one_line() -> None:
    result = subprocess.run([sys.executable, '-c', _LAUNCH, str(LAUNCH_FILE), 'simulat_hardware:=true'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1  # launch's code for an exception in a launch file
    assert "unknown launch argument 'simulat_hardware'; did you mean simulate_hardware" in result.stdout + result.stderr
    assert 'Traceback' not in result.stderr + result.stdout
