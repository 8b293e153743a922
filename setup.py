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

from glob import glob

from setuptools import find_packages
from setuptools import setup

package_name = 'antisway_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + package_name + '/config/scenarios', sorted(glob('config/scenarios/*.yaml'))),
        ('share/' + package_name + '/launch', sorted(glob('launch/*.launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='The antisway_ros authors',
    maintainer_email='antisway_ros@example.com',
    description='Time-optimal anti-sway control of a gantry crane for ROS 2.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    # The one list of executables: `ros2 run antisway_ros <name>` finds these in
    # lib/antisway_ros, and `python -m antisway_ros <name>` reads them back from the
    # installed metadata.
    entry_points={
        'console_scripts': [
            'controller = antisway_ros.nodes.controller:main',
            'sim_gantry = antisway_ros.nodes.sim_gantry:main',
            'record = antisway_ros.nodes.recorder:main',
            'replay = antisway_ros.nodes.replay:main',
            'demo = antisway_ros.cli.demo:main',
            'simulate = antisway_ros.cli.simulate:main',
            'analyze = antisway_ros.cli.analyze:main',
            'bench = antisway_ros.cli.bench:main',
        ],
    },
)
