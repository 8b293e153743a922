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
Cranes that differ from the law's model settle, and no slower than a ZV shaper (issue 8).

Each family of issue 8's table runs in the closed-loop simulator (nonlinear plant,
sensor noise on, seed fixed), and so does the ZV shaper of
:mod:`antisway_ros.core.shapers` on the same crane with the same controller settings:
the open-loop industrial alternative the issue compares with.  Its time is measured in
the same simulator, not taken from the closed form ``D/Vmax + pi tau0``: that form
leaves out the ramp (``Vmax/a``, the shaper ramps its steps), the lag and a drive that
differs from its setting, which all lengthen the shaper's real move.

Expectations (issue 8's "Done when"): settled within 10 mm with a sway amplitude of at
most 20 mm at rest; the law never says ``settled`` otherwise; transfer time at most the
ZV shaper's + 10 %.  The double pendulum is held to settling only: the ZV shaper, tuned
to the cable, does not settle there at all.
"""

import math

from antisway_ros.core.law import AntiSwayController
from antisway_ros.core.metrics import sway_amplitude
from antisway_ros.core.planner import PhasePlane
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.shapers import ZVShaper
from antisway_ros.core.simulator import run_scenario
import numpy as np
import pytest

#: A drive that accepts commands up to 2.5 m/s (the scenarios' usual plant).
DRIVE = {'velocity_limit_mps': 2.5}


def scenario(plant=None, controller=None, distance=20.0, duration_s=40.0):
    return Scenario.from_dict({
        'duration_s': duration_s, 'seed': 1,
        'targets': [{'time_s': 0.5, 'position_m': distance}],
        'plant': {'cable_length_m': 10.0, **(plant or {})},
        'controller': controller or {}})


def assert_settled_and_honest(record, target):
    """Settled at the end, and ``settled`` never said while off by 10 mm or 20 mm of sway."""
    m, series = record.metrics, record.series
    assert m.settled, f'not settled: {m.position_error_m * 1000:.1f} mm off'
    assert m.position_error_m <= 0.01
    assert m.residual_sway_m <= 0.02
    assert series.mode[-1] == 'settled'
    said = series.mode == 'settled'
    off = np.abs(series.trolley_position_m - target) > 0.01
    swinging = sway_amplitude(series) > 0.02
    assert not np.any(said & (off | swinging)), 'settled reported off the target'


#: name: (plant, controller, distance m, duration s).  "Told": the controller's drive or
#: latency setting is the crane's; "untold": left at its defaults.
FAMILIES = {
    's_curve_told': ({'drive': {**DRIVE, 'jerk_limit_mps3': 8.0}}, {}, 20.0, 32.0),
    's_curve_untold': ({'drive': {**DRIVE, 'jerk_limit_mps3': 8.0}},
                       {'drive_jerk_limit_mps3': math.inf}, 20.0, 32.0),
    'slower_drive_untold': ({'drive': {**DRIVE, 'accel_limit_mps2': 2.0, 'lag_s': 0.08}},
                            {'drive_accel_limit_mps2': 3.0, 'drive_lag_s': 0.05}, 20.0, 32.0),
    # A late sensor either stamps the instant it took a reading (the law sees the age)
    # or is stamped on arrival and the controller is told the latency.
    'angle_30ms_late_stamped': ({'drive': DRIVE,
                                 'sensors': {'sway_angle_rad': {'latency_s': 0.03}}},
                                {}, 20.0, 32.0),
    'angle_30ms_late_told': ({'drive': DRIVE,
                              'sensors': {'sway_angle_rad': {'latency_s': 0.03,
                                                             'stamped': False}}},
                             {'angle_latency_s': 0.03}, 20.0, 32.0),
    'long_50m_at_2mps': ({'drive': DRIVE}, {'v_max_mps': 2.0}, 50.0, 34.0),
    'slow_drive_0.3': ({'drive': {**DRIVE, 'accel_limit_mps2': 0.3}}, {}, 5.0, 20.0),
}


@pytest.mark.parametrize('family', list(FAMILIES) + ['angle_30ms_late_told_8m'])
def test_an_off_model_crane_settles_no_slower_than_zv_plus_ten_percent(family):
    if family == 'angle_30ms_late_told_8m':
        plant, controller, distance, duration = FAMILIES['angle_30ms_late_told']
        distance, duration = 8.0, 22.0
    else:
        plant, controller, distance, duration = FAMILIES[family]
    s = scenario(plant, controller, distance, duration)
    law = run_scenario(s)
    assert_settled_and_honest(law, distance)
    zv = run_scenario(s, ZVShaper(s.controller)).metrics
    assert zv.settled  # else the comparison below would be with nothing
    assert law.metrics.transfer_time_s <= 1.10 * zv.transfer_time_s


def test_the_matched_nominal_move_is_unchanged():
    # Issue 8: the baseline must stay at <= 22.6 s, <= 5 mm sway, <= 10 mm.
    record = run_scenario(scenario({'drive': DRIVE}, {}, 20.0, 30.0))
    assert_settled_and_honest(record, 20.0)
    assert record.metrics.transfer_time_s <= 22.6
    assert record.metrics.residual_sway_m <= 0.005


def test_a_hook_and_load_double_pendulum_settles_when_told():
    s = scenario({'drive': DRIVE, 'load_mass_kg': 5000.0,
                  'rigging': {'length_m': 1.5, 'mass_ratio': 5.0}},
                 {'rigging_length_m': 1.5, 'rigging_mass_ratio': 5.0}, 8.0, 24.0)
    record = run_scenario(s)
    # sway_amplitude of a rigged series is the sum of both modes' amplitudes.
    assert_settled_and_honest(record, 8.0)


def test_a_drive_lagging_one_second_settles():
    # Issue 8's longest lag, told.  A last-switch search that refined the moment it had
    # found a sample ago (a step-time saving) chased it while the drive fit moved it on,
    # never switched, and left the load 3 m short in the braking's relay.
    s = scenario({'drive': {**DRIVE, 'lag_s': 1.0}}, {'drive_lag_s': 1.0}, 3.0, 16.0)
    record = run_scenario(s)
    assert_settled_and_honest(record, 3.0)
    # Independent floor: the move at Vmax plus the lag's own delay, 3 s + 1 s.
    assert record.metrics.transfer_time_s >= 4.0


def test_a_very_slow_drive_settles():
    # 0.1 m/s^2: 10 s from rest to 1 m/s, so a 2 m move never reaches Vmax.
    s = scenario({'drive': {**DRIVE, 'accel_limit_mps2': 0.1}}, {}, 2.0, 20.0)
    record = run_scenario(s)
    assert_settled_and_honest(record, 2.0)
    # Independent floor: bang-bang acceleration at 0.1 m/s^2 over 2 m takes
    # 2 sqrt(D / a) = 8.9 s (the lag only adds); nothing on this drive is faster.
    assert record.metrics.transfer_time_s >= 2.0 * math.sqrt(2.0 / 0.1) - 0.05


def test_a_latency_taken_off_twice_still_settles_honestly():
    # The controller told 30 ms for a sensor that stamps the instant it took each
    # reading: the law dates every reading 30 ms too early.  A configuration error, and
    # a known cost (the braking lands about 20 mm off with 30 mm of sway, the regulator
    # brings the load in, about 3 s more): the law must still settle and never claim
    # it early.
    plant = {'drive': DRIVE, 'sensors': {'sway_angle_rad': {'latency_s': 0.03}}}
    record = run_scenario(scenario(plant, {'angle_latency_s': 0.03}, 8.0, 22.0))
    assert_settled_and_honest(record, 8.0)


def test_a_slow_drives_braking_solves_its_two_switch_plan_a_stage_a_step(monkeypatch):
    # A 1 s lag: the two-switch plan's warm start fails in the braking, and its whole
    # solve (three Newton runs and the grid search) in one control step was 2.6 ms.
    # Counted here, not timed: the stages (a Newton run or the grid) of one step.
    stages = []
    for name in ('_newton', '_grid_guess'):
        original = getattr(PhasePlane, name)

        def counted(self, *args, _original=original, **kwargs):
            stages[-1] += 1
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(PhasePlane, name, counted)
    s = scenario({'drive': {**DRIVE, 'lag_s': 1.0}}, {'drive_lag_s': 1.0}, 20.0, 40.0)
    law = AntiSwayController(s.controller)
    braking = []
    step = law.step

    def counting_step(measurements, t):
        stages.append(0)
        out = step(measurements, t)
        if out.mode.value == 'braking':
            braking.append(stages[-1])
        return out
    law.step = counting_step
    record = run_scenario(s, law)
    assert_settled_and_honest(record, 20.0)
    assert len(braking) > 100 and max(braking) <= 2


def test_a_braking_while_hoisting_bounds_the_two_switch_work_of_a_step(monkeypatch):
    # Hoisting 10 -> 4 m at 1 m/s from 17.5 s, through the braking (the benchmark's
    # case): where no two-switch plan exists a cold Newton solve ran its 40 evaluations
    # in one step, beside the last switch's search (2.5 ms).  Counted, not timed: the
    # plan evaluations of a braking step, two stages of 12 at most (it was 42).
    evaluations = [0]
    original = PhasePlane.run

    def counted(self, *args, **kwargs):
        evaluations[0] += 1
        return original(self, *args, **kwargs)
    monkeypatch.setattr(PhasePlane, 'run', counted)
    s = scenario({'drive': {'velocity_limit_mps': 2.5}, 'cable_length_m': 10.0,
                  'hoist': [{'start_s': 17.5, 'to_m': 4.0, 'speed_mps': 1.0}]},
                 {}, 20.0, 34.0)
    law = AntiSwayController(s.controller)
    braking = []
    step = law.step

    def counting_step(measurements, t):
        before = evaluations[0]
        out = step(measurements, t)
        if out.mode.value == 'braking':
            braking.append(evaluations[0] - before)
        return out
    law.step = counting_step
    record = run_scenario(s, law)
    assert_settled_and_honest(record, 20.0)
    assert len(braking) > 100 and max(braking) <= 24


@pytest.mark.parametrize('length_m, ratio', [(1.5, 5.0), (3.0, 10.0)])
def test_a_rigged_loads_planned_move_corrects_its_drift_in_time(length_m, ratio):
    # Hook + load, rigging configured: the plan's drift in the slow mode is judged
    # sample by sample.  Averaged like a single pendulum's (against noise that is not
    # there), the drift was left to the regulator: 25.8 s on both, where re-planning
    # lands them within 10 % of the three-phase time 22.04 s (24.1 s and 21.8 s).
    s = scenario({'rigging': {'length_m': length_m, 'mass_ratio': ratio}},
                 {'rigging_length_m': length_m, 'rigging_mass_ratio': ratio}, 20.0, 50.0)
    record = run_scenario(s)
    assert_settled_and_honest(record, 20.0)
    assert record.metrics.transfer_time_s <= 1.1 * 22.04
