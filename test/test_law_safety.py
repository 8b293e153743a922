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
The law stays safe over issue 8's ranges: no exception, no absurd command, no false "settled".

Closed loop with the nonlinear plant (:mod:`antisway_ros.core.simulator`, or a loop here
where the clock itself must misbehave).  Each test is one of issue 8's defects:

* a sweep over the ranges (acceleration 0.1-20 m/s^2, lag 0-1 s, jerk 2-50 m/s^3 and
  none, Vmax 0.25-3 m/s, cable 0.5-50 m, angle latency 0-100 ms) with absurd single
  readings in every run: a finite command within +-Vmax, and ``settled`` only within
  10 mm with at most 20 mm of sway;
* the ZeroDivisionError of the old switch lines (acceleration <= 0.47 m/s^2, 2 m/s on a
  cable <= 0.9 m);
* an absurd reading is counted and never reaches the law: the run is the run without
  it (quiet sensors, so nothing else differs);
* the trolley never passes the rail's end on its own motion;
* a clock that jumps mid-move brakes and re-plans, never holds a frozen command, and
  does not pass the target;
* hoisting during braking lands within 10 mm.
"""

import math

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.law import AntiSwayController, Mode
from antisway_ros.core.metrics import sway_amplitude
from antisway_ros.core.plant import GantryPlant, PlantConfig, SensorModel
from antisway_ros.core.sample import Reading, Sample
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_closed_loop, run_scenario
import numpy as np
import pytest

#: Absurd single readings of issue 8 (time s, measurement, value).
GLITCHES = [(1.0, 'sway_angle_rad', 1.0e308), (2.0, 'trolley_velocity_mps', 1.0e9),
            (3.0, 'trolley_position_m', 1.0e6), (4.0, 'sway_angle_rad', 3.0),
            (5.0, 'trolley_velocity_mps', 1.0e308), (6.0, 'cable_length_m', math.nan)]
QUIET = {'angle_noise_rad': 0.0, 'velocity_noise_mps': 0.0, 'position_noise_m': 0.0,
         'cable_length_noise_m': 0.0}


def scenario(*, drive, cable_m=10.0, v_max=1.0, latency_s=0.0, distance=3.0,
             duration_s=12.0, glitches=(), sensors=None, controller=None, plant=None,
             start_m=0.0, seed=3, angle_stamped=None):
    """
    Return a move from ``start_m`` to ``start_m + distance`` (t = 0.2 s) on the crane given.

    A late angle sensor stamps its readings on arrival and the controller is told the
    latency (told for a sensor that stamps the instant it took a reading, the latency
    would be taken off twice: ``angle_stamped=True`` makes that mistake on purpose).
    """
    if angle_stamped is None:
        angle_stamped = latency_s == 0.0
    return Scenario.from_dict({
        'duration_s': duration_s, 'seed': seed,
        'targets': [{'time_s': 0.2, 'position_m': start_m + distance}],
        'plant': {'cable_length_m': cable_m, 'trolley_position_m': start_m,
                  'drive': {'velocity_limit_mps': 5.0, **drive},
                  'sensors': {**(sensors or {}), 'sway_angle_rad': {
                      'latency_s': latency_s, 'stamped': angle_stamped}},
                  'glitches': [{'time_s': t, 'measurement': m, 'value': v}
                               for t, m, v in glitches],
                  **(plant or {})},
        'controller': {'v_max_mps': v_max, 'angle_latency_s': latency_s,
                       'cable_min_m': min(0.5, 0.6 * cable_m),
                       'cable_max_m': max(50.0, 1.5 * cable_m), **(controller or {})}})


def assert_commands_sane(series, v_max):
    command = series.command_mps
    assert np.all(np.isfinite(command))
    assert np.max(np.abs(command)) <= v_max * (1.0 + 1e-12)


def assert_settled_only_when_settled(series):
    said = series.mode == 'settled'
    off = np.abs(series.trolley_position_m - series.target_position_m) > 0.01
    swinging = sway_amplitude(series) > 0.02
    bad = np.nonzero(said & (off | swinging))[0]
    assert len(bad) == 0, (f'settled at t = {series.t[bad[0]]:.2f} s with '
                           f'{(series.trolley_position_m - series.target_position_m)[bad[0]]:+.3f}'
                           f' m and {sway_amplitude(series)[bad[0]]:.3f} m of sway')


#: The sweep: (drive, cable m, Vmax m/s, angle latency s, distance m, duration s), each
#: range's ends at least once, several at a time (acceleration 0.3 and 0.47 m/s^2 are
#: the division-by-zero test's).  On the 0.5 m cable at 20 m/s^2 the law's own starts
#: swing the cable past max_sway_angle_rad (0.6 rad): the readings are rejected and the
#: law latches a fault, command 0 -- a safe end, which is what this sweep checks.
SWEEP = [
    ({'accel_limit_mps2': 0.1, 'lag_s': 0.0}, 10.0, 1.0, 0.0, 2.0, 20.0),
    ({'accel_limit_mps2': 20.0, 'lag_s': 0.0}, 0.5, 3.0, 0.0, 3.0, 8.0),
    ({'accel_limit_mps2': 3.0, 'lag_s': 1.0}, 10.0, 1.0, 0.1, 3.0, 12.0),
    ({'accel_limit_mps2': 3.0, 'lag_s': 0.05, 'jerk_limit_mps3': 2.0}, 10.0, 1.0, 0.0, 3.0, 12.0),
    ({'accel_limit_mps2': 10.0, 'lag_s': 0.0, 'jerk_limit_mps3': 50.0}, 50.0, 0.25, 0.0, 2.0,
     12.0),
    ({'accel_limit_mps2': 3.0, 'lag_s': 0.05}, 0.9, 2.0, 0.0, 3.0, 8.0),
    ({'accel_limit_mps2': 5.0, 'lag_s': 0.1}, 20.0, 1.5, 0.1, 5.0, 10.0),
]


@pytest.mark.parametrize('drive, cable_m, v_max, latency_s, distance, duration_s', SWEEP)
def test_no_exception_and_no_false_settled_anywhere_in_the_ranges(
        drive, cable_m, v_max, latency_s, distance, duration_s):
    s = scenario(drive=drive, cable_m=cable_m, v_max=v_max, latency_s=latency_s,
                 distance=distance, duration_s=duration_s, glitches=GLITCHES)
    record = run_scenario(s)
    assert_commands_sane(record.series, v_max)
    assert_settled_only_when_settled(record.series)
    assert record.rejected_commands == 0


@pytest.mark.parametrize('drive, cable_m, v_max, distance, duration_s', [
    ({'accel_limit_mps2': 0.47}, 10.0, 1.0, 3.0, 16.0),
    ({'accel_limit_mps2': 0.3}, 10.0, 1.0, 3.0, 16.0),
    ({'accel_limit_mps2': 3.0}, 0.9, 2.0, 3.0, 8.0),
    ({'accel_limit_mps2': 3.0}, 0.6, 2.0, 3.0, 8.0),
])
def test_the_old_division_by_zero_cases_settle(drive, cable_m, v_max, distance, duration_s):
    # Issue 8: ZeroDivisionError in SwitchLine.__post_init__ for these drives and cables.
    record = run_scenario(scenario(drive=drive, cable_m=cable_m, v_max=v_max,
                                   distance=distance, duration_s=duration_s))
    assert_commands_sane(record.series, v_max)
    assert record.metrics.settled
    assert record.metrics.position_error_m <= 0.01
    assert_settled_only_when_settled(record.series)


def test_an_absurd_reading_is_counted_and_never_reaches_the_law():
    runs = []
    for glitches in ((), GLITCHES):
        s = scenario(drive={}, distance=8.0, duration_s=16.0, glitches=glitches,
                     sensors=QUIET)
        law = AntiSwayController(s.controller)
        runs.append((run_closed_loop(s.plant, law, s.targets, s.duration_s, s.seed,
                                     v_max_mps=1.0), law))
    (clean, _), (glitched, law) = runs
    counts = dict(law.health().values)
    expected = {}
    for _, name, _ in GLITCHES:
        expected[name] = expected.get(name, 0) + 1
    for name, n in expected.items():
        assert counts[f'rejected {name}'] == str(n)
    # Had one reached the estimator, the move would differ by far more than a held
    # reading's 10 ms of age does.
    assert np.max(np.abs(glitched.series.trolley_position_m
                         - clean.series.trolley_position_m)) < 0.001
    assert glitched.metrics.settled
    assert glitched.metrics.transfer_time_s == pytest.approx(clean.metrics.transfer_time_s,
                                                             abs=0.05)


@pytest.mark.parametrize('start_m, target_m', [(0.0, 20.0), (20.0, 0.0)])
def test_the_trolley_never_passes_the_rail_end(start_m, target_m):
    # The rail is [0, 20] m and the target at its end; the drive is slower than the
    # controller is told (2 m/s^2 and 80 ms against 3 m/s^2 and 50 ms), so the braking
    # the law first plans comes late, and a position reading of 1e6 m arrives during
    # the braking.
    s = scenario(drive={'accel_limit_mps2': 2.0, 'lag_s': 0.08}, start_m=start_m,
                 distance=target_m - start_m, duration_s=32.0,
                 glitches=[(19.0, 'trolley_position_m', 1.0e6)],
                 controller={'rail_min_m': 0.0, 'rail_max_m': 20.0,
                             'drive_accel_limit_mps2': 3.0, 'drive_lag_s': 0.05})
    record = run_scenario(s)
    x = record.series.trolley_position_m
    assert np.min(x) >= 0.0 and np.max(x) <= 20.0
    assert record.metrics.settled
    assert record.metrics.position_error_m <= 0.01


class ClockLoop:
    """The law on the plant with readings stamped on a law clock the test may jump."""

    PERIOD = 0.01

    def __init__(self):
        self.law = AntiSwayController(ControllerConfig())
        self.plant = GantryPlant(PlantConfig(sensors=SensorModel(**QUIET)), seed=0)
        self.offset = 0.0   # law clock - plant clock, s
        self.commands, self.positions = [], []

    def run(self, seconds):
        for _ in range(int(round(seconds / self.PERIOD))):
            t = self.plant.state.t + self.offset
            m = self.plant.measure()
            sample = Sample(**{name: Reading(getattr(m, name), t)
                               for name in ('sway_angle_rad', 'trolley_velocity_mps',
                                            'trolley_position_m', 'cable_length_m')})
            out = self.law.step(sample, t)
            self.commands.append(out.velocity_command_mps)
            self.plant.advance(out.velocity_command_mps, self.PERIOD)
            self.positions.append(self.plant.state.trolley_position_m)
        return self.law.mode


@pytest.mark.parametrize('when_s, jump_s', [
    (8.0, -30.0), (8.0, -0.5), (8.0, 30.0), (20.0, -30.0), (20.0, 2.0),
])
def test_a_clock_jump_mid_move_brakes_and_replans_without_passing_the_target(when_s, jump_s):
    # 8 s: in the cruise; 20 s: in the braking of the 20 m move.  (The old law returned
    # its cached output for ever after a backward jump: +1 m/s, past 21.7 m; restarting
    # the move at once from the fresh estimate passed the target by 57 mm.)  The load is
    # brought to rest first, then moved: that takes longer than the move itself.
    loop = ClockLoop()
    loop.law.set_target(20.0)
    loop.run(when_s)
    assert loop.law.mode in (Mode.CRUISE, Mode.BRAKING, Mode.PLANNED)
    held = loop.commands[-1]
    loop.offset += jump_s
    k = len(loop.commands)
    loop.run(max(40.0 - when_s, 24.0))
    assert any('clock' in e for e in loop.law.events)  # noticed, and the move restarted
    assert np.any(np.array(loop.commands[k:]) != held)  # not frozen
    assert max(loop.positions) <= 20.0 + 0.01
    assert loop.law.mode is Mode.SETTLED
    assert loop.plant.state.trolley_position_m == pytest.approx(20.0, abs=0.01)


def first_stop(to_m, speed_mps, start_s, overlap=True):
    """
    Move 20 m while hoisting 10 m -> ``to_m`` from ``start_s``; return the first stop.

    The first stop is when the law's braking or plan has ended and the trolley is at
    rest: (its position error m, sway amplitude m, the run's record).  ``overlap``: the
    hoist must overlap the braking (checked).
    """
    s = scenario(drive={'velocity_limit_mps': 2.5}, distance=20.0, duration_s=34.0,
                 plant={'hoist': [{'start_s': start_s, 'to_m': to_m,
                                   'speed_mps': speed_mps}]}, seed=2)
    record = run_scenario(s)
    series = record.series
    moving = np.isin(series.mode, ('start', 'cruise', 'braking', 'planned'))
    k_end = int(np.argmax(~moving & (series.t > 1.0)))
    braking = series.t[series.mode == 'braking']
    # The hoist overlaps the braking (which runs from about 20.2 s to 22.9 s), or not.
    end_s = start_s + abs(to_m - 10.0) / speed_mps
    assert (start_s < braking[-1] and end_s > braking[0]) == overlap
    still = np.nonzero(np.abs(series.trolley_velocity_mps[k_end:]) <= 0.001)[0]
    k = k_end + int(still[0])
    return series.trolley_position_m[k] - 20.0, sway_amplitude(series)[k], record


@pytest.mark.parametrize('to_m, speed_mps, start_s', [
    (4.0, 0.5, 17.2), (4.0, 0.5, 19.2), (4.0, 1.0, 17.7), (13.0, 0.5, 17.7),
    (13.0, 0.5, 19.2), (16.0, 1.0, 17.2), (16.0, 1.0, 18.7)])
def test_a_hoist_going_on_through_the_braking_lands_within_ten_millimetres(
        to_m, speed_mps, start_s):
    # Issue 8: hoisting during the braking landed 34-53 mm off with up to 51 mm of sway:
    # the braking was planned for one constant length.  Its plan is now checked on the
    # pendulum whose length goes on changing at the measured rate (the Coriolis term
    # included).  Hoists under way when the braking begins and still going at its end;
    # before, these landed 3-47 mm off with 20-63 mm of sway.
    error, sway, record = first_stop(to_m, speed_mps, start_s)
    assert abs(error) <= 0.01
    assert sway <= 0.02
    assert record.metrics.settled
    assert record.metrics.position_error_m <= 0.01


@pytest.mark.parametrize('to_m, start_s', [(7.0, 16.7), (13.0, 16.7)])
def test_a_hoist_that_stopped_just_before_the_braking_lands_within_ten_millimetres(
        to_m, start_s):
    # 3 m at 1 m/s, ended 0.5 s before the braking: the cable-length tracker took 1.4 s
    # to see the hoist stop, so the braking was planned for a hoist going on (17 mm and
    # 24 mm off; 19 mm before the plans knew of hoisting at all).
    error, sway, record = first_stop(to_m, 1.0, start_s, overlap=False)
    assert abs(error) <= 0.01 and sway <= 0.02
    assert record.metrics.settled and record.metrics.position_error_m <= 0.01


@pytest.mark.parametrize('to_m, speed_mps, start_s', [
    pytest.param(7.0, 1.0, 18.2, marks=pytest.mark.xfail(strict=True, reason=(
        'the hoist stops 1.2 s into the braking, which planned for it going on: the '
        'first stop lands 56 mm off with 58 mm of sway (the regulator brings it in)'))),
    pytest.param(13.0, 1.0, 20.7, marks=pytest.mark.xfail(strict=True, reason=(
        'lowering begins half way through the braking: the first stop lands 59 mm off '
        'with 22 mm of sway (the regulator brings it in)')))])
def test_a_hoist_that_starts_or_stops_within_the_braking_lands_within_ten_millimetres(
        to_m, speed_mps, start_s):
    error, sway, record = first_stop(to_m, speed_mps, start_s)
    assert record.metrics.settled and record.metrics.position_error_m <= 0.01
    assert abs(error) <= 0.01 and sway <= 0.02


class TooManyPlans(Exception):
    """The law asked for more plans than a move may need (the run stops there)."""


@pytest.mark.parametrize('stamped', [False, pytest.param(
    True, marks=pytest.mark.xfail(strict=True, raises=TooManyPlans, reason=(
        'the 50 ms told for a sensor that stamps its readings (taken off twice: the law '
        'dates each reading 50 ms before it was taken): re-planned every 0.3 s, "off the '
        'plan by 1 mm and 5-8 mm of sway"')))])
def test_a_late_sensor_on_an_s_curve_drive_does_not_replan_without_end(stamped):
    # Each plan is a fresh minimum-time LP; a real-time worker that needs seconds per
    # plan never delivers one if the law asks again every 0.3 s.  A move needs its plan,
    # a re-plan or two for drift, and the regulator: four is plenty.  S-curve 2 m/s^3
    # (3 m/s^2, 50 ms), the angle 50 ms late and the controller told so, 3 m on 5 m.
    s = scenario(drive={'accel_limit_mps2': 3.0, 'lag_s': 0.05, 'jerk_limit_mps3': 2.0},
                 cable_m=5.0, latency_s=0.05, distance=3.0, duration_s=15.0,
                 angle_stamped=stamped)
    law = AntiSwayController(s.controller)

    def on_sample(t, state, out):
        if len(law.plan_times_s) > 4:
            raise TooManyPlans(f'{len(law.plan_times_s)} plans by t = {t:.2f} s')
    record = run_closed_loop(s.plant, law, s.targets, s.duration_s, s.seed, v_max_mps=1.0,
                             on_sample=on_sample)
    assert record.metrics.settled
