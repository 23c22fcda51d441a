"""The node graph (``model_aided_nav.io.graph``) as separate processes (``ros2 launch``).

``ros2 launch model_aided_nav nav.launch.py params_file:=nav.yaml [use_sim_time:=true]
[surge_estimator:=true]`` starts the same nodes as ``nav_bringup`` (one process), each with the
same parameter file. vehicle_model_node is started too; with ``switch.mode`` dvl or none it
only idles. surge_estimator_node (the network, for ``switch.mode`` dl or
``switch.model_source`` dl) only with ``surge_estimator:=true``: it needs a network trained
for the vehicle (``surge_estimator.model``) and stops at start-up, naming the mismatch,
without one.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from model_aided_nav.io.graph import GRAPH


def generate_launch_description():
    """Declare the arguments and one Node per executable of the graph."""
    params = LaunchConfiguration('params_file')
    sim_time = LaunchConfiguration('use_sim_time')

    def node(name, **kwargs):
        return Node(package='model_aided_nav', executable=name, name=name, output='screen',
                    parameters=[params, {'use_sim_time': sim_time}], **kwargs)
    return LaunchDescription([
        DeclareLaunchArgument('params_file', description='navigation parameter file'),
        DeclareLaunchArgument('use_sim_time', default_value='false'),
        DeclareLaunchArgument('surge_estimator', default_value='false',
                              description='start surge_estimator_node (the surge network)'),
        *[node(n.name) for n in GRAPH.values() if n.source != 'dl'],
        *[node(n.name, condition=IfCondition(LaunchConfiguration('surge_estimator')))
          for n in GRAPH.values() if n.source == 'dl'],
    ])
