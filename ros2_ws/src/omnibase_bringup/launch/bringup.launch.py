"""Bring up one simulated omnibase: simulator, controller and, optionally, the recorder.

    ros2 launch omnibase_bringup bringup.launch.py
    ros2 launch omnibase_bringup bringup.launch.py namespace:=robot1 record:=true bag:=/tmp/run1
    ros2 launch omnibase_bringup bringup.launch.py params_file:=my_base.yaml

``params_file`` (optional) is applied after each package's own ``config/*.yaml`` and may set
parameters of any of the nodes by name (``simulator``, ``controller``, ``recorder``) or with
``/**``.  With a namespace, frames and joint names are prefixed ``<namespace>/`` so that two bases
share one tf tree without clashing, and ``/clock`` becomes ``<namespace>/clock``: each simulated
base keeps its own time, and two of them in one domain do not fight over ``/clock``.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare
from omnibase_ros.contract import CLOCK_TOPIC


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
    return [
        Node(package='omnibase_sim', executable='simulator', name='simulator', namespace=namespace,
             parameters=simulator_params, remappings=remappings, output='screen'),
        Node(package='omnibase_control', executable='controller', name='controller', namespace=namespace,
             parameters=params('omnibase_control', 'controller'), remappings=remappings, output='screen'),
        Node(package='omnibase_bag', executable='recorder', name='recorder', namespace=namespace,
             parameters=params('omnibase_bag', 'recorder') + [{'output': LaunchConfiguration('bag')}],
             remappings=remappings, output='screen', condition=IfCondition(LaunchConfiguration('record'))),
    ]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='', description='namespace of this base'),
        DeclareLaunchArgument('use_sim_time', default_value='true',
                              description='controller and recorder follow the simulator clock'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='extra parameter file applied on top of the package defaults'),
        DeclareLaunchArgument('record', default_value='false', description='start the MCAP recorder'),
        DeclareLaunchArgument('bag', default_value='omnibase_bag', description='bag directory to record into'),
        OpaqueFunction(function=_nodes),
    ])
