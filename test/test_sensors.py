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
The plant's sensors: their clocks, latencies, stamps, errors, dropouts and glitches.

Expectations come from the sensors' own numbers (instant k of a sensor is
``phase + k / rate``, delivered ``latency`` later), a trolley moving at constant speed
(its position is ``v t`` exactly), an independent noise generator seeded alike, and
the first version's ``measure()``.
"""

import math

from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.plant import (
    Dropout, GantryPlant, Glitch, PlantConfig, SensorChannel, SensorModel)
from antisway_ros.core.sample import MEASUREMENTS
import numpy as np
import pytest

IDEAL = DriveModel(lag_s=0.0, accel_limit_mps2=math.inf)
SPEED = 0.5
QUIET = {'angle_noise_rad': 0.0, 'velocity_noise_mps': 0.0, 'position_noise_m': 0.0,
         'cable_length_noise_m': 0.0}


def moving(channels=None, seed=0, **plant):
    """Return a plant whose trolley runs at SPEED from x = 0 for ever, without sway."""
    sensors = plant.pop('sensors', None) or SensorModel(**QUIET, channels=channels or {})
    return GantryPlant(PlantConfig(trolley_velocity_mps=SPEED, drive=IDEAL, sensors=sensors,
                                   cable_length_m=8.0, **plant), seed=seed)


def collect(plant, until_s, period=0.01, command=SPEED):
    """Run the plant to ``until_s`` in steps of ``period``; return its readings by name."""
    out = {name: [] for name in MEASUREMENTS}
    for k in range(round(until_s / period) + 1):
        for r in plant.run_to(command, k * period):
            out[r.measurement].append(r)
    return out


def test_each_sensor_reads_on_its_own_clock_and_delivers_after_its_latency():
    channels = {
        'trolley_position_m': SensorChannel(rate_hz=30.0, phase_s=0.01, latency_s=0.02),
        'trolley_velocity_mps': SensorChannel(rate_hz=7.0, phase_s=0.1, latency_s=0.3,
                                              stamped=False),
        'cable_length_m': SensorChannel(rate_hz=10.0, phase_s=0.05)}
    readings = collect(moving(channels), 2.0)
    for name, rate, phase, latency, stamped in (
            ('trolley_position_m', 30.0, 0.01, 0.02, True),
            ('trolley_velocity_mps', 7.0, 0.1, 0.3, False),
            ('cable_length_m', 10.0, 0.05, 0.0, True),
            ('sway_angle_rad', 100.0, 0.0, 0.0, True)):   # the flat rate, in step
        got = readings[name]
        expected = [phase + k / rate for k in range(int((2.0 - phase) * rate + 1e-9) + 1)]
        np.testing.assert_allclose([r.taken_s for r in got], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose([r.delivered_s - r.taken_s for r in got], latency,
                                   rtol=0, atol=1e-12)
        stamps = [r.reading.stamp_s for r in got]
        assert stamps == [r.taken_s if stamped else r.delivered_s for r in got]
    # Each reading is of the state at the instant it was taken.
    for r in readings['trolley_position_m']:
        assert r.reading.value == pytest.approx(SPEED * r.taken_s, abs=1e-12)
    assert {r.reading.value for r in readings['trolley_velocity_mps']} == {SPEED}
    assert {r.reading.value for r in readings['cable_length_m']} == {8.0}
    # No sway-rate sensor unless configured.
    assert readings['sway_rate_radps'] == []


def test_in_step_readings_are_those_of_measure():
    # The default sensors (noise on): run_to's readings at t_k are measure()'s sample at
    # t_k, value for value, stamped t_k.
    a = GantryPlant(PlantConfig(sway_angle_rad=0.1), seed=5)
    b = GantryPlant(PlantConfig(sway_angle_rad=0.1), seed=5)
    held = 0.0
    for k in range(50):
        t = k * 0.01
        m = a.measure()
        got = {r.measurement: r.reading for r in b.run_to(held, t)}
        # The same noise; the states differ by rounding (advance() sums its periods).
        assert [got[name].value for name in MEASUREMENTS[:4]] == pytest.approx([
            m.sway_angle_rad, m.trolley_velocity_mps, m.trolley_position_m, m.cable_length_m],
            rel=0, abs=1e-13)
        assert {r.stamp_s for r in got.values()} == {t}
        held = 0.8 if k > 3 else 0.0
        a.advance(held, 0.01)
    b.run_to(held, 0.5)
    assert b.state.trolley_position_m == pytest.approx(a.state.trolley_position_m, abs=1e-12)


def test_a_reading_is_true_times_one_plus_scale_plus_bias_plus_noise():
    channels = {'trolley_position_m': SensorChannel(noise=0.01, bias=0.1, scale_error=0.05),
                'sway_rate_radps': SensorChannel(noise=0.002, rate_hz=50.0)}
    readings = collect(moving(channels, seed=9, sway_angle_rad=0.05), 0.2)
    # One draw per reading, the sensors due at an instant in MEASUREMENTS order.
    draws = iter(np.random.default_rng(9).standard_normal(1000))
    expected_noise = {name: [] for name in MEASUREMENTS}
    for k in range(21):
        for name, every in (('sway_angle_rad', 1), ('trolley_velocity_mps', 1),
                            ('trolley_position_m', 1), ('cable_length_m', 1),
                            ('sway_rate_radps', 2)):
            if k % every == 0:
                expected_noise[name].append(next(draws))
    for r, n in zip(readings['trolley_position_m'], expected_noise['trolley_position_m']):
        assert r.reading.value == pytest.approx(
            SPEED * r.taken_s * 1.05 + 0.1 + 0.01 * n, abs=1e-12)
    rates = readings['sway_rate_radps']
    assert len(rates) == 11 and rates[1].taken_s == pytest.approx(0.02, abs=1e-15)
    assert rates[0].reading.value == pytest.approx(0.002 * expected_noise['sway_rate_radps'][0],
                                                   abs=1e-15)   # theta' = 0 at t = 0


def test_a_dropout_silences_its_sensor_only_and_keeps_the_noise_stream():
    dropout = Dropout(0.3, 0.2, 'trolley_velocity_mps')
    plain = collect(moving(seed=2, sensors=SensorModel()), 1.0)
    silent = collect(moving(seed=2, sensors=SensorModel(), dropouts=(dropout,)), 1.0)
    taken = [r.taken_s for r in silent['trolley_velocity_mps']]
    assert not any(0.3 - 1e-9 <= t < 0.5 - 1e-9 for t in taken)
    assert len(taken) == len(plain['trolley_velocity_mps']) - 20
    kept = [r for r in plain['trolley_velocity_mps'] if not dropout.covers(r.taken_s)]
    assert kept == silent['trolley_velocity_mps']
    for name in ('sway_angle_rad', 'trolley_position_m', 'cable_length_m'):
        assert plain[name] == silent[name]


def test_measure_reads_nan_for_any_sensor_in_a_dropout():
    p = moving(dropouts=(Dropout(0.0, 1.0, 'cable_length_m'),))
    m = p.measure()
    assert math.isnan(m.cable_length_m) and m.trolley_position_m == 0.0
    assert m.sway_angle_rad == 0.0
    assert not p.available('cable_length_m') and p.angle_available()


def test_a_glitch_replaces_the_first_reading_from_its_time_on():
    glitches = (Glitch(0.305, 'trolley_position_m', 1.0e6),
                Glitch(0.35, 'trolley_velocity_mps', math.nan),   # in a dropout: after it
                Glitch(0.0, 'sway_angle_rad', 3.0))
    dropouts = (Dropout(0.3, 0.2, 'trolley_velocity_mps'),)
    plain = collect(moving(dropouts=dropouts), 1.0)
    glitched = collect(moving(dropouts=dropouts, glitches=glitches), 1.0)

    def changed(name):
        return [(a.taken_s, b.reading.value) for a, b in zip(plain[name], glitched[name])
                if a != b]
    assert changed('trolley_position_m') == [(pytest.approx(0.31), 1.0e6)]
    ((t, value),) = changed('trolley_velocity_mps')
    assert t == pytest.approx(0.5) and math.isnan(value)
    assert changed('sway_angle_rad') == [(0.0, 3.0)]
    assert changed('cable_length_m') == []
    # measure() applies them too, to its first sample at or after their time.
    p = moving(glitches=glitches)
    assert p.measure().sway_angle_rad == 3.0
    assert p.measure().sway_angle_rad == 0.0   # spent
    p.advance(SPEED, 0.31)
    assert p.measure().trolley_position_m == 1.0e6


def test_instants_advance_steps_over_are_not_read():
    p = moving()
    p.advance(SPEED, 0.5)
    first = p.run_to(SPEED, 0.5)
    assert {r.taken_s for r in first} == {0.5} and len(first) == 4
    assert p.next_reading_s() == pytest.approx(0.51)


def test_run_to_refuses_a_time_in_the_past_or_not_a_time():
    p = moving()
    p.run_to(SPEED, 1.0)
    for bad in (0.5, math.nan, 'soon'):
        with pytest.raises(ParameterError, match='t_s'):
            p.run_to(SPEED, bad)
    assert p.run_to(SPEED, 1.0) == []   # now: the readings due were taken already


def test_the_sway_rate_sensor_reads_theta_prime_at_its_instants():
    p = GantryPlant(PlantConfig(sway_angle_rad=0.2, drive=IDEAL, sensors=SensorModel(
        **QUIET, channels={'sway_rate_radps': SensorChannel(rate_hz=20.0)})))
    rates = []
    for k in range(21):
        t = 0.05 * k
        rates += [r for r in p.run_to(0.0, t) if r.measurement == 'sway_rate_radps']
        assert rates[-1].taken_s == pytest.approx(t, abs=1e-15)
        assert rates[-1].reading.value == pytest.approx(p.state.sway_rate_radps, abs=1e-15)
    assert len(rates) == 21 and rates[-1].reading.value < -0.1


@pytest.mark.parametrize('build, match', [
    (lambda: SensorModel(channels={
        'trolley_position_m': SensorChannel(rate_hz=20.0, phase_s=0.05)}),
     r'sensors.trolley_position_m.phase_s = 0.05 s must be less than one period'),
    (lambda: SensorModel(rate_hz=50.0, channels={'sway_angle_rad': SensorChannel(
        phase_s=0.03)}), r'sensors.sway_angle_rad.phase_s'),
    (lambda: SensorModel(channels={'hook_angle': SensorChannel()}), 'must be one of'),
    (lambda: SensorModel(channels={'sway_angle_rad': {'rate_hz': 5.0}}),
     'sensors.sway_angle_rad must be a SensorChannel'),
    (lambda: SensorChannel.from_mapping('sway_angle_rad', {'delay_s': 0.1}, 'x.'),
     r'x.unknown parameter\(s\) delay_s'),
    (lambda: SensorChannel.from_mapping('sway_angle_rad', {'latency_s': -0.1}, 'x.'),
     r'x.latency_s = -0.1 is outside \[0, 1\] s'),
    (lambda: SensorChannel.from_mapping('cable_length_m', {'noise': -1}, 'x.'),
     r'x.noise = -1 is outside \[0, 10\] m'),
    (lambda: SensorChannel.from_mapping('sway_angle_rad', {'rate_hz': 0}, 'x.'),
     r'x.rate_hz = 0 is outside \[1, 10000\] Hz'),
    (lambda: SensorChannel.from_mapping('sway_angle_rad', {'stamped': 'yes'}, 'x.'),
     'x.stamped must be true or false'),
    (lambda: PlantConfig(dropouts=(Dropout(1.0, 1.0, 'sway_rate_radps'),)),
     r'dropouts\[0\].measurement .*no such sensor'),
    (lambda: PlantConfig(dropouts=(Dropout(1.0, 1.0, 'angle'),)),
     r'dropouts\[0\].measurement must be one of'),
    (lambda: PlantConfig(glitches=(Glitch(1.0, 'sway_rate_radps', 1.0),)),
     r'glitches\[0\].measurement .*no such sensor'),
    (lambda: PlantConfig(glitches=(Glitch(math.nan, 'sway_angle_rad', 1.0),)),
     r'glitches\[0\].time_s must be a finite time'),
    (lambda: PlantConfig(glitches=(Glitch(1.0, 'sway_angle_rad', '1e9'),)),
     r'glitches\[0\].value must be a number.*write 1.0e\+9'),
    (lambda: PlantConfig(glitches=(Glitch(1.0, 'sway_angle_rad', True),)),
     r'glitches\[0\].value must be a number'),
])
def test_bad_sensor_settings_name_the_field(build, match):
    with pytest.raises(ParameterError, match=match):
        build()


def test_a_sensor_asked_for_that_the_crane_lacks_is_an_error():
    with pytest.raises(ParameterError, match='no sway_rate_radps sensor'):
        SensorModel().sensor('sway_rate_radps')


def test_a_channel_inherits_what_it_leaves_out():
    model = SensorModel(rate_hz=40.0, angle_noise_rad=0.003, angle_bias_rad=0.01,
                        cable_length_scale_error=0.1,
                        channels={'sway_angle_rad': SensorChannel(latency_s=0.05),
                                  'cable_length_m': SensorChannel(rate_hz=5.0, noise=0.0)})
    angle, cable = model.sensor('sway_angle_rad'), model.sensor('cable_length_m')
    assert (angle.rate_hz, angle.noise, angle.bias, angle.latency_s) == (40.0, 0.003, 0.01, 0.05)
    assert (cable.rate_hz, cable.noise, cable.scale_error) == (5.0, 0.0, 0.1)
    assert not model.in_step and SensorModel(rate_hz=40.0).in_step
