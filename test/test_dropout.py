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
Sensor dropouts: the plant's silent angle sensor, in the core and on ROS.

Expectations come from the dropout's own numbers (which samples it covers), the
``measurement_timeout_s`` of the law's sample gate, kinematics of an
ideal drive, and a plant without the dropout drawing the same noise.
"""

import math
import time

from antisway_ros import interfaces
from antisway_ros.cli.demo import run_in_process
from antisway_ros.core.config import CONTROLLER_PARAMETERS
from antisway_ros.core.errors import ParameterError, ScenarioError
from antisway_ros.core.law import Mode
from antisway_ros.core.plant import Dropout, GantryPlant, PlantConfig
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_scenario
from antisway_ros.nodes.ros_common import qos_profile
from antisway_ros.nodes.sim_gantry import SimGantryNode
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
import yaml

PERIOD_S = 0.01
SAFETY_NET_S = 60.0  # wall time against a hung run, not a timing check
MEASUREMENT_TIMEOUT_S = next(p.default for p in CONTROLLER_PARAMETERS
                             if p.name == 'measurement_timeout_s')


def sample_times(n, period=PERIOD_S):
    return [k * period for k in range(n)]


# -- the plant ---------------------------------------------------------------------------

def test_the_angle_is_nan_exactly_during_the_dropout_and_nothing_else_changes():
    dropout = Dropout(start_s=0.05, duration_s=0.03)   # covers the samples at 0.05 .. 0.07
    quiet = GantryPlant(PlantConfig(), seed=11)
    silent = GantryPlant(PlantConfig(dropouts=(dropout, Dropout(0.09, 0.0))), seed=11)
    for k in range(12):
        a, b = quiet.measure(), silent.measure()
        if k in (5, 6, 7):
            assert math.isnan(b.sway_angle_rad), k
        else:
            assert b.sway_angle_rad == a.sway_angle_rad, k   # a zero-length dropout too
        assert (b.trolley_velocity_mps, b.trolley_position_m, b.cable_length_m) == \
            (a.trolley_velocity_mps, a.trolley_position_m, a.cable_length_m)
        quiet.advance(0.5, PERIOD_S)
        silent.advance(0.5, PERIOD_S)
    assert silent.state == quiet.state   # the dynamics never see the sensor


@pytest.mark.parametrize('dropout', [Dropout(1.0, -0.5), Dropout(math.nan, 1.0),
                                     Dropout(1.0, math.inf)])
def test_an_invalid_dropout_is_refused_naming_it(dropout):
    with pytest.raises(ParameterError, match=r'dropouts\[1\].*duration_s >= 0'):
        PlantConfig(dropouts=(Dropout(0.0, 1.0), dropout))


BASE = {'targets': [{'time_s': 0.0, 'position_m': 5.0}]}


def test_a_scenario_file_gives_the_plant_its_dropouts():
    scenario = Scenario.from_dict({**BASE, 'plant': {'dropouts': [
        {'start_s': 2.0, 'duration_s': 0.5}, {'start_s': 4, 'duration_s': 0}]}})
    assert scenario.plant.dropouts == (Dropout(2.0, 0.5), Dropout(4.0, 0.0))


@pytest.mark.parametrize('dropouts, match', [
    ([{'start_s': 1.0}], r'plant.dropouts\[0\] needs duration_s'),
    ([{'start_s': 1.0, 'duration_s': 1.0}, {'start_s': 2.0, 'duration_s': -1.0}],
     r'plant.dropouts\[1\].duration_s .*outside \[0, '),
    ([{'start_s': 'soon', 'duration_s': 1.0}], r'plant.dropouts\[0\].start_s'),
    ([{'start_s': 1.0, 'duration_s': 1.0, 'sensor': 'angle'}],
     r'plant.dropouts\[0\].unknown parameter.*sensor'),
    ({'start_s': 1.0, 'duration_s': 1.0}, 'plant.dropouts must be a list'),
])
def test_a_malformed_dropout_names_the_field(dropouts, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({**BASE, 'plant': {'dropouts': dropouts}})


# -- the law against the plant -------------------------------------------------------------

def dropout_scenario(start_s=None, duration_s=0.4, measurement='sway_angle_rad', **controller):
    plant = {'cable_length_m': 6.0}
    if start_s is not None:
        plant['dropouts'] = [{'start_s': start_s, 'duration_s': duration_s,
                              'measurement': measurement}]
    return Scenario.from_dict({
        'name': 'dropout', 'duration_s': 16.0, 'seed': 3,
        'targets': [{'time_s': 0.2, 'position_m': 9.0}], 'plant': plant,
        'controller': {'v_max_mps': 1.0, **controller}})


def test_the_law_holds_the_last_angle_then_faults_and_with_auto_resume_goes_on():
    # The timeout off the sample grid: which sample is the first one stopped is then
    # not a matter of rounding.
    start, duration, timeout = 4.0, 0.4, 0.105
    run = run_scenario(dropout_scenario(start, duration, measurement_timeout_s=timeout,
                                        auto_resume=True))
    s = run.series
    covered = (s.t >= start - 1e-9) & (s.t < start + duration - 1e-9)
    assert np.count_nonzero(covered) == 40
    # Cruising when the angle goes; its last reading is used, by its age, for the
    # timeout after it was taken (a period before the dropout) ...
    bridged = covered & (s.t <= start - PERIOD_S + timeout + 1e-9)
    assert set(s.mode[bridged]) == {'cruise'}
    assert np.all(s.command_mps[bridged] == 1.0)
    # ... then the drive is stopped (command 0, mode fault) until the angle is back.
    stopped = covered & ~bridged
    assert np.count_nonzero(stopped) == 30
    assert set(s.mode[stopped]) == {Mode.FAULT.value}
    assert np.all(s.command_mps[stopped] == 0.0)
    after = np.nonzero(s.t >= start + duration - 1e-9)[0]
    assert s.mode[after[0]] != Mode.FAULT.value
    assert not np.any(s.mode[after] == Mode.FAULT.value)
    assert s.trolley_velocity_mps[after[0]] < 0.5   # the drive did ramp down
    # The move restarts from there and still ends at the target, without sway.
    m = run.metrics
    assert m.settled and m.position_error_m < 0.01 and m.residual_sway_m < 0.02
    assert abs(s.trolley_position_m[-1] - 9.0) < 0.01
    # Without the dropout the same move never faults.
    assert Mode.FAULT.value not in set(run_scenario(dropout_scenario()).series.mode)


@pytest.mark.parametrize('measurement', ['trolley_velocity_mps', 'trolley_position_m',
                                         'cable_length_m'])
def test_any_required_sensor_silent_beyond_the_timeout_stops_the_drive(measurement):
    # The same as the angle: its last reading, a period before the dropout, is used for
    # the timeout, then the drive is stopped until the sensor is back.
    start, duration, timeout = 4.0, 0.4, 0.105
    run = run_scenario(dropout_scenario(start, duration, measurement,
                                        measurement_timeout_s=timeout, auto_resume=True))
    s = run.series
    fault = np.nonzero(s.mode == Mode.FAULT.value)[0]
    assert s.t[fault[0]] == pytest.approx(start - PERIOD_S + 0.11, abs=1e-9)
    assert s.t[fault[-1]] == pytest.approx(start + duration - PERIOD_S, abs=1e-9)
    assert np.all(np.diff(fault) == 1) and np.all(s.command_mps[fault] == 0.0)
    assert run.metrics.settled and run.metrics.position_error_m < 0.01


def test_without_auto_resume_the_fault_holds_to_the_end():
    run = run_scenario(dropout_scenario(4.0, 0.4, measurement_timeout_s=0.1))
    s = run.series
    fault = np.nonzero(s.mode == Mode.FAULT.value)[0]
    assert len(fault) and fault[-1] == len(s.t) - 1 and np.all(np.diff(fault) == 1)
    assert np.all(s.command_mps[fault] == 0.0) and not run.metrics.settled


def test_a_dropout_shorter_than_the_timeout_is_bridged_without_a_stop():
    run = run_scenario(dropout_scenario(4.0, 0.05, measurement_timeout_s=0.1))
    assert Mode.FAULT.value not in set(run.series.mode)
    assert run.metrics.settled and run.metrics.position_error_m < 0.01


# -- the simulated gantry node -------------------------------------------------------------

class ScriptedController(Node):
    """Answers every complete sample with ``command``, as the controller node does."""

    def __init__(self, context, dropout, command):
        super().__init__('scripted_controller', context=context)
        self.dropout, self.command = dropout, command
        self.states, self.angle_count = [], 0
        self.pub = self.create_publisher(Float64, interfaces.VELOCITY_COMMAND.name,
                                         qos_profile(interfaces.VELOCITY_COMMAND.qos))
        # Every sensor and /clock, as a controller would: the gantry's lockstep starts
        # once they all have a subscriber.
        for topic in interfaces.MEASUREMENT_TOPICS:
            callback = self.on_angle if topic is interfaces.SWAY_ANGLE else self.on_other
            self.create_subscription(Float64, topic.name, callback, qos_profile(topic.qos))
        self.create_subscription(Clock, interfaces.CLOCK.name, self.on_other,
                                 qos_profile(interfaces.CLOCK.qos))
        self.create_subscription(JointState, interfaces.TRUE_STATE.name, self.on_state,
                                 qos_profile(interfaces.TRUE_STATE.qos))

    def on_angle(self, msg):
        self.angle_count += 1

    def on_other(self, msg):
        pass

    def on_state(self, msg):
        self.states.append(msg)
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if not self.dropout.covers(t):
            self.pub.publish(Float64(data=self.command(len(self.states) - 1)))


@pytest.fixture
def ros():
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def spin_until(condition):
        deadline = time.monotonic() + SAFETY_NET_S
        while not condition() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return condition()
    yield ctx, add, spin_until
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    ctx.try_shutdown()


def test_lockstep_goes_on_through_a_dropout_holding_the_last_command(ros, tmp_path):
    ctx, add, spin_until = ros
    path = tmp_path / 'dropout.yaml'
    path.write_text(yaml.safe_dump({
        'duration_s': 1.0, 'targets': [{'time_s': 0.0, 'position_m': 5.0}],
        'plant': {'drive': {'lag_s': 0.0, 'accel_limit_mps2': math.inf},
                  'dropouts': [{'start_s': 0.1, 'duration_s': 0.05}]}}))
    dropout = Dropout(0.1, 0.05)
    # Sample k is answered with 0.1 k m/s; the dropout's samples 10..14 get no answer.
    controller = add(ScriptedController(ctx, dropout, lambda k: 0.1 * k))
    # A lockstep timeout far beyond the test's safety net: the gantry must go on by itself.
    sim = add(SimGantryNode(context=ctx, parameter_overrides=[
        Parameter('scenario', value=str(path)), Parameter('use_sim_clock', value=True),
        Parameter('lockstep', value=True), Parameter('lockstep_timeout_s', value=60.0)]))
    assert spin_until(lambda: len(controller.states) >= 21)
    assert sim.samples_published >= 21
    stamps = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in controller.states]
    assert stamps[:21] == pytest.approx(sample_times(21), abs=1e-9)
    # The angle was silent for the five samples of the dropout, the rest went out.
    assert spin_until(lambda: controller.angle_count >= 16)
    assert controller.angle_count == sim.samples_published - 5
    # An ideal drive holds each command for a period; through the dropout it holds
    # sample 9's 0.9 m/s, then follows the answers again.
    x = [s.position[0] for s in controller.states[:21]]
    for k in range(20):
        held = 0.1 * (9 if 10 <= k <= 14 else k)
        assert x[k + 1] - x[k] == pytest.approx(held * PERIOD_S, abs=1e-12), k


def test_the_controller_node_stops_the_drive_in_a_dropout_and_resumes_after_it(tmp_path):
    start, duration = 4.0, 0.4
    path = tmp_path / 'dropout.yaml'
    path.write_text(yaml.safe_dump({
        'name': 'node_dropout', 'duration_s': 16.0, 'seed': 3,
        'targets': [{'time_s': 0.2, 'position_m': 9.0}],
        'plant': {'cable_length_m': 6.0,
                  'dropouts': [{'start_s': start, 'duration_s': duration}]},
        'controller': {'v_max_mps': 1.0, 'auto_resume': True}}))
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        run = run_in_process(path, context=ctx, until_settled=True, hold_s=1.0,
                             wall_limit_s=SAFETY_NET_S)
    finally:
        ctx.try_shutdown()
    s = run.series
    assert np.all(np.diff(s.t) == pytest.approx(PERIOD_S, abs=1e-9))   # no sample lost
    fault = np.nonzero(s.mode == Mode.FAULT.value)[0]
    assert len(fault)
    # The node stops the drive once the angle topic was silent for measurement_timeout_s,
    # checked every quarter of it (and the stop reaches the drive within two samples).
    last_angle = start - PERIOD_S
    silent_for = s.t[fault[0]] - last_angle
    assert MEASUREMENT_TIMEOUT_S < silent_for + 1e-9
    assert silent_for <= 1.25 * MEASUREMENT_TIMEOUT_S + 2 * PERIOD_S + 1e-9
    assert np.all(s.command_mps[fault] == 0.0)
    # It stays stopped to the end of the dropout and resumes with the angle back.
    assert s.t[fault[-1]] == pytest.approx(start + duration - PERIOD_S, abs=1e-9)
    assert np.all(np.diff(fault) == 1)
    assert s.mode[fault[-1] + 1] == Mode.START.value
    assert run.metrics.settled and run.metrics.position_error_m < 0.01
    assert abs(s.trolley_position_m[-1] - 9.0) < 0.01
