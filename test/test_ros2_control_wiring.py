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
The controller wired as on a ros2_control crane: JointState in, Float64MultiArray out.

The simulated gantry publishes ``sensor_msgs/JointState`` (as joint_state_broadcaster
does) and takes its velocity from a ``std_msgs/Float64MultiArray`` at a joint index (as
JointGroupVelocityController does); the controller reads the one and writes the other,
in one executor on sim time (lockstep).  The expectation is the plant's own state: the
trolley at the target, the load at rest; and the same move over the four Float64
topics ends at the same place.
"""

import math

from antisway_ros import interfaces
from antisway_ros.nodes.controller import ControllerNode
from antisway_ros.nodes.ros_common import publish_when_matched, qos_profile
from antisway_ros.nodes.sim_gantry import SimGantryNode
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64, Float64MultiArray
import yaml

WALL_LIMIT_S = 300.0  # a safety net against a hung run, not a timing check
TARGET_M = 6.0


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    ctx.try_shutdown()


def run_move(context, tmp_path, wiring):
    path = tmp_path / 'move.yaml'
    path.write_text(yaml.safe_dump({
        'name': 'move', 'duration_s': 20.0, 'seed': 4,
        'targets': [{'time_s': 0.0, 'position_m': TARGET_M}],
        'plant': {'cable_length_m': 6.0}, 'controller': {'v_max_mps': 1.0}}))
    controller_params, gantry_params = wiring
    executor = SingleThreadedExecutor(context=context)
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('autostart', value=True)] + [
        Parameter(k, value=v) for k, v in controller_params.items()])
    arrays = []
    probe = Node('wiring_probe', context=context)
    probe.create_subscription(Float64MultiArray, 'velocity_controller/commands',
                              lambda m: arrays.append(list(m.data)), 10)
    target_pub = probe.create_publisher(Float64, interfaces.TARGET_POSITION.name,
                                        qos_profile(interfaces.TARGET_POSITION.qos))
    publish_when_matched(probe, target_pub, Float64(data=TARGET_M))
    for node in (controller, probe):
        executor.add_node(node)
    deadline = rclpy.clock.Clock().now().nanoseconds * 1e-9 + WALL_LIMIT_S
    while controller.target_position_m != TARGET_M:
        assert rclpy.clock.Clock().now().nanoseconds * 1e-9 < deadline
        executor.spin_once(timeout_sec=0.1)
    sim = SimGantryNode(context=context, parameter_overrides=[
        Parameter('scenario', value=str(path)), Parameter('use_sim_clock', value=True),
        Parameter('lockstep', value=True)] + [
        Parameter(k, value=v) for k, v in gantry_params.items()])
    executor.add_node(sim)
    try:
        while sim.plant.state.t < 14.0:
            assert rclpy.clock.Clock().now().nanoseconds * 1e-9 < deadline, 'hung'
            executor.spin_once(timeout_sec=0.1)
        return sim.plant.state, arrays
    finally:
        executor.shutdown()
        for node in (sim, controller, probe):
            node.destroy_node()


ROS2_CONTROL = (
    {'input': 'joint_state', 'output': 'joint_group_velocity',
     'command_joint_index': 1, 'command_joint_count': 3},
    {'output': 'joint_state', 'input': 'joint_group_velocity', 'trolley_joint_index': 1})


def test_joint_state_in_and_float64_multiarray_out_move_the_simulated_crane(context, tmp_path):
    state, arrays = run_move(context, tmp_path, ROS2_CONTROL)
    assert arrays, 'no Float64MultiArray command was sent'
    assert all(len(a) == 3 for a in arrays)
    assert max(a[1] for a in arrays) > 0.5          # the trolley's velocity at index 1
    assert all(a[0] == 0.0 and a[2] == 0.0 for a in arrays)
    omega = math.sqrt(9.80665 / state.cable_length_m)
    sway_m = state.cable_length_m * math.hypot(state.sway_angle_rad,
                                               state.sway_rate_radps / omega)
    assert state.trolley_position_m == pytest.approx(TARGET_M, abs=0.01)
    assert abs(state.trolley_velocity_mps) < 1e-3 and sway_m < 0.02


def test_the_same_move_over_the_float64_topics_ends_at_the_same_place(context, tmp_path):
    joint, _ = run_move(context, tmp_path, ROS2_CONTROL)
    topics, arrays = run_move(context, tmp_path, ({}, {}))
    assert not arrays
    assert topics.trolley_position_m == pytest.approx(joint.trolley_position_m, abs=0.01)
