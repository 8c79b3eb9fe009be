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
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_sim.description import urdf


def _nodes(context, *args, **kwargs):
    namespace = LaunchConfiguration('namespace').perform(context).strip('/')
    hardware = _true(context, 'hardware')
    simulated = not hardware or _true(context, 'simulate_hardware')
    use_sim_time = _chosen(context, 'use_sim_time', simulated)
    extra = LaunchConfiguration('params_file').perform(context)
    common = {'use_sim_time': use_sim_time}
    remappings = []
    if namespace:
        common['frame_prefix'] = namespace + '/'
        remappings = [(CLOCK_TOPIC, CLOCK_TOPIC.lstrip('/'))]

    def params(package: str, name: str, wiring: dict | None = None, files: tuple = (),
               last: dict | None = None) -> list:
        """The package's defaults, ``files``, the ``wiring``, the user's file, then ``common`` and ``last``."""
        defaults = [FindPackageShare(package).perform(context) + f'/config/{name}.yaml', *files]
        return defaults + [wiring or {}] + ([extra] if extra else []) + [{**common, **(last or {})}]

    simulator_params = params('omnibase_sim', 'simulator', SIMULATOR_AS_HARDWARE if hardware else None,
                              (str(simulated_hardware_file()),) if hardware else (),
                              {'use_sim_time': False})  # it owns /clock
    controller_params = params('omnibase_control', 'controller', CONTROLLER_ON_HARDWARE if hardware else None)
    nodes = []
    if _chosen(context, 'robot_state_publisher', hardware and _installed('robot_state_publisher')):
        files = [entry for entry in (simulator_params if simulated else controller_params) if isinstance(entry, str)]
        description = urdf(_physical_parameters(files, 'simulator' if simulated else 'controller'),
                           common.get('frame_prefix', ''))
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
                              namespace=namespace, remappings=remappings, output='screen'))
    recorder_params = params('omnibase_bag', 'recorder', RECORDER_ON_HARDWARE if hardware else None)
    return [
        *([Node(package='omnibase_sim', executable='simulator', name='simulator', namespace=namespace,
                parameters=simulator_params, remappings=remappings, output='screen')] if simulated else []),
        Node(package='omnibase_control', executable='controller', name='controller', namespace=namespace,
             parameters=controller_params, remappings=remappings, output='screen'),
        *([Node(package='omnibase_bag', executable='recorder', name='recorder', namespace=namespace,
                parameters=recorder_params + [{'output': LaunchConfiguration('bag').perform(context)}],
                remappings=remappings, output='screen')] if _chosen(context, 'record', hardware) else []),
        *nodes,
    ]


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


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='', description='namespace of this base'),
        DeclareLaunchArgument('use_sim_time', default_value='auto',
                              description='controller and recorder follow the simulator clock (auto: where a '
                                          'simulator runs)'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='extra parameter file applied on top of the package defaults'),
        DeclareLaunchArgument('record', default_value='auto',
                              description='start the MCAP recorder (auto: with hardware:=true)'),
        DeclareLaunchArgument('bag', default_value='omnibase_bag', description='bag directory to record into'),
        DeclareLaunchArgument('live_view', default_value='auto',
                              description='Foxglove WebSocket on port 8765 (foxglove_bridge if installed; '
                                          'auto: with hardware:=true)'),
        DeclareLaunchArgument('robot_state_publisher', default_value='auto',
                              description='wheel frames from robot_state_publisher instead of the simulator '
                                          '(auto: with hardware:=true where it is installed)'),
        DeclareLaunchArgument('hardware', default_value='false',
                              description='drive a real base: joint_states in, Float64MultiArray torques out, '
                                          'odometry from the wheels; no simulator'),
        DeclareLaunchArgument('simulate_hardware', default_value='false',
                              description='with hardware:=true, the simulator behind the same interfaces '
                                          '(config/simulated_hardware.yaml)'),
        OpaqueFunction(function=_nodes),
    ])
