"""Bring up one simulated omnibase: simulator, controller and, optionally, the recorder.

    ros2 launch omnibase_bringup bringup.launch.py
    ros2 launch omnibase_bringup bringup.launch.py namespace:=robot1 record:=true bag:=/tmp/run1
    ros2 launch omnibase_bringup bringup.launch.py params_file:=my_base.yaml
    ros2 launch omnibase_bringup bringup.launch.py live_view:=true robot_state_publisher:=true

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
"""
import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare
from omnibase_model import BaseParameters
from omnibase_ros.contract import CLOCK_TOPIC
from omnibase_ros.physical_parameters import PHYSICAL_PARAMETERS
from omnibase_sim.description import urdf


def _nodes(context, *args, **kwargs):
    namespace = LaunchConfiguration('namespace').perform(context).strip('/')
    use_sim_time = LaunchConfiguration('use_sim_time').perform(context).lower() == 'true'
    extra = LaunchConfiguration('params_file').perform(context)
    common = {'use_sim_time': use_sim_time}
    remappings = []
    if namespace:
        common['frame_prefix'] = namespace + '/'
        remappings = [(CLOCK_TOPIC, CLOCK_TOPIC.lstrip('/'))]

    def params(package: str, name: str) -> list:
        files = [FindPackageShare(package).perform(context) + f'/config/{name}.yaml']
        return files + ([extra] if extra else []) + [common]

    simulator_params = params('omnibase_sim', 'simulator')
    simulator_params[-1] = {**common, 'use_sim_time': False}  # the simulator owns /clock
    nodes = []
    if _true(context, 'robot_state_publisher'):
        files = [entry for entry in simulator_params if isinstance(entry, str)]
        description = urdf(_physical_parameters(files), common.get('frame_prefix', ''))
        simulator_params.append({'publish_wheel_tf': False})
        nodes.append(Node(package='robot_state_publisher', executable='robot_state_publisher',
                          name='robot_state_publisher', namespace=namespace, remappings=remappings,
                          parameters=[{'robot_description': description, 'use_sim_time': use_sim_time}],
                          output='screen'))
    if _true(context, 'live_view'):
        if _installed('foxglove_bridge'):
            nodes.append(Node(package='foxglove_bridge', executable='foxglove_bridge', name='foxglove_bridge',
                              namespace=namespace, parameters=[{'port': 8765}], output='screen'))
        else:
            nodes.append(Node(package='omnibase_bag', executable='live_view', name='live_view',
                              namespace=namespace, remappings=remappings, output='screen'))
    return [
        Node(package='omnibase_sim', executable='simulator', name='simulator', namespace=namespace,
             parameters=simulator_params, remappings=remappings, output='screen'),
        Node(package='omnibase_control', executable='controller', name='controller', namespace=namespace,
             parameters=params('omnibase_control', 'controller'), remappings=remappings, output='screen'),
        Node(package='omnibase_bag', executable='recorder', name='recorder', namespace=namespace,
             parameters=params('omnibase_bag', 'recorder') + [{'output': LaunchConfiguration('bag')}],
             remappings=remappings, output='screen', condition=IfCondition(LaunchConfiguration('record'))),
        *nodes,
    ]


def _true(context, name: str) -> bool:
    return LaunchConfiguration(name).perform(context).lower() == 'true'


def _installed(package: str) -> bool:
    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


def _physical_parameters(files: list) -> BaseParameters:
    """The simulator's physical parameters from its parameter files (later files win), as it reads them."""
    names = {spec.name for spec in PHYSICAL_PARAMETERS}
    values = {}
    for path in files:
        for key, section in (yaml.safe_load(open(path)) or {}).items():
            if key.split('/')[-1] in ('simulator', '**'):
                values.update({k: v for k, v in section.get('ros__parameters', {}).items() if k in names})
    return BaseParameters.from_mapping(values)


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='', description='namespace of this base'),
        DeclareLaunchArgument('use_sim_time', default_value='true',
                              description='controller and recorder follow the simulator clock'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='extra parameter file applied on top of the package defaults'),
        DeclareLaunchArgument('record', default_value='false', description='start the MCAP recorder'),
        DeclareLaunchArgument('bag', default_value='omnibase_bag', description='bag directory to record into'),
        DeclareLaunchArgument('live_view', default_value='false',
                              description='Foxglove WebSocket on port 8765 (foxglove_bridge if installed)'),
        DeclareLaunchArgument('robot_state_publisher', default_value='false',
                              description='wheel frames from robot_state_publisher instead of the simulator'),
        OpaqueFunction(function=_nodes),
    ])
