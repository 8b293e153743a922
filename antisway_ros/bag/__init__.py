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
Run recordings: rosbag2 bags with MCAP storage, written and read without ROS.

``BagWriter`` writes raw CDR messages, ``read_bag`` reads them back by the topic names
of ``antisway_ros.interfaces``, ``repair_bag`` rebuilds a bag whose recorder was killed,
``run_series`` turns a recorded run into the core's RunSeries, ``replay_offline`` runs
its measurements through a fresh control law and ``compare_commands`` checks the
commands a controller sent back during a replay.
"""

from .reader import BagTopic, read_bag, RecordedBag, resolve_topic, run_series, RUN_TOPICS
from .replay_offline import compare_commands, replay_offline, REPLAY_TOPICS, ReplayReport
from .writer import BagWriter, repair_bag, rosbag_qos

__all__ = ['BagTopic', 'BagWriter', 'RecordedBag', 'ReplayReport', 'REPLAY_TOPICS',
           'RUN_TOPICS', 'compare_commands', 'read_bag', 'repair_bag', 'replay_offline',
           'resolve_topic', 'rosbag_qos', 'run_series']
