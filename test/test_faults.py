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
Faults of the law: they latch, stop the drive and are cleared only when told.

Closed loop with the simulated gantry (quiet sensors); time is the sample clock.
"""

import math

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.errors import TargetRefused
from antisway_ros.core.law import AntiSwayController, ERROR, Mode, OK
from antisway_ros.core.plant import GantryPlant, PlantConfig, SensorModel
from antisway_ros.core.sample import Reading, Sample
import pytest

QUIET = SensorModel(angle_noise_rad=0.0, velocity_noise_mps=0.0, position_noise_m=0.0,
                    cable_length_noise_m=0.0)
PERIOD = 0.01


class Loop:
    """The law on the plant, one sample per period; ``silent`` drops a measurement."""

    def __init__(self, **config):
        self.law = AntiSwayController(ControllerConfig(**config))
        self.plant = GantryPlant(PlantConfig(sensors=QUIET), seed=0)
        self.t = 0.0
        self.held = {}
        self.out = None

    def sample(self, silent=(), override=None):
        m = self.plant.measure()
        for name in ('sway_angle_rad', 'trolley_velocity_mps', 'trolley_position_m',
                     'cable_length_m'):
            if name not in silent:
                value = getattr(m, name)
                if override and name in override:
                    value = override[name]
                self.held[name] = Reading(value, self.t)
        return Sample(**self.held)

    def run(self, seconds, **kwargs):
        for _ in range(int(round(seconds / PERIOD))):
            self.out = self.law.step(self.sample(**kwargs), self.t)
            self.plant.advance(self.out.velocity_command_mps, PERIOD)
            self.t += PERIOD
        return self.out


def test_a_silent_sensor_latches_a_fault_that_holds_until_reset():
    loop = Loop(measurement_timeout_s=0.2)
    loop.law.set_target(20.0)
    assert loop.run(3.0).velocity_command_mps != 0.0
    # The angle goes silent: its last reading is used with its age, then it is stale.
    out = loop.run(0.15, silent=('sway_angle_rad',))
    assert out.mode is not Mode.FAULT
    out = loop.run(0.1, silent=('sway_angle_rad',))
    assert out.mode is Mode.FAULT and out.velocity_command_mps == 0.0
    assert 'sway_angle_rad' in out.fault and 'sway_angle_rad' in loop.law.fault
    health = loop.law.health()
    assert health.level == ERROR and 'sway_angle_rad' in health.message
    # Still silent: the reset is refused with the reason.
    cleared, message = loop.law.reset_fault()
    assert not cleared and 'sway_angle_rad' in message
    # The angle is back: the fault holds, the drive stays stopped, for as long as it takes.
    out = loop.run(5.0)
    assert out.mode is Mode.FAULT and out.velocity_command_mps == 0.0
    assert abs(loop.plant.state.trolley_velocity_mps) < 1e-6
    cleared, message = loop.law.reset_fault()
    assert cleared and 'sway_angle_rad' in message
    out = loop.run(1.0)
    # The stopped move is dropped: no motion until a new target.
    assert out.mode is Mode.IDLE and out.velocity_command_mps == 0.0
    assert math.isnan(out.target_position_m) and loop.law.health().level == OK
    loop.law.set_target(10.0)
    out = loop.run(25.0)
    assert out.mode is Mode.SETTLED
    assert loop.plant.state.trolley_position_m == pytest.approx(10.0, abs=0.01)


@pytest.mark.parametrize('auto_resume', [False, True])
def test_a_target_sent_during_a_latched_fault_is_refused_not_taken_and_lost(auto_resume):
    # Taken, it would be dropped by the reset: the operator is told now instead.
    loop = Loop(measurement_timeout_s=0.2, auto_resume=auto_resume)
    loop.law.set_target(20.0)
    loop.run(3.0)
    loop.law.emergency_stop('operator pressed the e-stop')
    assert loop.run(0.5).mode is Mode.FAULT
    with pytest.raises(TargetRefused, match='operator pressed the e-stop.*reset_fault'):
        loop.law.set_target(30.0)
    assert loop.law.health().values[2] == ('target_position_m', '20')
    assert loop.law.reset_fault()[0]
    loop.law.set_target(30.0)
    out = loop.run(0.1)
    assert out.target_position_m == 30.0 and out.velocity_command_mps != 0.0


def test_a_target_during_a_sensor_fault_is_refused_unless_auto_resume():
    for auto_resume in (False, True):
        loop = Loop(measurement_timeout_s=0.2, auto_resume=auto_resume)
        loop.law.set_target(20.0)
        loop.run(3.0)
        assert loop.run(0.5, silent=('cable_length_m',)).mode is Mode.FAULT
        if auto_resume:       # simulation: the fault clears itself and the target stands
            loop.law.set_target(15.0)
            loop.run(40.0)
            assert loop.plant.state.trolley_position_m == pytest.approx(15.0, abs=0.01)
        else:
            with pytest.raises(TargetRefused, match='cable_length_m'):
                loop.law.set_target(15.0)


def test_auto_resume_goes_on_to_the_target_once_readings_are_back():
    loop = Loop(measurement_timeout_s=0.2, auto_resume=True)
    loop.law.set_target(20.0)
    loop.run(3.0)
    assert loop.run(0.5, silent=('sway_angle_rad',)).mode is Mode.FAULT
    out = loop.run(40.0)
    assert out.mode is Mode.SETTLED
    assert loop.plant.state.trolley_position_m == pytest.approx(20.0, abs=0.01)


def test_an_emergency_stop_commands_zero_at_once_and_never_resumes_by_itself():
    loop = Loop(auto_resume=True)
    loop.law.set_target(20.0)
    assert loop.run(3.0).velocity_command_mps != 0.0
    loop.law.emergency_stop('operator pressed the e-stop')
    out = loop.run(PERIOD)
    assert out.mode is Mode.FAULT and out.velocity_command_mps == 0.0
    assert out.fault == 'operator pressed the e-stop'
    assert loop.run(5.0).mode is Mode.FAULT
    assert loop.law.reset_fault()[0]
    assert loop.run(1.0).mode is Mode.IDLE


def test_a_single_absurd_reading_never_reaches_the_law():
    loop = Loop()
    loop.law.set_target(20.0)
    loop.run(8.0)
    assert loop.out.mode is Mode.CRUISE
    loop.run(PERIOD, override={'sway_angle_rad': 1e308})
    loop.run(PERIOD, override={'trolley_velocity_mps': 1e308})
    out = loop.run(30.0)
    assert out.mode is Mode.SETTLED
    assert loop.plant.state.trolley_position_m == pytest.approx(20.0, abs=0.01)
    counts = dict(loop.law.health().values)
    assert counts['rejected sway_angle_rad'] == '1'
    assert counts['rejected trolley_velocity_mps'] == '1'


@pytest.mark.parametrize('jump_s', [-30.0, 30.0])
def test_a_clock_jump_mid_move_never_freezes_the_command(jump_s):
    # A sim-time reset (backwards) or a jump forward during the cruise: the law must
    # not hold its last +Vmax for ever; it re-estimates and brings the load to the target.
    loop = Loop()
    loop.law.set_target(20.0)
    loop.run(8.0)
    assert loop.out.mode is Mode.CRUISE
    loop.t += jump_s
    loop.held = {}
    out = loop.run(30.0)
    assert out.mode is Mode.SETTLED
    assert loop.plant.state.trolley_position_m == pytest.approx(20.0, abs=0.01)
