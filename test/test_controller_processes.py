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
The controller's exits and start-up errors, as OS processes (console scripts over DDS).

* SIGINT / SIGTERM of a moving controller: its last command is 0 and its mode idle.
* SIGKILL of a moving controller (no last word possible): the simulated gantry's
  ``command_timeout_s`` brings the trolley to rest.
* Start-up errors of every executable exit 2 with rclpy's message (file and line).

Real time (the signals come from outside; nothing here measures time: the waits are
bounded by a safety net only).
"""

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
from std_msgs.msg import Float64, String
import yaml

REST = (0.0, 0.0, 0.0, 10.0)     # sway rad, velocity m/s, position m, cable m
SAFETY_NET_S = 60.0              # a hung run, not a timing check
EXIT_TIMEOUT_S = 30.0
# Real time on a shared machine: a publisher process can stall for a good part of a
# second, and a CI machine at half this one's speed saw a 0.2 s staleness fault latch
# before the target came.  These tests are about exits, so the staleness limit is the
# largest the parameter allows, far above any stall.
CONTROLLER_ARGS = ['-p', 'autostart:=true', '-p', 'measurement_timeout_s:=10.0']


class Observer(Node):
    """Sends the target, optionally plays the sensors, records commands and modes."""

    def __init__(self, context, *, sensors: bool):
        super().__init__('test_observer', context=context)
        self.commands, self.modes, self.velocities = [], [], []
        self.target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.create_subscription(Float64, interfaces.VELOCITY_COMMAND.name,
                                 lambda m: self.commands.append(m.data),
                                 qos_profile(interfaces.VELOCITY_COMMAND.qos))
        self.create_subscription(String, interfaces.CONTROLLER_MODE.name,
                                 lambda m: self.modes.append(m.data),
                                 qos_profile(interfaces.CONTROLLER_MODE.qos))
        self.create_subscription(Float64, interfaces.TROLLEY_VELOCITY.name,
                                 lambda m: self.velocities.append(m.data),
                                 qos_profile(interfaces.TROLLEY_VELOCITY.qos))
        if sensors:
            # A crane at rest, at 100 Hz of wall time: enough for the law to move.
            self.reading_pubs = [self.create_publisher(Float64, t.name, qos_profile(t.qos))
                                 for t in interfaces.MEASUREMENT_TOPICS]
            self.create_timer(0.01, self.publish_rest)

    def publish_rest(self):
        for pub, value in zip(self.reading_pubs, REST):
            pub.publish(Float64(data=value))


@pytest.fixture
def observed(tmp_path):
    """Yield a function starting processes and an Observer; everything stopped after."""
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    processes, nodes = [], []
    deadline = time.monotonic() + SAFETY_NET_S

    def spin_until(condition, what):
        while not condition():
            assert time.monotonic() < deadline, f'safety net: no {what}; logs:\n' + '\n'.join(
                log_text(stderr) for _, stderr in processes)
            executor.spin_once(timeout_sec=0.05)

    def setup(*, sensors):
        observer = Observer(ctx, sensors=sensors)
        nodes.append(observer)
        executor.add_node(observer)
        return observer, spin_until

    def launch(executable, ros_args):
        entry = start(executable, ros_args, tmp_path)
        processes.append(entry)
        return entry

    yield setup, launch
    for process, stderr in processes:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=EXIT_TIMEOUT_S)
        stderr.close()
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    ctx.try_shutdown()


def send_target(observer, spin_until, position_m):
    spin_until(lambda: observer.target_pub.get_subscription_count() > 0, 'target subscriber')
    observer.target_pub.publish(Float64(data=position_m))


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_leaves_a_stopped_drive(observed, signum):
    setup, launch = observed
    observer, spin_until = setup(sensors=True)
    process, stderr = launch('controller', CONTROLLER_ARGS)
    send_target(observer, spin_until, 20.0)
    # A 20 m move from rest starts at +Vmax.
    spin_until(lambda: observer.commands and observer.commands[-1] > 0.5, 'move')
    # The mode topic is matched on its own: a signal sent before it is would leave its
    # last word for a subscriber the dead process never met.
    spin_until(lambda: observer.modes and observer.modes[-1] != 'idle', 'moving mode')
    process.send_signal(signum)
    assert process.wait(timeout=EXIT_TIMEOUT_S) == 0, log_text(stderr)
    spin_until(lambda: observer.commands[-1] == 0.0, 'stop command')
    spin_until(lambda: observer.modes[-1] == 'idle', 'idle mode')
    assert 'Traceback' not in log_text(stderr)


def test_sigkill_of_the_controller_mid_move_stops_the_trolley(observed):
    setup, launch = observed
    observer, spin_until = setup(sensors=False)
    # The simulated gantry in real time with its default command timeout.
    gantry, gantry_log = launch('sim_gantry', [])
    controller, _ = launch('controller', CONTROLLER_ARGS)
    send_target(observer, spin_until, 20.0)
    spin_until(lambda: observer.velocities and observer.velocities[-1] > 0.5, 'move')
    controller.send_signal(signal.SIGKILL)
    controller.wait(timeout=EXIT_TIMEOUT_S)
    assert observer.commands[-1] > 0.5     # the drive holds a running command
    count = len(observer.velocities)
    spin_until(lambda: len(observer.velocities) > count + 10
               and max(abs(v) for v in observer.velocities[-10:]) < 0.01, 'trolley at rest')
    assert 'command_timeout_s' in log_text(gantry_log)
    assert gantry.poll() is None


BAD_FILES = {
    'yaml_error': ('a: [1,\n', 'line'),
    'a_list': ('- 1\n- 2\n', 'line'),
}


@pytest.mark.parametrize('executable', ['controller', 'sim_gantry', 'record', 'replay', 'demo'])
@pytest.mark.parametrize('problem', ['yaml_error', 'a_list', 'missing_file', 'unknown_flag'])
def test_bad_start_up_arguments_exit_non_zero_with_rclpys_message(tmp_path, executable,
                                                                  problem):
    path = tmp_path / 'params.yaml'
    if problem in BAD_FILES:
        path.write_text(BAD_FILES[problem][0])
    ros_args = ['--bogus-flag'] if problem == 'unknown_flag' else ['--params-file', str(path)]
    pre = [str(tmp_path / 'no_bag')] if executable == 'replay' else []
    result = subprocess.run(
        [sys.executable, '-m', 'antisway_ros', executable, *pre, '--ros-args', *ros_args],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=EXIT_TIMEOUT_S * 2)
    assert result.returncode == 2, result.stderr
    assert 'Traceback' not in result.stderr
    if problem == 'unknown_flag':
        assert '--bogus-flag' in result.stderr
    else:
        assert str(path) in result.stderr
    if problem in BAD_FILES:
        assert BAD_FILES[problem][1] in result.stderr


@pytest.mark.parametrize('executable, node', [('controller', 'antisway_controller'),
                                              ('sim_gantry', 'sim_gantry')])
def test_an_unknown_parameter_name_in_a_file_is_an_error_naming_it(tmp_path, executable, node):
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'vmax_mps': 0.7}}}))
    result = subprocess.run(
        [sys.executable, '-m', 'antisway_ros', executable, '--ros-args', '--params-file',
         str(path)],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=EXIT_TIMEOUT_S * 2)
    assert result.returncode == 2, result.stderr
    assert 'vmax_mps' in result.stderr and node in result.stderr
