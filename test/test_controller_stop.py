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
Stopping a moving crane: deactivate, ~/stop and ~/emergency_stop against the simulated gantry.

Controller and sim_gantry (lockstep, sim time) in one executor; the test node is the
operator.  A controlled stop (deactivate, ~/stop) must brake the load to rest without
sway; the emergency stop (0 at once) is the contrast: the drive stops in a third of a
second and the load swings on by about v / omega (1 m/s over 0.99 rad/s here), so the
sway measure below can tell the two apart.
"""

import math
import time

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
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

TARGET_M = 20.0
G = 9.80665
SAFETY_NET_S = 300.0     # a hung run, not a timing check


class Operator(Node):
    """Sends the target, calls the services, keeps the true state and the commands."""

    def __init__(self, context):
        super().__init__('operator', context=context)
        self.state, self.commands = None, []
        self.target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.create_subscription(JointState, interfaces.TRUE_STATE.name, self.on_state,
                                 qos_profile(interfaces.TRUE_STATE.qos))
        self.create_subscription(Float64, interfaces.VELOCITY_COMMAND.name,
                                 lambda m: self.commands.append(m.data),
                                 qos_profile(interfaces.VELOCITY_COMMAND.qos))

    def on_state(self, msg):
        self.state = msg

    @property
    def t(self):
        stamp = self.state.header.stamp
        return stamp.sec + stamp.nanosec * 1e-9

    @property
    def velocity_mps(self):
        return self.state.velocity[0]

    @property
    def sway_m(self):
        """Sway amplitude of the load, m: L * sqrt(theta^2 + (theta_dot / omega)^2)."""
        length, theta = self.state.position[1], self.state.position[2]
        omega = math.sqrt(G / length)
        return length * math.hypot(theta, self.state.velocity[2] / omega)


@pytest.mark.parametrize('how, controlled', [
    ('deactivate', True), ('stop', True), ('emergency_stop', False)])
def test_stopping_mid_move(how, controlled):
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []
    deadline = time.monotonic() + SAFETY_NET_S

    def spin_until(condition, what):
        while not condition():
            assert time.monotonic() < deadline, f'safety net: no {what}'
            executor.spin_once(timeout_sec=0.1)

    try:
        controller = ControllerNode(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('autostart', value=True),
            Parameter('rail_max_m', value=40.0)])
        operator = Operator(ctx)
        nodes += [controller, operator]
        for node in nodes:
            executor.add_node(node)
        publish_when_matched(operator, operator.target_pub, Float64(data=TARGET_M))
        spin_until(lambda: controller.target_position_m == TARGET_M, 'target taken')
        gantry = SimGantryNode(context=ctx, parameter_overrides=[
            Parameter('use_sim_clock', value=True), Parameter('lockstep', value=True),
            Parameter('lockstep_timeout_s', value=0.02)])
        nodes.append(gantry)
        executor.add_node(gantry)
        # Stopped while cruising at 1 m/s, the load hanging still.
        spin_until(lambda: operator.state is not None and controller.mode == 'cruise'
                   and operator.t > 3.0, 'cruise')
        assert operator.t < 10.0 and operator.velocity_mps > 0.99
        stopped_at = operator.state.position[0]
        if how == 'deactivate':
            controller.trigger_deactivate()
            assert not controller.active
        else:
            client = operator.create_client(Trigger, f'antisway_controller/{how}')
            future = client.call_async(Trigger.Request())
            spin_until(future.done, f'{how} answer')
            assert future.result().success, future.result().message
        t_stop = operator.t
        # Long enough for a braking (about a pendulum period, 6.3 s) and to see the swing.
        spin_until(lambda: operator.t > t_stop + 8.0, '8 s after the stop')
        assert abs(operator.velocity_mps) < 1e-3
        assert operator.commands[-1] == 0.0
        # Not on to the target: the stop dropped it.
        assert operator.state.position[0] < TARGET_M - 5.0
        assert operator.state.position[0] > stopped_at
        if controlled:
            assert operator.sway_m < 0.1, operator.sway_m
        else:
            assert operator.sway_m > 0.3, operator.sway_m
        if how == 'deactivate':
            # Done braking: nothing commanded any more, the mode back to idle.
            count = len(operator.commands)
            spin_until(lambda: operator.t > t_stop + 9.0, 'a second more')
            assert len(operator.commands) == count and controller.mode == 'idle'
    finally:
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        ctx.try_shutdown()
