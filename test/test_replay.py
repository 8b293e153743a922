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
expectation for the offline replay.
"""

import math

from antisway_ros import interfaces
from antisway_ros.bag import BagWriter, read_bag
from antisway_ros.bag.reader import run_series
from antisway_ros.bag.replay_offline import replay_offline
from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.law import AntiSwayController
from antisway_ros.core.plant import PlantConfig
from antisway_ros.core.simulator import run_closed_loop
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, String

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
        self.messages.append((interfaces.CONTROLLER_STATE, ns(t),
                              Float64MultiArray(data=[float(v) for v in out.state_vector()])))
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
    assert report.skipped_samples == 0
    assert math.isnan(report.first_difference_s)
    # The simulator steps at k * period, the replay at the bag's integer nanoseconds.
    assert report.max_abs_difference_mps < 1e-12


def test_offline_replay_finds_one_changed_command(taped_run, tmp_path):
    record, messages = taped_run
    commands = [i for i, (spec, _, _) in enumerate(messages)
                if spec is interfaces.VELOCITY_COMMAND]
    changed = commands[300]
    original = messages[changed][2].data

    def edit(index, spec, msg):
        return Float64(data=original + 0.25) if index == changed else msg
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


def test_offline_replay_skips_a_sample_with_a_lost_reading(taped_run, tmp_path):
    record, messages = taped_run
    sway = [i for i, (spec, _, _) in enumerate(messages) if spec is interfaces.SWAY_ANGLE]
    lost = sway[100]
    kept = messages[:lost] + messages[lost + 1:]
    report = replay_offline(write_tape(tmp_path / 'run', kept), CONFIG)
    assert report.skipped_samples == 1
    assert report.steps == len(record.series.t) - 1
    # The law never saw sample 100; from there on it may legitimately differ.
    assert np.array_equal(report.replayed_mps[:100], report.recorded_mps[:100])
    assert report.missing_recorded == 0
