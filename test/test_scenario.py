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
"""Scenario files: every shipped one loads; every malformed one names its field."""

import glob
import json
import math

from antisway_ros.cli.simulate import main as simulate_main
from antisway_ros.core.errors import ScenarioError
from antisway_ros.core.scenario import Scenario
import pytest
import yaml

SHIPPED = sorted(glob.glob('config/scenarios/*.yaml'))
BASE = {'targets': [{'time_s': 0.5, 'position_m': 5.0}]}


def test_every_shipped_scenario_loads():
    assert len(SHIPPED) >= 2
    for path in SHIPPED:
        scenario = Scenario.load(path)
        assert scenario.targets and scenario.duration_s > 0


def test_fields_reach_the_plant_and_the_controller():
    s = Scenario.from_dict({**BASE, 'seed': 4, 'plant': {
        'cable_length_m': 7.5, 'drive': {'lag_s': 0.1, 'accel_limit_mps2': 2.0},
        'sensors': {'rate_hz': 50, 'cable_length_scale_error': 0.2},
        'hoist': [{'start_s': 1.0, 'to_m': 5.0, 'speed_mps': 0.25}],
        'gusts': [{'start_s': 2.0, 'duration_s': 1.0, 'force_n': 300.0}]},
        'controller': {'v_max_mps': 0.8}})
    assert s.seed == 4 and s.plant.cable_length_m == 7.5
    assert s.plant.sensors.rate_hz == 50.0 and s.plant.sensors.cable_length_scale_error == 0.2
    assert s.plant.hoist[0].to_m == 5.0 and s.plant.gusts[0].force_n == 300.0
    # The controller is told the plant's drive unless the file says otherwise.
    assert s.controller.drive_lag_s == 0.1 and s.controller.drive_accel_limit_mps2 == 2.0
    assert s.controller.v_max_mps == 0.8


def test_the_crane_families_reach_the_plant_and_the_controller():
    s = Scenario.from_dict(yaml.safe_load("""
        targets: [{time_s: 0.5, position_m: 5.0}]
        control_rate_hz: 50
        plant:
          drive: {jerk_limit_mps3: 8.0, accel_limit_mps2: 2.0}
          rigging: {length_m: 1.5, mass_ratio: 5, angle_rad: 0.01}
          sensors:
            rate_hz: 100
            angle_noise_rad: 0.001
            sway_angle_rad: {rate_hz: 25, phase_s: 0.004, latency_s: 0.06, stamped: false}
            trolley_position_m: {noise: 0.002, bias: 0.01}
            sway_rate_radps: {rate_hz: 200}
          dropouts: [{start_s: 2, duration_s: 0.5, measurement: trolley_velocity_mps},
                     {start_s: 3, duration_s: 0.1}]
          glitches: [{time_s: 1.0, measurement: sway_angle_rad, value: .nan},
                     {time_s: 1.5, measurement: trolley_position_m, value: 1.0e+6}]
        """))
    assert s.control_rate_hz == 50.0
    assert s.plant.drive.jerk_limit_mps3 == 8.0
    assert (s.plant.rigging.length_m, s.plant.rigging.mass_ratio) == (1.5, 5.0)
    assert s.plant.rigging.angle_rad == 0.01 and s.plant.rigging.rate_radps is None
    angle = s.plant.sensors.sensor('sway_angle_rad')
    assert (angle.rate_hz, angle.phase_s, angle.latency_s, angle.stamped, angle.noise) == (
        25.0, 0.004, 0.06, False, 0.001)
    position = s.plant.sensors.sensor('trolley_position_m')
    assert (position.rate_hz, position.noise, position.bias) == (100.0, 0.002, 0.01)
    assert s.plant.sensors.has('sway_rate_radps')
    assert [(d.measurement, d.start_s) for d in s.plant.dropouts] == [
        ('trolley_velocity_mps', 2.0), ('sway_angle_rad', 3.0)]
    assert math.isnan(s.plant.glitches[0].value) and s.plant.glitches[1].value == 1.0e6
    # The controller is told the plant's jerk limit, but not its sensors' latencies: it
    # knows a latency only if told.
    assert s.controller.drive_jerk_limit_mps3 == 8.0
    assert s.controller.angle_latency_s == 0.0
    told = Scenario.from_dict({**BASE, 'plant': {'drive': {'jerk_limit_mps3': 8.0}},
                               'controller': {'drive_jerk_limit_mps3': 20.0,
                                              'angle_latency_s': 0.06}})
    assert told.controller.drive_jerk_limit_mps3 == 20.0
    assert told.controller.angle_latency_s == 0.06
    plain = Scenario.from_dict(BASE)
    assert plain.control_rate_hz is None and plain.plant.rigging is None
    assert math.isinf(plain.controller.drive_jerk_limit_mps3)


def test_an_ideal_drive_is_written_as_inf():
    s = Scenario.from_dict(yaml.safe_load(
        'targets: [{time_s: 0, position_m: 1}]\nplant: {drive: {accel_limit_mps2: .inf}}'))
    assert math.isinf(s.plant.drive.accel_limit_mps2)


@pytest.mark.parametrize('data,match', [
    ([1, 2], 'mapping'),
    ({'targets': []}, 'at least one'),
    ({}, 'targets is required'),
    ({**BASE, 'colour': 'red'}, 'unknown field.*colour'),
    ({**BASE, 'duration_s': -1}, 'duration_s'),
    ({**BASE, 'seed': 1.5}, 'seed'),
    ({'targets': [{'time_s': 0.0}]}, r'targets\[0\] needs position_m'),
    ({'targets': [{'time_s': 0.0, 'position_m': 500.0}]}, 'rail limits'),
    ({**BASE, 'plant': {'cable_length_m': 0.0}}, 'plant.cable_length_m'),
    ({**BASE, 'plant': {'cable_length_m': 'long'}}, 'plant.cable_length_m'),
    ({**BASE, 'plant': {'drive': [1]}}, 'plant.drive must be a mapping'),
    ({**BASE, 'plant': {'drive': {'lag_s': math.nan}}}, 'plant.drive.lag_s'),
    ({**BASE, 'plant': {'sensors': {'rate_hz': 0}}}, 'plant.sensors.rate_hz'),
    ({**BASE, 'plant': {'hoist': [{'start_s': 1.0, 'to_m': 5.0, 'speed_mps': 1.0},
                                  {'start_s': 2.0, 'to_m': 8.0, 'speed_mps': 1.0}]}},
     r'hoist\[1\].start_s'),
    ({**BASE, 'plant': {'gusts': {'start_s': 1}}}, 'plant.gusts must be a list'),
    ({**BASE, 'controller': {'switch_line': 'spline'}}, 'controller.switch_line'),
    ({**BASE, 'controller': {'vmax': 1.0}}, 'unknown parameter.*vmax'),
    ({**BASE, 'tolerances': {'sway_m': 0}}, 'tolerances.sway_m'),
    ({**BASE, 'control_rate_hz': 0}, r'control_rate_hz = 0 is outside \[1, 10000\] Hz'),
    ({**BASE, 'control_rate_hz': 'fast'}, 'control_rate_hz must be a number'),
    ({**BASE, 'plant': {'drive': {'jerk_limit_mps3': 0}}}, 'plant.drive.jerk_limit_mps3'),
    ({**BASE, 'controller': {'drive_jerk_limit_mps3': -1}}, 'controller.drive_jerk_limit_mps3'),
    ({**BASE, 'plant': {'rigging': [1]}}, 'plant.rigging must be a mapping'),
    ({**BASE, 'plant': {'rigging': {'length_m': 1.0}}}, 'plant.rigging needs mass_ratio'),
    ({**BASE, 'plant': {'rigging': {'length_m': 0, 'mass_ratio': 5}}},
     r'plant.rigging.length_m = 0 is outside \(0, 100\] m'),
    ({**BASE, 'plant': {'rigging': {'length_m': 1, 'mass_ratio': 5, 'hook_kg': 50}}},
     r'plant.rigging: unknown parameter\(s\) hook_kg'),
    ({**BASE, 'plant': {'sensors': {'hook_angle': {}}}},
     r'plant.sensors: unknown parameter\(s\) hook_angle.*sway_angle_rad'),
    ({**BASE, 'plant': {'sensors': {'sway_angle_rad': 5}}},
     'plant.sensors.sway_angle_rad must be a mapping'),
    ({**BASE, 'plant': {'sensors': {'sway_angle_rad': {'latency_s': 2}}}},
     r'plant.sensors.sway_angle_rad.latency_s = 2 is outside \[0, 1\] s'),
    ({**BASE, 'plant': {'sensors': {'sway_angle_rad': {'stamped': 'no'}}}},
     'plant.sensors.sway_angle_rad.stamped must be true or false'),
    ({**BASE, 'plant': {'sensors': {'sway_angle_rad': {'noise': 2}}}},
     r'plant.sensors.sway_angle_rad.noise = 2 is outside \[0, 1\] rad'),
    ({**BASE, 'plant': {'sensors': {'trolley_position_m': {'rate_hz': 10, 'phase_s': 0.1}}}},
     r'plant.sensors.trolley_position_m.phase_s = 0.1 s must be less than one period'),
    ({**BASE, 'plant': {'sensors': {'angle_noise_rad': 0.001,
                                    'sway_angle_rad': {'noise': 0.002}}}},
     'angle_noise_rad and plant.sensors.sway_angle_rad.noise both set'),
    ({**BASE, 'plant': {'sensors': {'trolley_velocity_mps': {'delay_s': 0.1}}}},
     r'plant.sensors.trolley_velocity_mps.unknown parameter\(s\) delay_s'),
    ({**BASE, 'plant': {'glitches': [{'time_s': 1.0, 'measurement': 'sway_angle_rad'}]}},
     r'plant.glitches\[0\] needs value'),
    ({**BASE, 'plant': {'glitches': [{'time_s': 1.0, 'measurement': 'hook', 'value': 1.0}]}},
     r'plant.glitches\[0\].measurement must be one of'),
    ({**BASE, 'plant': {'glitches': [{'time_s': -1.0, 'measurement': 'sway_angle_rad',
                                      'value': 1.0}]}}, r'plant.glitches\[0\].time_s'),
    ({**BASE, 'plant': {'glitches': [{'time_s': 1.0, 'measurement': 'sway_angle_rad',
                                      'value': '1e9'}]}},
     r'plant.glitches\[0\].value must be a number.*write 1.0e\+9'),
    ({**BASE, 'plant': {'glitches': [{'time_s': 1.0, 'measurement': 'sway_rate_radps',
                                      'value': 1.0}]}},
     r'plant.glitches\[0\].measurement .*no such sensor'),
    ({**BASE, 'plant': {'glitches': {'time_s': 1.0}}}, 'plant.glitches must be a list'),
    ({**BASE, 'plant': {'dropouts': [{'start_s': 1.0, 'duration_s': 1.0,
                                      'measurement': 'angle'}]}},
     r'plant.dropouts\[0\].measurement must be one of'),
])
def test_malformed_scenarios_name_the_problem(data, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict(data)


def test_unreadable_and_invalid_files_name_the_file(tmp_path):
    missing = tmp_path / 'none.yaml'
    with pytest.raises(ScenarioError, match='none.yaml.*cannot read'):
        Scenario.load(str(missing))
    broken = tmp_path / 'broken.yaml'
    broken.write_text('targets: [ {time_s: 0\n')
    with pytest.raises(ScenarioError, match='broken.yaml: not valid YAML at line'):
        Scenario.load(str(broken))


@pytest.mark.parametrize('path', SHIPPED)
def test_simulate_prints_json_metrics_for_every_scenario(path, capsys):
    assert simulate_main(['--scenario', path, '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['scenario'] == Scenario.load(path).name
    metrics = out['metrics']
    for key in ('transfer_time_s', 'residual_sway_m', 'position_error_m', 'switch_count',
                'three_phase_time_s', 'start_phase_s', 'braking_phase_s', 'max_sway_m', 'settled'):
        assert key in metrics


def test_simulate_table_and_bad_file(tmp_path, capsys):
    assert simulate_main(['--scenario', SHIPPED[0]]) == 0
    assert 'transfer time' in capsys.readouterr().out
    bad = tmp_path / 'bad.yaml'
    bad.write_text('targets: 3\n')
    assert simulate_main(['--scenario', str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count('\n') == 0 and 'bad.yaml' in err and 'targets must be a list' in err
