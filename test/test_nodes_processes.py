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
Controller and simulated gantry as two OS processes talking over DDS.

Started as their console scripts would be (``python -m antisway_ros <exe> --ros-args
...``) in the test run's random ROS domain, localhost discovery (see conftest.py).
This process is a third node: it sends the target and watches the true state until
the move has ended at the target, bounded by sim time; then both get SIGINT and must
exit 0 without a traceback.
"""

import math
import signal
import subprocess
import sys
import time

from antisway_ros import interfaces
from antisway_ros.nodes.ros_common import qos_profile
from processes import log_text, start
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
import yaml

TARGET_M = 5.0
MOVE_SIM_TIME_LIMIT_S = 30.0   # from the controller taking the target; the move takes ~7 s
WALL_SAFETY_NET_S = 240.0    # a hung run, not a timing check
EXIT_TIMEOUT_S = 30.0


class Operator(Node):
    """Sends the target; keeps the latest true state and the controller's mode."""

    def __init__(self, context):
        super().__init__('test_operator', context=context)
        self.state, self.mode = None, None
        self.move_started_s = None   # sim time at which the mode first left idle
        self.target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.create_subscription(JointState, interfaces.TRUE_STATE.name, self.on_state,
                                 qos_profile(interfaces.TRUE_STATE.qos))
        self.create_subscription(String, interfaces.CONTROLLER_MODE.name, self.on_mode,
                                 qos_profile(interfaces.CONTROLLER_MODE.qos))

    def on_state(self, msg):
        self.state = msg
        self._note_move_start()

    def on_mode(self, msg):
        self.mode = msg.data
        self._note_move_start()

    def _note_move_start(self):
        # The mode may leave 'idle' before the first true state has arrived: the move's
        # sim time starts with the first state seen after it.
        if (self.move_started_s is None and self.mode not in (None, 'idle')
                and self.state is not None):
            self.move_started_s = self.sim_time_s

    @property
    def sim_time_s(self):
        return (math.nan if self.state is None
                else self.state.header.stamp.sec + self.state.header.stamp.nanosec * 1e-9)

    def arrived(self):
        """Return True once settled: trolley at the target, at rest, load hanging still."""
        if self.state is None or self.mode != 'settled':
            return False
        x, length, theta = self.state.position
        return (abs(x - TARGET_M) < 0.01 and abs(self.state.velocity[0]) < 0.01
                and abs(length * math.sin(theta)) < 0.02)


def test_controller_and_sim_gantry_processes_complete_a_move(tmp_path):
    scenario = tmp_path / 'move.yaml'
    scenario.write_text(yaml.safe_dump({
        'name': 'processes', 'duration_s': MOVE_SIM_TIME_LIMIT_S, 'seed': 2,
        'targets': [{'time_s': 0.0, 'position_m': TARGET_M}],
        'plant': {'cable_length_m': 5.0}}))
    controller_params = tmp_path / 'controller.yaml'
    controller_params.write_text(yaml.safe_dump({'antisway_controller': {'ros__parameters': {
        'use_sim_time': True, 'autostart': True, 'v_max_mps': 1.0, 'rail_max_m': 20.0}}}))

    processes = []
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    operator = Operator(ctx)
    executor.add_node(operator)
    try:
        deadline = time.monotonic() + WALL_SAFETY_NET_S

        def spin_until(condition, what):
            while not condition():
                assert time.monotonic() < deadline, f'safety net: no {what}'
                for process, stderr in processes:
                    assert process.poll() is None, \
                        f'{process.args[3]} exited early:\n{log_text(stderr)}'
                executor.spin_once(timeout_sec=0.1)

        processes.append(start('controller', ['--params-file', str(controller_params)],
                               tmp_path))
        # The gantry starts once the controller is up, so the move is not stuck behind
        # discovery (the bound below counts from the controller taking the target anyway).
        spin_until(lambda: operator.mode == 'idle', 'controller (its latched mode)')
        # The target topic is volatile: sent once the controller listens.
        spin_until(lambda: operator.target_pub.get_subscription_count() > 0, 'target match')
        operator.target_pub.publish(Float64(data=TARGET_M))
        processes.append(start('sim_gantry', [
            '-p', f'scenario:={scenario}', '-p', 'use_sim_clock:=true', '-p', 'lockstep:=true',
            '-p', 'lockstep_timeout_s:=1.0'], tmp_path))

        def arrived_or_out_of_time():
            if operator.move_started_s is not None:
                elapsed = operator.sim_time_s - operator.move_started_s
                assert elapsed < MOVE_SIM_TIME_LIMIT_S, \
                    f'no arrival within {elapsed:g} s of sim time (mode {operator.mode})'
            return operator.arrived()

        spin_until(arrived_or_out_of_time, 'arrival at the target')
        assert operator.move_started_s is not None   # it did move there, from x = 0
    finally:
        codes = []
        # One at a time, as an operator would: two DDS participants tearing down at
        # the same instant is not what this test is about.
        for process, stderr in processes:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
            try:
                codes.append(process.wait(timeout=EXIT_TIMEOUT_S))
            except subprocess.TimeoutExpired:
                process.kill()
                codes.append('hung')
        executor.shutdown()
        operator.destroy_node()
        ctx.try_shutdown()

    for (process, stderr), code in zip(processes, codes):
        text = log_text(stderr)
        stderr.close()
        name = process.args[3]
        assert code == 0, f'{name} exited with {code}:\n{text}'
        assert 'Traceback' not in text, f'{name} printed a traceback:\n{text}'


@pytest.mark.parametrize('executable', ['controller', 'sim_gantry'])
def test_invalid_parameter_exits_with_a_one_line_error(executable, tmp_path):
    name = 'v_max_mps' if executable == 'controller' else 'sensors.rate_hz'
    result = subprocess.run(
        [sys.executable, '-m', 'antisway_ros', executable, '--ros-args', '-p', f'{name}:=0.0'],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=EXIT_TIMEOUT_S * 2)
    assert result.returncode == 2
    assert name in result.stderr and 'Traceback' not in result.stderr
