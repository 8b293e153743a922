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
"""The sample gate: plausibility, freshness at each sensor's own rate, clock jumps."""

import math

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.sample import Reading, Sample
from antisway_ros.core.sample_gate import gate_settings, SampleGate, STALE_PERIODS
import pytest

CONFIG = ControllerConfig(rail_min_m=0.0, rail_max_m=100.0, cable_min_m=0.5,
                          cable_max_m=50.0, max_sway_angle_rad=0.6)


def gate(config=CONFIG):
    return SampleGate(*gate_settings(config))


def sample(t, **values):
    base = {'sway_angle_rad': 0.01, 'trolley_velocity_mps': 0.5, 'trolley_position_m': 10.0,
            'cable_length_m': 10.0}
    base.update(values)
    return Sample(**{name: None if v is None else Reading(v, t) for name, v in base.items()})


def test_good_readings_pass_and_are_new_once():
    g = gate()
    first = g.check(sample(0.0), 0.0)
    assert not first.stale and not first.rejected and not first.missing
    assert all(r.new for r in first.readings.values())
    held = g.check(sample(0.0), 0.01)      # the same readings, one tick later
    assert not any(r.new for r in held.readings.values())
    assert held.readings['trolley_position_m'].value == 10.0


@pytest.mark.parametrize('name, value, words', [
    ('sway_angle_rad', 1e308, 'outside the plausible'),
    ('sway_angle_rad', 3.0, 'outside the plausible'),
    ('sway_angle_rad', math.nan, 'non-finite'),
    ('trolley_velocity_mps', 1e308, 'outside the plausible'),
    ('trolley_velocity_mps', 1e9, 'outside the plausible'),
    ('trolley_velocity_mps', -math.inf, 'non-finite'),
    ('trolley_position_m', 1e6, 'outside the plausible'),
    ('trolley_position_m', -3.0, 'outside the plausible'),
    ('cable_length_m', 0.1, 'outside the plausible'),
    ('cable_length_m', 500.0, 'outside the plausible'),
])
def test_an_absurd_reading_is_rejected_and_the_last_good_one_stays(name, value, words):
    g = gate()
    g.check(sample(0.0), 0.0)
    out = g.check(sample(0.01, **{name: value}), 0.01)
    assert [n for n, _ in out.rejected] == [name]
    assert words in out.rejected[0][1]
    assert out.readings[name].value == sample(0.0).__getattribute__(name).value
    assert not out.readings[name].new
    assert g.rejected_counts()[name] == 1


@pytest.mark.parametrize('name, jump', [
    # Within range, but further than the physics allows in 10 ms (plus noise).
    ('sway_angle_rad', 0.4),        # 3 omega_max theta_max dt + 0.05 = 0.13 rad
    ('trolley_velocity_mps', 0.5),  # 3 x 3 m/s^2 x 0.01 s + 0.1 = 0.19 m/s
    ('trolley_position_m', 1.0),    # 1.7 m/s x 0.01 s + 0.05 = 0.067 m
    ('cable_length_m', 2.0),        # 2 m/s x 0.01 s + 0.05 = 0.07 m
])
def test_a_jump_faster_than_the_physics_is_rejected(name, jump):
    g = gate()
    base = sample(0.0).__getattribute__(name).value
    g.check(sample(0.0), 0.0)
    out = g.check(sample(0.01, **{name: base + jump}), 0.01)
    assert [n for n, _ in out.rejected] == [name] and 'jumped' in out.rejected[0][1]
    # The same change spread over a longer time is plausible.
    later = g.check(sample(3.0, **{name: base + jump}), 3.0)
    assert not later.rejected and later.readings[name].value == base + jump


def test_a_silent_measurement_is_held_then_stale_after_the_timeout():
    g = gate(CONFIG.replaced(measurement_timeout_s=0.2))
    g.check(sample(0.0), 0.0)
    for k in range(1, 20):     # the angle stops after t = 0; the others go on at 100 Hz
        t = 0.01 * k
        s = sample(t)
        s = Sample(Reading(0.01, 0.0), s.trolley_velocity_mps, s.trolley_position_m,
                   s.cable_length_m)
        out = g.check(s, t)
        assert not out.stale and out.readings['sway_angle_rad'].measured_s == 0.0
    out = g.check(s, 0.21)
    assert out.stale == ('sway_angle_rad',)
    assert 'sway_angle_rad' not in out.readings


def test_the_staleness_limit_follows_each_sensors_own_rate():
    # A 5 Hz cable sensor beside 100 Hz others: its readings are 0.2 s apart, which is
    # the timeout itself; its limit is STALE_PERIODS of its own period.
    g = gate(CONFIG.replaced(measurement_timeout_s=0.2))
    for k in range(0, 101):
        t = 0.01 * k
        s = sample(t)
        cable = Reading(10.0, 0.2 * math.floor(t / 0.2 + 1e-9))
        out = g.check(Sample(s.sway_angle_rad, s.trolley_velocity_mps, s.trolley_position_m,
                             cable), t)
        assert not out.stale
    assert g.rate_hz('cable_length_m') == pytest.approx(5.0)
    assert g.rate_hz('sway_angle_rad') == pytest.approx(100.0)
    assert g.stale_limit_s('cable_length_m') == pytest.approx(STALE_PERIODS * 0.2)
    assert g.stale_limit_s('sway_angle_rad') == pytest.approx(0.2)


def test_a_known_latency_is_part_of_the_age_and_of_the_limit():
    g = gate(CONFIG.replaced(angle_latency_s=0.08, measurement_timeout_s=0.2))
    out = g.check(sample(1.0), 1.0)
    assert out.readings['sway_angle_rad'].measured_s == pytest.approx(0.92)
    assert out.readings['trolley_velocity_mps'].measured_s == pytest.approx(1.0)
    assert g.stale_limit_s('sway_angle_rad') == pytest.approx(0.28)


def test_a_measurement_never_heard_is_missing_then_stale():
    g = gate(CONFIG.replaced(measurement_timeout_s=0.2))
    out = g.check(sample(0.0, cable_length_m=None), 0.0)
    assert out.missing == ('cable_length_m',) and not out.stale
    out = g.check(sample(0.25, cable_length_m=None), 0.25)
    assert out.stale == ('cable_length_m',) and not out.missing


@pytest.mark.parametrize('step', [-5.0, -0.01, 2.0])
def test_a_clock_jump_is_reported_and_old_readings_are_not_taken_again(step):
    g = gate()
    g.check(sample(10.0), 10.0)
    out = g.check(sample(10.0), 10.0 + step)
    assert out.clock_jump_s == pytest.approx(step)
    assert not out.readings        # the held readings are from the other time base
    assert set(out.missing) == {'sway_angle_rad', 'trolley_velocity_mps',
                                'trolley_position_m', 'cable_length_m'}
    fresh = g.check(sample(10.0 + step + 0.015), 10.0 + step + 0.015)
    assert fresh.clock_jump_s == 0.0 and not fresh.missing and not fresh.rejected


def test_a_reading_stamped_in_the_future_is_rejected():
    g = gate()
    g.check(sample(0.0), 0.0)
    s = sample(0.01)
    out = g.check(Sample(Reading(0.01, 5.0), s.trolley_velocity_mps, s.trolley_position_m,
                         s.cable_length_m), 0.01)
    assert out.rejected[0][0] == 'sway_angle_rad' and 'ahead' in out.rejected[0][1]
