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
"""The control law in closed loop with the nonlinear simulated gantry."""

import dataclasses
import math

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.law import AntiSwayController, Mode
from antisway_ros.core.plant import GantryPlant, Measurements, PlantConfig, SensorModel
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_closed_loop, run_scenario
import numpy as np
import pytest

G = 9.80665
QUIET = SensorModel(angle_noise_rad=0.0, velocity_noise_mps=0.0, position_noise_m=0.0,
                    cable_length_noise_m=0.0)


def three_phase_time_s(distance_m, v_max_mps, cable_m):
    """THEORY.md Sec. 4: D/Vmax + 2 (acos(1/4) + acos(7/8) - acos(1/4) + acos(7/8)) tau0."""
    return distance_m / v_max_mps + 4.0 * math.acos(7.0 / 8.0) * math.sqrt(cable_m / G)


def test_nominal_move_meets_the_issue_bounds():
    # 20 m at 1 m/s, 10 m cable, 50 ms lag, 3 m/s^2, sensor noise.
    record = run_scenario(Scenario.load('config/scenarios/nominal_20m.yaml'))
    m = record.metrics
    assert three_phase_time_s(20.0, 1.0, 10.0) == pytest.approx(22.04, abs=0.005)
    assert m.settled
    assert m.residual_sway_m < 0.020
    assert m.position_error_m < 0.010
    assert m.transfer_time_s <= 1.05 * three_phase_time_s(20.0, 1.0, 10.0)
    # Start, cruise, braking: two reversals, each in the start and in the braking.
    assert m.switch_count == 4


def test_move_with_hoisting_from_10_to_4_m_meets_the_bounds():
    scenario = Scenario.load('config/scenarios/hoisting_10_to_4m.yaml')
    record = run_scenario(scenario)
    lengths = record.series.cable_length_m
    assert lengths[0] == pytest.approx(10.0) and lengths[-1] == pytest.approx(4.0)
    assert record.metrics.settled
    assert record.metrics.residual_sway_m < 0.020
    assert record.metrics.position_error_m < 0.010


def test_the_braking_decision_does_not_search_every_sample(monkeypatch):
    # Every braking sample used to scan for a last switch (41 residual evaluations) that
    # on the first braking arc never lands: searched again only every few samples now.
    from antisway_ros.core.planner import PhasePlane
    evaluations, per_sample = [0], []
    original = PhasePlane.residual_after

    def counted(self, *args, **kwargs):
        evaluations[0] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(PhasePlane, 'residual_after', counted)
    law = AntiSwayController(ControllerConfig(rail_min_m=-100.0, rail_max_m=100.0))

    class Counting:
        def set_target(self, position_m, t):
            law.set_target(position_m, t)

        def step(self, measurements, t):
            evaluations[0] = 0
            out = law.step(measurements, t)
            per_sample.append((str(out.mode), evaluations[0]))
            return out

    plant = PlantConfig(cable_length_m=10.0, sensors=QUIET)
    record = run_closed_loop(plant, Counting(), [(0.5, 20.0)], 30.0, 3, v_max_mps=1.0)
    assert record.metrics.settled and record.metrics.transfer_time_s <= 22.6
    braking = [n for mode, n in per_sample if mode == 'Mode.BRAKING']
    assert len(braking) > 100
    # A full search is 25 scan points and 16 golden-section steps.  Searching every
    # sample made 86 full searches of this braking (its first arc's 61 among them);
    # one in four on the first arc, 51.
    assert max(braking) <= 41
    assert sum(n == 41 for n in braking) <= 60


def test_idle_samples_solve_ahead_what_a_targets_first_sample_needs(monkeypatch):
    # A move's first sample solved the start's plan, the nominal braking and a whole
    # move's travel at once: 4-6 ms on a slow S-curve drive.  Idle samples solve them
    # ahead, one per sample, so the target's sample runs no more plans than the others.
    from antisway_ros.core.planner import PhasePlane
    runs, per_sample = [0], []
    original = PhasePlane.run

    def counted(self, *args, **kwargs):
        runs[0] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(PhasePlane, 'run', counted)
    drive = DriveModel(jerk_limit_mps3=10.0)
    law = AntiSwayController(ControllerConfig(
        rail_min_m=-100.0, rail_max_m=100.0, drive_jerk_limit_mps3=10.0))

    class Counting:
        def set_target(self, position_m, t):
            law.set_target(position_m, t)

        def step(self, measurements, t):
            runs[0] = 0
            out = law.step(measurements, t)
            per_sample.append((t, runs[0]))
            return out

    plant = PlantConfig(cable_length_m=10.0, sensors=QUIET, drive=drive)
    record = run_closed_loop(plant, Counting(), [(0.5, 20.0)], 3.0, 3, v_max_mps=1.0)
    idle = [n for t, n in per_sample if t < 0.495]
    first = next(n for t, n in per_sample if t >= 0.495)
    assert sum(n > 0 for n in idle) >= 3       # the plans from rest, one per sample
    assert first <= 20                          # was 60 (three solves in one sample)
    assert record.series.mode[-1] in ('start', 'cruise')


def run(target, *, start=0.0, v_max=1.0, cable=10.0, sensors=QUIET, targets=None,
        duration=30.0, drive=DriveModel(), **law):
    config = ControllerConfig(v_max_mps=v_max, rail_min_m=-100.0, rail_max_m=100.0,
                              drive_lag_s=drive.lag_s,
                              drive_accel_limit_mps2=min(drive.accel_limit_mps2, 1e6), **law)
    plant = PlantConfig(trolley_position_m=start, cable_length_m=cable, sensors=sensors,
                        drive=drive)
    return run_closed_loop(plant, AntiSwayController(config), targets or [(0.5, target)],
                           duration, 3, v_max_mps=v_max)


def test_moves_toward_minus_x_mirror_those_toward_plus_x():
    ahead, back = run(15.0), run(-15.0)
    assert back.metrics.settled
    assert np.allclose(back.series.trolley_position_m, -ahead.series.trolley_position_m,
                       atol=1e-9)
    assert np.allclose(back.series.sway_angle_rad, -ahead.series.sway_angle_rad, atol=1e-9)


def test_short_move_lowers_the_level_and_ends_without_overshoot():
    tau0 = math.sqrt(10.0 / G)
    distance = 1.0
    assert distance < 2 * (math.acos(0.25) - math.acos(0.875)) * 1.0 * tau0  # short
    record = run(distance, duration=15.0)
    s, m = record.series, record.metrics
    assert m.settled
    assert m.residual_sway_m < 0.020 and m.position_error_m < 0.010
    assert np.max(np.abs(s.command_mps)) < 1.0                # a lower velocity level
    assert np.max(s.trolley_position_m) <= distance + 0.005    # no overshoot


def test_new_target_ahead_while_moving_extends_the_move():
    record = run(None, targets=[(0.5, 20.0), (5.0, 30.0)], duration=40.0)
    assert record.metrics.settled
    assert record.series.trolley_position_m[-1] == pytest.approx(30.0, abs=0.01)
    assert record.metrics.residual_sway_m < 0.02


def test_new_target_behind_brakes_to_rest_and_goes_back():
    record = run(None, targets=[(0.5, 20.0), (8.0, 3.0)], duration=40.0)
    s = record.series
    assert np.max(s.trolley_position_m) < 20.0            # gave up the first target
    assert s.trolley_position_m[-1] == pytest.approx(3.0, abs=0.01)
    assert record.metrics.residual_sway_m < 0.02


def test_paper_law_on_an_ideal_drive_starts_in_the_minimum_time_and_stops():
    # The paper's relay as published (no compensation) is right for the drive it assumes:
    # the start takes acos(1/4) + acos(7/8) tau0 to within a sample, and braking ends
    # in the dead zone near the target (the relay samples at 100 Hz: a few cm).
    record = run(20.0, drive=DriveModel(lag_s=0.0, accel_limit_mps2=math.inf),
                 drive_compensation=False, duration=30.0)
    tau0 = math.sqrt(10.0 / G)
    assert record.metrics.start_phase_s == pytest.approx(
        (math.acos(0.25) + math.acos(0.875)) * tau0, abs=0.02)
    assert record.series.mode[-1] == 'settled'
    assert record.metrics.position_error_m < 0.05
    assert record.metrics.residual_sway_m < 0.05


def test_piecewise_linear_lines_also_meet_the_bounds():
    record = run(20.0, switch_line='piecewise_linear', sensors=SensorModel())
    assert record.metrics.settled
    assert record.metrics.residual_sway_m < 0.02 and record.metrics.position_error_m < 0.01


def sample(**values):
    base = {'sway_angle_rad': 0.0, 'trolley_velocity_mps': 0.0, 'trolley_position_m': 0.0,
            'cable_length_m': 10.0}
    base.update(values)
    return Measurements(**base)


@pytest.mark.parametrize('target,match', [
    (math.nan, 'finite'), (math.inf, 'finite'), (150.0, 'rail limits'), (-0.5, 'rail limits'),
    ('x', 'number')])
def test_bad_targets_are_refused_with_the_reason(target, match):
    law = AntiSwayController(ControllerConfig(rail_min_m=0.0, rail_max_m=100.0))
    with pytest.raises(ParameterError, match=match):
        law.set_target(target)


@pytest.mark.parametrize('field,value,match', [
    ('v_max_mps', 0.0, 'v_max_mps'), ('v_max_mps', math.nan, 'v_max_mps'),
    ('switch_line', 'spline', 'switch_line'), ('drive_lag_s', -0.1, 'drive_lag_s'),
    ('cable_min_m', 60.0, 'cable_min_m')])
def test_bad_controller_parameters_are_named(field, value, match):
    with pytest.raises(ParameterError, match=match):
        ControllerConfig(**{field: value})


def test_reconfigure_waits_for_the_end_of_the_move():
    law = AntiSwayController()
    law.step(sample(), 0.0)
    law.set_target(10.0)
    law.step(sample(), 0.01)
    law.reconfigure(dataclasses.replace(law.config, v_max_mps=0.5))
    assert law.config.v_max_mps == 1.0          # not half way through a manoeuvre
    with pytest.raises(ParameterError):
        law.reconfigure({'v_max_mps': 0.5})


def test_sway_left_by_a_wrong_cable_reading_is_braked_out_at_the_target():
    # The cable sensor reads 10 % short: the phase plane is mis-scaled and the braking
    # leaves several cm of sway.  The terminal regulator brings it in, and only then is
    # the move reported settled: never settled first and corrected afterwards.
    sensors = SensorModel(cable_length_scale_error=-0.1)
    record = run(20.0, sensors=sensors, duration=40.0)
    modes = list(record.series.mode)
    first_stop = modes.index('settled')
    assert 'regulating' in modes[:first_stop]
    assert set(modes[first_stop:]) == {'settled'}
    assert record.metrics.settled
    assert record.metrics.residual_sway_m < 0.02 and record.metrics.position_error_m < 0.01


def test_stop_cancels_the_move_and_brakes_to_rest_without_sway():
    law = AntiSwayController(ControllerConfig())
    plant = GantryPlant(PlantConfig(sensors=QUIET), seed=0)
    law.set_target(30.0)
    t, out = 0.0, None
    for k in range(1500):
        if k == 600:               # in cruise, 6 s into a 30 m move
            assert out.mode is Mode.CRUISE
            law.stop()
        out = law.step(plant.measure(), t)
        plant.advance(out.velocity_command_mps, 0.01)
        t += 0.01
    state = plant.state
    assert out.mode is Mode.IDLE and math.isnan(out.target_position_m)
    assert state.trolley_position_m < 10.0                 # it did not go on to 30 m
    assert abs(state.trolley_velocity_mps) < 1e-3
    assert math.hypot(10.0 * state.sway_angle_rad,
                      10.0 * state.sway_rate_radps / math.sqrt(G / 10.0)) < 0.02
