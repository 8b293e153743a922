# Copyright 2026 The antisway_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""
The anti-sway controller alone, for a real crane: a parameter file and a namespace.

``ros2 launch antisway_ros controller.launch.py params_file:=my_crane.yaml
namespace:=crane1`` (``--show-args`` lists the arguments).  The controller waits
unconfigured until it is told to move on (``ros2 lifecycle set``), unless
``autostart:=true``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'antisway_ros'
BOOLEAN = ['true', 'false']


def generate_launch_description():
    """Return the launch description of the controller node."""
    share = get_package_share_directory(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(share, 'config', 'controller.yaml'),
                              description='Parameter file of the controller'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='Namespace of the crane the controller drives'),
        DeclareLaunchArgument('autostart', default_value='false', choices=BOOLEAN,
                              description='Configure and activate at start-up; false = wait '
                              'for the lifecycle transitions'),
        DeclareLaunchArgument('use_sim_time', default_value='false', choices=BOOLEAN,
                              description='Take the time from /clock'),
        Node(package=PACKAGE, executable='controller', name='antisway_controller',
             namespace=LaunchConfiguration('namespace'), output='screen',
             parameters=[LaunchConfiguration('params_file'), {
                 'autostart': ParameterValue(LaunchConfiguration('autostart'),
                                             value_type=bool),
                 'use_sim_time': ParameterValue(LaunchConfiguration('use_sim_time'),
                                                value_type=bool),
             }]),
    ])
