"""Bring up one omnibase: simulator, controller and, optionally, the recorder; or a real base.

    ros2 launch omnibase_bringup bringup.launch.py
    ros2 launch omnibase_bringup bringup.launch.py namespace:=robot1 record:=true bag:=/tmp/run1
    ros2 launch omnibase_bringup bringup.launch.py params_file:=my_base.yaml
    ros2 launch omnibase_bringup bringup.launch.py live_view:=true robot_state_publisher:=true
    ros2 launch omnibase_bringup bringup.launch.py hardware:=true params_file:=my_base.yaml
    ros2 launch omnibase_bringup bringup.launch.py hardware:=true simulate_hardware:=true

``params_file`` (optional) is applied after each package's own ``config/*.yaml`` and may set
parameters of any of the nodes by name (``simulator``, ``controller``, ``recorder``) or with
``/**``.  With a namespace, frames and joint names are prefixed ``<namespace>/`` so that two bases
share one tf tree without clashing, and ``/clock`` becomes ``<namespace>/clock``: each simulated
base keeps its own time, and two of them in one domain do not fight over ``/clock``.

``live_view:=true`` starts a Foxglove WebSocket server on port 8765: ``foxglove_bridge`` where it
is installed (a stock install with ros-jazzy-foxglove-bridge), else omnibase_bag's ``live_view``.
``robot_state_publisher:=true`` (stock installs) publishes the wheel frames from the simulator's
URDF and joint_states with robot_state_publisher instead of the simulator (``publish_wheel_tf``
off); the URDF is the one the simulator builds from its parameters.

``hardware:=true`` drives a real base that publishes ``joint_states`` (joint_state_broadcaster) and
takes the wheel torques as std_msgs/Float64MultiArray on ``effort_controller/commands`` (an effort
JointGroupEffortController): the controller publishes odom and odom -> base_link from the wheels
and sends arrays (:mod:`omnibase_bringup.hardware`), beside the recorder, the live view and
robot_state_publisher where it is installed (``auto``: each on with ``hardware:=true``), on the
wall clock; no simulator.  The base's geometry (wheel_radius, base_radius, first_wheel_angle,
wheel_axis_directions) goes in ``params_file`` under ``controller``.  ``simulate_hardware:=true``
adds the simulator behind the same interfaces, with the encoders, noise, delay and watchdog of
``config/simulated_hardware.yaml``, its exact odometry on ``ground_truth/odom``, on sim time.
"""
import difflib

import launch.logging
import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare
from omnibase_model import BaseParameters
from omnibase_bringup.hardware import (CONTROLLER_ON_HARDWARE, RECORDER_ON_HARDWARE, SIMULATOR_AS_HARDWARE,
                                       simulated_hardware_file)
from omnibase_ros.contract import CLOCK_TOPIC
from omnibase_ros.unknown_parameters import file_section_applies
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_sim.description import urdf


def _nodes(context, *args, **kwargs):
    namespace = LaunchConfiguration('namespace').perform(context).strip('/')
    hardware = _true(context, 'hardware')
    simulated = not hardware or _true(context, 'simulate_hardware')
    use_sim_time = _chosen(context, 'use_sim_time', simulated)
    extra = LaunchConfiguration('params_file').perform(context)
    strict = _true(context, 'strict_parameters')
    _check_arguments(context, strict)
    common = {'use_sim_time': use_sim_time, 'strict_parameters': strict}
    prefix = {'frame_prefix': namespace + '/'} if namespace else {}  # of the nodes that declare it
    remappings = [(CLOCK_TOPIC, CLOCK_TOPIC.lstrip('/'))] if namespace else []

    def params(package: str, name: str, wiring: dict | None = None, files: tuple = (),
               last: dict | None = None) -> list:
        """The package's defaults, ``files``, the ``wiring``, the user's file, then ``common`` and ``last``."""
        defaults = [FindPackageShare(package).perform(context) + f'/config/{name}.yaml', *files]
        return defaults + [wiring or {}] + ([extra] if extra else []) + [{**common, **(last or {})}]

    simulator_params = params('omnibase_sim', 'simulator', SIMULATOR_AS_HARDWARE if hardware else None,
                              (str(simulated_hardware_file()),) if hardware else (),
                              {**prefix, 'use_sim_time': False})  # it owns /clock
    controller_params = params('omnibase_control', 'controller', CONTROLLER_ON_HARDWARE if hardware else None,
                               last=prefix)
    nodes = []
    if _chosen(context, 'robot_state_publisher', hardware and _installed('robot_state_publisher')):
        files = [entry for entry in (simulator_params if simulated else controller_params) if isinstance(entry, str)]
        description = urdf(_physical_parameters(files, 'simulator' if simulated else 'controller'),
                           prefix.get('frame_prefix', ''))
        simulator_params.append({'publish_wheel_tf': False})
        nodes.append(Node(package='robot_state_publisher', executable='robot_state_publisher',
                          name='robot_state_publisher', namespace=namespace, remappings=remappings,
                          parameters=[{'robot_description': description, 'use_sim_time': use_sim_time}],
                          output='screen'))
    if _chosen(context, 'live_view', hardware):
        if _installed('foxglove_bridge'):
            nodes.append(Node(package='foxglove_bridge', executable='foxglove_bridge', name='foxglove_bridge',
                              namespace=namespace, parameters=[{'port': 8765}], output='screen'))
        else:
            nodes.append(Node(package='omnibase_bag', executable='live_view', name='live_view',
                              namespace=namespace, remappings=remappings,
                              parameters=[{'strict_parameters': strict}], output='screen'))
    recorder_params = params('omnibase_bag', 'recorder', RECORDER_ON_HARDWARE if hardware else None)
    record = _chosen(context, 'record', hardware)
    if extra:  # the nodes that get the user's file
        _check_file(extra, [f'/{namespace}/{name}'.replace('//', '/') for name, on in (
            ('simulator', simulated), ('controller', True), ('recorder', record)) if on], strict)
    return [
        *([Node(package='omnibase_sim', executable='simulator', name='simulator', namespace=namespace,
                parameters=simulator_params, remappings=remappings, output='screen')] if simulated else []),
        Node(package='omnibase_control', executable='controller', name='controller', namespace=namespace,
             parameters=controller_params, remappings=remappings, output='screen'),
        *([Node(package='omnibase_bag', executable='recorder', name='recorder', namespace=namespace,
                parameters=recorder_params + [{'output': LaunchConfiguration('bag').perform(context)}],
                remappings=remappings, output='screen')] if record else []),
        *nodes,
    ]


_LAUNCH_OWN = {'launch-prefix', 'launch-prefix-filter'}
"""What ros2 launch adds to the arguments itself (for --launch-prefix and --launch-prefix-filter)."""


def _check_arguments(context, strict: bool) -> None:
    """Name each ``name:=value`` of the command line (``ros2 launch``'s, in ``context.argv``) that this file
    does not declare, with the closest declared names; with ``strict`` refuse to launch.  (Included from
    another launch file whose own arguments are on the command line: pass ``strict_parameters:=false``.)"""
    declared = [name for name, _, _ in ARGUMENTS]
    given = {argument.partition(':=')[0] for argument in context.argv if ':=' in argument} - _LAUNCH_OWN
    for name in sorted(given - set(declared)):
        close = difflib.get_close_matches(name, declared, n=3, cutoff=0.6)
        line = (f"bringup.launch.py: unknown launch argument '{name}'; "
                + (f"did you mean {' or '.join(close)}?" if close else 'no declared argument is close.'))
        _report(line, strict)


def _report(line: str, strict: bool) -> None:
    """Refuse to launch (strict) or warn, with the line."""
    if strict:
        raise ValueError(line + ' Not launching (strict_parameters).')
    launch.logging.get_logger('bringup.launch.py').warning(line + ' It is ignored.')


def _check_file(path: str, node_names: list, strict: bool) -> None:
    """Name each section of the user's params file that applies to none of ``node_names`` (fully qualified)."""
    for key in yaml.safe_load(open(path)) or {}:
        if not any(file_section_applies(str(key), name) for name in node_names):
            close = difflib.get_close_matches(str(key).split('/')[-1], [name.split('/')[-1] for name in node_names])
            _report(f"bringup.launch.py: params_file {path}: section '{key}' applies to no node of this launch "
                    f"({', '.join(node_names)})" + (f"; did you mean {close[0]}?" if close else ''), strict)


def _true(context, name: str) -> bool:
    return LaunchConfiguration(name).perform(context).lower() == 'true'


def _chosen(context, name: str, auto: bool) -> bool:
    """A true/false/auto argument; ``auto`` is ``auto``."""
    value = LaunchConfiguration(name).perform(context).lower()
    if value not in ('true', 'false', 'auto'):
        raise ValueError(f"launch argument {name}:={value!r}: choose true, false or auto")
    return auto if value == 'auto' else value == 'true'


def _installed(package: str) -> bool:
    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


def _physical_parameters(files: list, node: str) -> BaseParameters:
    """The physical parameters of ``node`` from its parameter files (later files win), as it reads them."""
    names = {spec.name for spec in PHYSICAL_PARAMETERS}
    values = {}
    for path in files:
        for key, section in (yaml.safe_load(open(path)) or {}).items():
            if key.split('/')[-1] in (node, '**'):
                values.update({k: v for k, v in section.get('ros__parameters', {}).items() if k in names})
    return BaseParameters.from_mapping(values)


ARGUMENTS = (
    ('namespace', '', 'namespace of this base'),
    ('use_sim_time', 'auto', 'controller and recorder follow the simulator clock (auto: where a simulator runs)'),
    ('params_file', '', 'extra parameter file applied on top of the package defaults'),
    ('record', 'auto', 'start the MCAP recorder (auto: with hardware:=true)'),
    ('bag', 'omnibase_bag', 'bag directory to record into'),
    ('live_view', 'auto', 'Foxglove WebSocket on port 8765 (foxglove_bridge if installed; auto: with hardware:=true)'),
    ('robot_state_publisher', 'auto', 'wheel frames from robot_state_publisher instead of the simulator '
                                      '(auto: with hardware:=true where it is installed)'),
    ('hardware', 'false', 'drive a real base: joint_states in, Float64MultiArray torques out, odometry from the '
                          'wheels; no simulator'),
    ('simulate_hardware', 'false', 'with hardware:=true, the simulator behind the same interfaces '
                                   '(config/simulated_hardware.yaml)'),
    ('strict_parameters', 'true', "omnibase's nodes refuse to start on a parameter they do not declare, and this "
                                  'launch on an argument it does not declare (false: warnings)'),
)
"""Name, default and description of each launch argument."""


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, default, description in ARGUMENTS),
        OpaqueFunction(function=_nodes),
    ])
