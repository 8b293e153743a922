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
The closed-loop simulator on its own control clock.

Expectations come from the schedule's arithmetic (which reading of each sensor has been
delivered by a control instant), the kinematics of an ideal drive holding each command
for a control period, and a loop written here the first version's way (``measure()``
then ``advance()``) around the same law.
"""

import math

from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.law import AntiSwayController, ControlOutput, Mode
from antisway_ros.core.plant import GantryPlant, PlantConfig, SensorChannel, SensorModel
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_closed_loop, run_scenario
import numpy as np
import pytest

IDEAL = DriveModel(lag_s=0.0, accel_limit_mps2=math.inf)
QUIET = {'angle_noise_rad': 0.0, 'velocity_noise_mps': 0.0, 'position_noise_m': 0.0,
         'cable_length_noise_m': 0.0}


class Recorder:
    """A controller that records what it is given and answers ``command(k)``."""

    def __init__(self, command=lambda k: 0.0):
        self.command, self.samples, self.times, self.targets = command, [], [], []

    def set_target(self, position_m, t):
        self.targets.append((t, position_m))

    def step(self, sample, t):
        self.samples.append(sample)
        self.times.append(t)
        return ControlOutput(self.command(len(self.times) - 1), Mode.IDLE)


def latest(t, rate, phase, latency):
    """Return the instant the latest reading delivered by t was taken (None: none yet)."""
    k = math.floor((t - latency - phase) * rate + 1e-9)
    return None if k < 0 else phase + k / rate


def test_each_control_instant_sees_the_latest_delivered_reading_of_each_sensor():
    speed = 0.5
    channels = {
        'trolley_position_m': SensorChannel(rate_hz=30.0, latency_s=0.045, stamped=False),
        'sway_angle_rad': SensorChannel(rate_hz=20.0, phase_s=0.013, latency_s=0.02),
        'cable_length_m': SensorChannel(rate_hz=4.0, phase_s=0.2)}
    plant = PlantConfig(trolley_velocity_mps=speed, cable_length_m=8.0, drive=IDEAL,
                        sensors=SensorModel(**QUIET, channels=channels))
    rec = Recorder(lambda k: speed)
    run = run_closed_loop(plant, rec, [(0.0, 5.0)], 2.0, v_max_mps=1.0)
    assert rec.times == pytest.approx([k / 100.0 for k in range(201)], abs=1e-12)
    for t, sample in zip(rec.times, rec.samples):
        taken = latest(t, 30.0, 0.0, 0.045)
        if taken is None:
            assert sample.trolley_position_m is None
        else:
            # Unstamped: stamped on arrival; the value is the position when taken.
            assert sample.trolley_position_m.stamp_s == pytest.approx(taken + 0.045, abs=1e-12)
            assert sample.trolley_position_m.value == pytest.approx(speed * taken, abs=1e-12)
        taken = latest(t, 20.0, 0.013, 0.02)
        assert (sample.sway_angle_rad is None) == (taken is None)
        if taken is not None:
            assert sample.sway_angle_rad.stamp_s == pytest.approx(taken, abs=1e-12)
        taken = latest(t, 4.0, 0.2, 0.0)
        assert (sample.cable_length_m is None) == (taken is None)
        # The velocity sensor: the flat rate, in step.
        assert sample.trolley_velocity_mps.stamp_s == pytest.approx(t, abs=1e-12)
        assert sample.sway_rate_radps is None
    assert run.readings_delivered == {'trolley_position_m': 59, 'sway_angle_rad': 40,
                                      'cable_length_m': 8, 'trolley_velocity_mps': 201}
    assert rec.targets == [(0.0, 5.0)]


def test_the_plant_holds_each_command_until_the_next_control_instant():
    # Control at 20 Hz, the position sensor at 200 Hz: between two control instants the
    # trolley runs at the held command (an ideal drive), so each reading is the sum of
    # the commands held so far, and the slope changes only on the control clock.
    plant = PlantConfig(drive=IDEAL, sensors=SensorModel(**QUIET, rate_hz=200.0))

    def command(k):
        return 0.1 * (k % 7) - 0.2
    rec = Recorder(command)
    run_closed_loop(plant, rec, [(0.0, 1.0)], 1.0, v_max_mps=1.0, control_rate_hz=20.0)
    readings = {round(s.trolley_position_m.stamp_s * 200): s.trolley_position_m.value
                for s in rec.samples}
    assert len(rec.samples) == 21 and len(readings) == 21
    for i, value in readings.items():
        t = i / 200.0
        held = sum(command(k) * (min(t, (k + 1) / 20.0) - k / 20.0)
                   for k in range(int(t * 20.0 + 1e-9) + 1) if k / 20.0 < t)
        assert value == pytest.approx(held, abs=1e-12)


def test_the_control_rate_defaults_to_the_sensors_rate():
    plant = PlantConfig(sensors=SensorModel(rate_hz=40.0))
    run = run_closed_loop(plant, Recorder(), [(0.0, 1.0)], 1.0, v_max_mps=1.0)
    np.testing.assert_allclose(run.series.t, np.arange(41) / 40.0, atol=1e-12)
    run = run_closed_loop(plant, Recorder(), [(0.0, 1.0)], 1.0, v_max_mps=1.0,
                          control_rate_hz=25.0)
    np.testing.assert_allclose(run.series.t, np.arange(26) / 25.0, atol=1e-12)


@pytest.mark.parametrize('rate', [0.0, -5.0, math.nan, math.inf, 'fast'])
def test_a_bad_control_rate_is_refused(rate):
    with pytest.raises(ParameterError, match='control_rate_hz'):
        run_closed_loop(PlantConfig(), Recorder(), [(0.0, 1.0)], 1.0, v_max_mps=1.0,
                        control_rate_hz=rate)


def test_default_sensors_give_the_first_versions_run():
    # The loop of the first version: measure(), step the law with Measurements, advance
    # one period.  The simulator's samples hold the same readings (the same noise), so
    # the law decides the same; the plants differ by rounding only (advance() sums its
    # periods, the control clock multiplies).
    scenario = Scenario.load('config/scenarios/hoisting_10_to_4m.yaml')
    run = run_scenario(scenario)
    law = AntiSwayController(scenario.controller)
    plant = GantryPlant(scenario.plant, seed=scenario.seed)
    commands, modes = [], []
    for k in range(len(run.series.t)):
        t = k * 0.01
        if k == 50:
            law.set_target(20.0, t)
        out = law.step(plant.measure(), t)
        commands.append(out.velocity_command_mps)
        modes.append(out.mode.value)
        plant.advance(out.velocity_command_mps, 0.01)
    assert modes == list(run.series.mode)
    np.testing.assert_allclose(run.series.command_mps, commands, rtol=0, atol=1e-9)
    assert run.metrics.settled


def test_a_double_pendulum_run_records_the_rigging():
    scenario = Scenario.from_dict({
        'duration_s': 3.0, 'targets': [{'time_s': 0.2, 'position_m': 2.0}],
        'plant': {'rigging': {'length_m': 1.5, 'mass_ratio': 5.0}}})
    s = run_scenario(scenario).series
    assert s.rigging_length_m == 1.5 and s.rigging_mass_ratio == 5.0
    assert np.all(np.isfinite(s.rigging_angle_rad)) and np.max(np.abs(s.rigging_angle_rad)) > 0
    np.testing.assert_allclose(
        s.load_position_m, s.trolley_position_m + 10.0 * np.sin(s.sway_angle_rad)
        + 1.5 * np.sin(s.rigging_angle_rad), atol=1e-12)
