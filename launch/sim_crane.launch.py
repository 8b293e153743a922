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
The simulated crane: the simulated gantry, the anti-sway controller and the recorder.

``ros2 launch antisway_ros sim_crane.launch.py`` (``--show-args`` lists the arguments).
The controller configures and activates itself (``autostart``), so a target on
``antisway/target_position`` starts a move; the recorder writes one bag of the run to
``output_dir``.  ``use_sim_clock:=true`` runs on the gantry's simulated time, paced at
``real_time_factor`` (every node then takes ``/clock``).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'antisway_ros'
BOOLEAN = ['true', 'false']


def generate_launch_description():
    """Return the launch description of the simulated crane."""
    share = get_package_share_directory(PACKAGE)
    namespace = LaunchConfiguration('namespace')
    # Typed: a launch argument is text, and the nodes' parameters are typed.
    sim_time = ParameterValue(LaunchConfiguration('use_sim_clock'), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='Namespace of the crane (several cranes: one each)'),
        DeclareLaunchArgument('use_sim_clock', default_value='false', choices=BOOLEAN,
                              description='Run on the simulated time the gantry publishes '
                              'on /clock; false = real time'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='With use_sim_clock: simulated seconds per wall '
                              'second'),
        DeclareLaunchArgument('scenario', default_value='',
                              description="Scenario file for the gantry's plant ('' = the "
                              'parameters of sim_params_file)'),
        DeclareLaunchArgument('sim_params_file',
                              default_value=os.path.join(share, 'config', 'sim_gantry.yaml'),
                              description='Parameter file of the simulated gantry'),
        DeclareLaunchArgument('controller_params_file',
                              default_value=os.path.join(share, 'config', 'controller.yaml'),
                              description='Parameter file of the controller'),
        DeclareLaunchArgument('record', default_value='true', choices=BOOLEAN,
                              description='Record the run into a bag'),
        DeclareLaunchArgument('output_dir', default_value='bags',
                              description='Folder the recorder creates its bag in'),
        Node(package=PACKAGE, executable='sim_gantry', name='sim_gantry',
             namespace=namespace, output='screen',
             parameters=[LaunchConfiguration('sim_params_file'), {
                 'use_sim_clock': sim_time,
                 # Paced, not lockstep: the controller steps on its own clock.
                 'lockstep': False,
                 'real_time_factor': ParameterValue(LaunchConfiguration('real_time_factor'),
                                                    value_type=float),
                 'scenario': ParameterValue(LaunchConfiguration('scenario'), value_type=str),
             }]),
        Node(package=PACKAGE, executable='controller', name='antisway_controller',
             namespace=namespace, output='screen',
             parameters=[LaunchConfiguration('controller_params_file'), {
                 'autostart': True,
                 'use_sim_time': sim_time,
             }]),
        Node(package=PACKAGE, executable='record', name='antisway_recorder',
             namespace=namespace, output='screen',
             condition=IfCondition(LaunchConfiguration('record')),
             parameters=[{
                 'output_dir': ParameterValue(LaunchConfiguration('output_dir'),
                                              value_type=str),
                 'use_sim_time': sim_time,
             }]),
    ])
