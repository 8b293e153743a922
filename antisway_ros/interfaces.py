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
The ROS interface of antisway_ros, as plain data: topic names, types, units, QoS.

No rclpy import here: the nodes turn these into rclpy QoS profiles, the recorder into
rosbag2 QoS metadata, and the analysis reads bags by these names.  Names are relative,
so ``--ros-args -r __ns:=/crane1`` moves a whole crane.
"""

from dataclasses import dataclass

__all__ = ['QosSpec', 'TopicSpec', 'SENSOR_QOS', 'COMMAND_QOS', 'TARGET_QOS', 'LATCHED_QOS',
           'STATE_QOS',
           'SWAY_ANGLE', 'TROLLEY_VELOCITY', 'TROLLEY_POSITION', 'CABLE_LENGTH',
           'VELOCITY_COMMAND', 'TARGET_POSITION', 'CONTROLLER_STATE', 'CONTROLLER_MODE',
           'DIAGNOSTICS', 'TRUE_STATE', 'MARKERS', 'CLOCK', 'JOINT_STATES',
           'JOINT_GROUP_VELOCITY_COMMAND', 'MEASUREMENT_TOPICS', 'RECORDED_TOPICS']


@dataclass(frozen=True)
class QosSpec:
    """A QoS profile in words: reliability, durability, history depth."""

    reliable: bool
    transient_local: bool
    depth: int


#: High-rate sensor streams: a late sample is worthless, so best effort (ROS sensor data).
SENSOR_QOS = QosSpec(reliable=False, transient_local=False, depth=5)
#: The drive command: every command must arrive, and only the newest matters.
COMMAND_QOS = QosSpec(reliable=True, transient_local=False, depth=1)
#: Motion requests (targets): every one must arrive, but never a stale one: a target
#: latched from before a restart must not start a move, so volatile.
TARGET_QOS = QosSpec(reliable=True, transient_local=False, depth=1)
#: The mode: a late joiner must get the last value (latched).
LATCHED_QOS = QosSpec(reliable=True, transient_local=True, depth=1)
#: Per-cycle internal state, markers and diagnostics: reliable, a short queue.
STATE_QOS = QosSpec(reliable=True, transient_local=False, depth=10)


@dataclass(frozen=True)
class TopicSpec:
    """One topic: relative name, ROS type, unit and sign convention, QoS."""

    name: str
    type: str  # noqa: A003 (the ROS name of the field)
    unit: str
    qos: QosSpec


SWAY_ANGLE = TopicSpec('gantry/sway_angle', 'std_msgs/msg/Float64',
                       'rad, + when the load is displaced toward +x', SENSOR_QOS)
TROLLEY_VELOCITY = TopicSpec('gantry/trolley_velocity', 'std_msgs/msg/Float64', 'm/s, + toward +x',
                             SENSOR_QOS)
TROLLEY_POSITION = TopicSpec('gantry/trolley_position', 'std_msgs/msg/Float64', 'm', SENSOR_QOS)
CABLE_LENGTH = TopicSpec('gantry/cable_length', 'std_msgs/msg/Float64',
                         'm, pivot to load centre of mass', SENSOR_QOS)
VELOCITY_COMMAND = TopicSpec('gantry/velocity_command', 'std_msgs/msg/Float64',
                             'm/s, signed velocity level (0 = stop)', COMMAND_QOS)
TRUE_STATE = TopicSpec('gantry/true_state', 'sensor_msgs/msg/JointState',
                       'simulator ground truth: joints trolley (m, m/s), hoist (m, m/s), '
                       'sway (rad, rad/s)', STATE_QOS)
MARKERS = TopicSpec('gantry/markers', 'visualization_msgs/msg/MarkerArray',
                    'trolley, cable and load in frame "world"', STATE_QOS)
TARGET_POSITION = TopicSpec('antisway/target_position', 'std_msgs/msg/Float64',
                            'm, trolley target on the rail (taken only while the controller is '
                            'active)', TARGET_QOS)
CONTROLLER_STATE = TopicSpec('antisway/state', 'std_msgs/msg/Float64MultiArray',
                             'the decision record of every step, in order: mode_code, psi, phi '
                             '(decision phase point, move frame, dimensionless), '
                             'switch_line_phi, braking_point_m, target_position_m, '
                             'velocity_level_mps, velocity_command_mps, then the stamp of the '
                             'sample decided on, sample_stamp_sec, sample_stamp_nanosec, and '
                             'step_delay_s (step time minus that stamp, s)',
                             STATE_QOS)
CONTROLLER_MODE = TopicSpec('antisway/mode', 'std_msgs/msg/String',
                            'idle, start, cruise, braking, settled, fault', LATCHED_QOS)
DIAGNOSTICS = TopicSpec('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                        'controller status: OK / WARN / ERROR with key values', STATE_QOS)
CLOCK = TopicSpec('/clock', 'rosgraph_msgs/msg/Clock', 's (sim time)',
                  QosSpec(reliable=True, transient_local=False, depth=1))
# The ros2_control convention, the alternative to the four sensor topics and the Float64
# command: joint_state_broadcaster publishes ``joint_states`` (reliable, as it does, so
# that best-effort and reliable subscribers both connect), a JointGroupVelocityController
# named ``velocity_controller`` takes ``velocity_controller/commands``.  Both names are
# defaults of node parameters.
JOINT_STATES = TopicSpec('joint_states', 'sensor_msgs/msg/JointState',
                         'measured: trolley joint (m, m/s), hoist joint (cable length m, '
                         'rate m/s), sway joint (rad, rad/s; NaN = not measured), header '
                         'stamp = instant of the sample', STATE_QOS)
JOINT_GROUP_VELOCITY_COMMAND = TopicSpec(
    'velocity_controller/commands', 'std_msgs/msg/Float64MultiArray',
    'm/s, one velocity per joint of the controller; the trolley at its joint index',
    COMMAND_QOS)

#: The four sensors of the paper's Fig. 3, in the order the controller documents them.
MEASUREMENT_TOPICS = (SWAY_ANGLE, TROLLEY_VELOCITY, TROLLEY_POSITION, CABLE_LENGTH)
#: Everything a run recording holds.
RECORDED_TOPICS = MEASUREMENT_TOPICS + (VELOCITY_COMMAND, TARGET_POSITION, CONTROLLER_STATE,
                                        CONTROLLER_MODE, DIAGNOSTICS, TRUE_STATE, MARKERS)
