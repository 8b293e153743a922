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
Replaying recorded runs: offline through the law, into RunSeries, and by the node.

The recorded run is made here from the core simulator's closed loop (the law against
the plant), taped sample by sample into a bag as the recorder on sim time would write
it: every message stamped with the sample's time.  The simulator's own RunSeries is the
independent expectation for ``run_series``; the law's own commands, as taped, are the
expectation for the offline replay.  Last, a real ROS run (gantry, controller and
recorder nodes on sim time) is read back and checked against the core simulation.
"""

import math
import os
from pathlib import Path
import select
import signal
import subprocess
import sys
import time

from antisway_ros import interfaces
from antisway_ros.bag import BagWriter, read_bag
from antisway_ros.bag.reader import run_series
from antisway_ros.bag.replay_offline import compare_commands, replay_offline
from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.errors import BagError
from antisway_ros.core.law import AntiSwayController
from antisway_ros.core.plant import PlantConfig
from antisway_ros.core.simulator import run_closed_loop
from antisway_ros.decisions import RECORD_FIELDS, state_record
from antisway_ros.nodes.controller import ControllerNode
from antisway_ros.nodes.recorder import RecorderNode
from antisway_ros.nodes.replay import ReplayNode
from antisway_ros.nodes.ros_common import publish_when_matched, qos_profile
from antisway_ros.nodes.sim_gantry import SimGantryNode
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, String

REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG = ControllerConfig()
TARGET = (0.5, 5.0)  # (s, m)
DURATION_S = 9.0


def ns(t_s):
    return round(t_s * 1e9)


class Tape:
    """Wraps the law: every target, sample and output, as a recorder would see them."""

    def __init__(self, law):
        self.law = law
        self.messages = []  # (topic spec, log time ns, rclpy message)
        self.mode = None

    def set_target(self, position_m, t):
        self.messages.append((interfaces.TARGET_POSITION, ns(t), Float64(data=position_m)))
        self.law.set_target(position_m, t)

    def step(self, measurements, t):
        values = (measurements.sway_angle_rad, measurements.trolley_velocity_mps,
                  measurements.trolley_position_m, measurements.cable_length_m)
        for spec, value in zip(interfaces.MEASUREMENT_TOPICS, values):
            self.messages.append((spec, ns(t), Float64(data=float(value))))
        out = self.law.step(measurements, t)
        self.messages.append((interfaces.VELOCITY_COMMAND, ns(t),
                              Float64(data=float(out.velocity_command_mps))))
        # Made on the sample of its own time, as the node stamps a lockstep sample.
        self.messages.append((interfaces.CONTROLLER_STATE, ns(t),
                              Float64MultiArray(data=state_record(out, ns(t), ns(t)))))
        if out.mode.value != self.mode:
            self.mode = out.mode.value
            self.messages.append((interfaces.CONTROLLER_MODE, ns(t), String(data=self.mode)))
        return out

    def on_sample(self, t, state, out):
        msg = JointState(name=['trolley', 'hoist', 'sway'],
                         position=[state.trolley_position_m, state.cable_length_m,
                                   state.sway_angle_rad],
                         velocity=[state.trolley_velocity_mps, state.cable_rate_mps,
                                   state.sway_rate_radps])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns(t), 10**9)
        self.messages.append((interfaces.TRUE_STATE, ns(t), msg))


def write_tape(path, messages, edit=None):
    """Write taped messages into a bag; ``edit(index, spec, msg)`` may replace one."""
    with BagWriter(path) as bag:
        topics = {spec.name: bag.add_topic('/' + spec.name.lstrip('/'), spec.type, spec.qos)
                  for spec in interfaces.RECORDED_TOPICS}
        for index, (spec, t, msg) in enumerate(messages):
            if edit is not None:
                msg = edit(index, spec, msg)
            bag.write(topics[spec.name], serialize_message(msg), t)
    return path


@pytest.fixture(scope='module')
def taped_run():
    tape = Tape(AntiSwayController(CONFIG))
    record = run_closed_loop(PlantConfig(), tape, [TARGET], DURATION_S, seed=3,
                             v_max_mps=CONFIG.v_max_mps, on_sample=tape.on_sample)
    return record, tape.messages


def test_run_series_from_a_bag_equals_the_simulators(taped_run, tmp_path):
    record, messages = taped_run
    expected = record.series
    got = run_series(read_bag(write_tape(tmp_path / 'run', messages)),
                     v_max_mps=CONFIG.v_max_mps, g_mps2=expected.g_mps2)
    np.testing.assert_allclose(got.t, expected.t, rtol=0, atol=1e-9)
    for name in ('trolley_position_m', 'trolley_velocity_mps', 'sway_angle_rad',
                 'sway_rate_radps', 'cable_length_m', 'cable_rate_mps', 'command_mps',
                 'target_position_m', 'psi', 'phi', 'switch_line_phi', 'braking_point_m'):
        np.testing.assert_array_equal(getattr(got, name), getattr(expected, name), err_msg=name)
    assert list(got.mode) == list(expected.mode)


def test_offline_replay_of_an_unchanged_law_reproduces_every_command(taped_run, tmp_path):
    record, messages = taped_run
    report = replay_offline(write_tape(tmp_path / 'run', messages), CONFIG)
    assert report.steps == len(record.series.t)
    assert report.identical, report.summary()
    assert math.isnan(report.first_difference_s)
    # The simulator steps at k * period, the replay at the bag's integer nanoseconds.
    assert report.max_abs_difference_mps < 1e-12


def test_offline_replay_finds_one_changed_command(taped_run, tmp_path):
    record, messages = taped_run
    records = [i for i, (spec, _, _) in enumerate(messages)
               if spec is interfaces.CONTROLLER_STATE]
    changed = records[300]
    field = RECORD_FIELDS.index('velocity_command_mps')

    def edit(index, spec, msg):
        if index != changed:
            return msg
        data = list(msg.data)
        data[field] += 0.25
        return Float64MultiArray(data=data)
    report = replay_offline(write_tape(tmp_path / 'run', messages, edit), CONFIG)
    assert report.difference_count == 1
    assert report.first_difference_s == pytest.approx(record.series.t[300], abs=1e-9)
    assert report.max_abs_difference_mps == pytest.approx(0.25)
    assert 'first at t = 3.000 s' in report.summary()


def test_offline_replay_with_other_parameters_differs_from_the_start_of_the_move(
        taped_run, tmp_path):
    _, messages = taped_run
    slower = CONFIG.replaced(v_max_mps=0.8)
    report = replay_offline(write_tape(tmp_path / 'run', messages), slower)
    assert report.difference_count > 0
    # Nothing can differ before there is a target; the first move command differs.
    assert report.first_difference_s == pytest.approx(TARGET[0], abs=1e-9)
    assert report.max_abs_difference_mps >= 0.2 - 1e-9


def test_offline_replay_steps_exactly_the_recorded_decisions(taped_run, tmp_path):
    """A sample the controller did not decide on is not stepped, whatever readings came."""
    record, messages = taped_run
    records = [i for i, (spec, _, _) in enumerate(messages)
               if spec is interfaces.CONTROLLER_STATE]
    undecided = records[100]
    kept = messages[:undecided] + messages[undecided + 1:]
    report = replay_offline(write_tape(tmp_path / 'run', kept), CONFIG)
    assert report.steps == len(record.series.t) - 1
    np.testing.assert_allclose(report.time_s[99:101], record.series.t[[99, 101]], rtol=0,
                               atol=1e-12)
    # The law never stepped sample 100; from there on it may legitimately differ.
    assert np.array_equal(report.replayed_mps[:100], report.recorded_mps[:100])
    assert report.missing_recorded == 0


# -- the replay node -------------------------------------------------------------------

@pytest.fixture
def ros():
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node
    yield context, executor, add
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    context.try_shutdown()


def replay_node(context, **parameters):
    return ReplayNode(context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in parameters.items()])


def test_sim_time_lockstep_replay_to_the_controller_node_gets_the_recorded_commands(
        ros, taped_run, tmp_path):
    _, messages = taped_run
    context, executor, add = ros
    bag = write_tape(tmp_path / 'run', messages)
    add(ControllerNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('autostart', value=True)]))
    replay = add(replay_node(context, bag=str(bag), publish_clock=True,
                             record_commands=str(tmp_path / 'commands')))
    executor.spin_until_future_complete(replay.finished, timeout_sec=120.0)
    assert replay.finished.done()
    replay.close()
    report = compare_commands(bag, tmp_path / 'commands')
    assert replay.lockstep_timeouts == 0
    assert report.identical, report.summary()


def short_bag(tmp_path, messages, samples):
    end_ns = samples * 10_000_000
    return write_tape(tmp_path / 'short', [m for m in messages if m[1] < end_ns])


def test_wall_time_replay_publishes_every_recorded_message_in_order(ros, taped_run, tmp_path):
    _, messages = taped_run
    context, executor, add = ros
    bag = short_bag(tmp_path, messages, 20)
    listener = add(rclpy.create_node('test_listener', context=context))
    heard = []
    for spec in interfaces.MEASUREMENT_TOPICS:
        listener.create_subscription(Float64, spec.name,
                                     lambda msg, spec=spec: heard.append((spec, msg.data)),
                                     qos_profile(spec.qos))
    replay = replay_node(context, bag=str(bag), rate=4.0)
    for spec in interfaces.MEASUREMENT_TOPICS:  # do not start before the listener hears
        publisher = replay._publishers_by_topic[spec.name]
        while publisher.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.05)
    add(replay)
    executor.spin_until_future_complete(replay.finished, timeout_sec=30.0)
    assert replay.finished.done()
    expected = [(spec, msg.data) for spec, t, msg in messages
                if spec in interfaces.MEASUREMENT_TOPICS and t < 20 * 10_000_000]
    give_up = time.monotonic() + 10.0  # the last sample may still be on its way
    while len(heard) < len(expected) and time.monotonic() < give_up:
        executor.spin_once(timeout_sec=0.05)
    assert heard == expected


def test_lockstep_goes_on_after_the_timeout_without_a_controller(ros, taped_run, tmp_path):
    _, messages = taped_run
    context, executor, add = ros
    replay = add(replay_node(context, bag=str(short_bag(tmp_path, messages, 10)),
                             publish_clock=True, lockstep_timeout_s=0.01))
    executor.spin_until_future_complete(replay.finished, timeout_sec=30.0)
    assert replay.finished.done()
    assert replay.lockstep_timeouts == 10
    assert replay.published_steps == 10


def test_a_missing_bag_is_refused_in_one_line(ros, tmp_path):
    context, _, _ = ros
    with pytest.raises(BagError, match='no such bag'):
        replay_node(context, bag=str(tmp_path / 'nope'))
    done = subprocess.run([sys.executable, '-m', 'antisway_ros.nodes.replay',
                           str(tmp_path / 'nope')], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().count('\n') == 0 and 'no such bag' in done.stderr
    help_run = subprocess.run([sys.executable, '-m', 'antisway_ros.nodes.replay', '--help'],
                              cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
    assert help_run.returncode == 0
    assert 'usage: ros2 run antisway_ros replay BAG' in help_run.stdout


def test_a_recorded_ros_run_reads_back_as_the_core_simulation_and_replays_identically(
        ros, tmp_path):
    """Gantry, controller and recorder nodes on sim time against the core closed loop."""
    context, executor, add = ros
    sim_time = Parameter('use_sim_time', value=True)
    recorder = add(RecorderNode(context=context, parameter_overrides=[
        Parameter('output_dir', value=str(tmp_path)), Parameter('bag_name', value='run'),
        sim_time]))
    controller = add(ControllerNode(context=context, parameter_overrides=[
        sim_time, Parameter('autostart', value=True)]))
    user = add(rclpy.create_node('test_user', context=context))
    target = user.create_publisher(Float64, interfaces.TARGET_POSITION.name,
                                   qos_profile(interfaces.TARGET_POSITION.qos))
    # The target topic is volatile: sent once matched, taken before the first sample.
    publish_when_matched(user, target, Float64(data=5.0))
    give_up = time.monotonic() + 120.0
    while controller.target_position_m != 5.0:
        assert time.monotonic() < give_up, 'the controller did not take the target'
        executor.spin_once(timeout_sec=0.1)
    add(SimGantryNode(context=context, parameter_overrides=[
        Parameter('use_sim_clock', value=True)]))
    while recorder.get_clock().now().nanoseconds < ns(DURATION_S):
        assert time.monotonic() < give_up, 'the simulated run did not advance'
        executor.spin_once(timeout_sec=0.1)
    recorder.close()

    series = run_series(read_bag(tmp_path / 'run'), v_max_mps=CONFIG.v_max_mps)
    expected = run_closed_loop(PlantConfig(), AntiSwayController(CONFIG), [(0.0, 5.0)],
                               series.t[-1], seed=0, v_max_mps=CONFIG.v_max_mps).series
    assert len(series.t) == len(expected.t)
    for name in ('t', 'trolley_position_m', 'sway_angle_rad', 'cable_length_m',
                 'command_mps', 'target_position_m'):
        np.testing.assert_allclose(getattr(series, name), getattr(expected, name),
                                   rtol=0, atol=1e-9, err_msg=name)
    assert list(series.mode) == list(expected.mode)
    report = replay_offline(tmp_path / 'run', CONFIG)
    assert report.identical, report.summary()


def test_ctrl_c_stops_a_replay_cleanly_and_closes_its_command_bag(taped_run, tmp_path):
    _, messages = taped_run
    bag = short_bag(tmp_path, messages, 20)
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT), PYTHONUNBUFFERED='1')
    # At a thousandth of the speed the replay is still running when it is interrupted.
    proc = subprocess.Popen(
        [sys.executable, '-m', 'antisway_ros.nodes.replay', str(bag), '--ros-args',
         '-p', 'rate:=0.001', '-p', f'record_commands:={tmp_path / "commands"}'],
        cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        log = []
        give_up = time.monotonic() + 60.0
        while not any('replaying' in line for line in log):
            assert time.monotonic() < give_up and proc.poll() is None, ''.join(log)
            if select.select([proc.stdout], [], [], 0.1)[0]:
                log.append(proc.stdout.readline())
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0
    assert 'Traceback' not in ''.join(log) + rest
    assert read_bag(tmp_path / 'commands', [interfaces.VELOCITY_COMMAND])[
        interfaces.VELOCITY_COMMAND] == []
