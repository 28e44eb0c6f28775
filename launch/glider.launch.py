"""Launch the glider graph (simulator, controller, guidance) for one scenario.

For a full ROS 2 Jazzy install (launch, launch_ros)::

    ros2 launch glider_ros glider.launch.py                       # aligned_3d, wall speed
    ros2 launch glider_ros glider.launch.py scenario:=target_700_100_2d real_time_factor:=10.0
    ros2 launch glider_ros glider.launch.py lockstep:=true real_time_factor:=0.0 namespace:=g2

The nodes get the same parameter files as ``glider-mission`` and ``glider-headless``: the
scenario's vehicle file (its ``scenario.vehicle_file``), then the scenario file.  The mission
starts when a target arrives, e.g.::

    ros2 service call /glider/set_target glider_msgs/srv/SetTarget \\
      "{target: {header: {frame_id: odom_ned}, point: {x: 500.0, y: 60.0, z: 0.0}}}"
"""

from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchContext, LaunchDescription


def _nodes(context: LaunchContext) -> list[Node]:
    config = Path(get_package_share_directory('glider_ros')) / 'config'
    scenario = LaunchConfiguration('scenario').perform(context)
    scenario_file = Path(scenario) if scenario.endswith('.yaml') else (
        config / 'scenarios' / f'{scenario}.yaml')
    doc = yaml.safe_load(scenario_file.read_text())
    (params,) = [body['ros__parameters'] for body in doc.values()]
    vehicle_file = config / params['scenario']['vehicle_file']
    files = [str(vehicle_file), str(scenario_file)]
    namespace = LaunchConfiguration('namespace').perform(context)
    lockstep = LaunchConfiguration('lockstep').perform(context).lower() == 'true'
    rtf = float(LaunchConfiguration('real_time_factor').perform(context))
    common = {'package': 'glider_ros', 'namespace': namespace, 'output': 'screen',
              'emulate_tty': True}
    return [
        Node(executable='simulator', name='simulator', **common,
             parameters=[*files, {'lockstep': lockstep, 'real_time_factor': rtf}]),
        Node(executable='controller', name='controller', **common,
             parameters=[*files, {'lockstep': lockstep, 'use_sim_time': not lockstep}]),
        Node(executable='guidance', name='guidance', **common,
             parameters=[*files, {'lockstep': lockstep, 'use_sim_time': not lockstep}]),
    ]


def generate_launch_description() -> LaunchDescription:
    """Arguments: scenario, namespace, lockstep, real_time_factor."""
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='aligned_3d',
                              description='scenario name (config/scenarios) or YAML file'),
        DeclareLaunchArgument('namespace', default_value='glider',
                              description='namespace of the nodes, topics and service'),
        DeclareLaunchArgument('lockstep', default_value='false',
                              description='true: deterministic lockstep exchange'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='sim s per wall s (lockstep: 0.0 = uncapped)'),
        OpaqueFunction(function=_nodes),
    ])
