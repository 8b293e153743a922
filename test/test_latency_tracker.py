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
The angle sensor's latency, identified from the first start (a sensor stamping on arrival).

The expectation is the plant's own configured delay of the sway-angle channel (the
plant delivers each reading that much after it took it), and the ZV shaper's transfer
time on the same crane for the claim that the law is not beaten by an open-loop shaper.
"""

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.law import AntiSwayController
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.shapers import ZVShaper
from antisway_ros.core.simulator import run_scenario
import pytest


def late_sensor(latency_s, cable_m=10.0, controller=None):
    return Scenario.from_dict({
        'name': 'late', 'duration_s': 40.0, 'seed': 3,
        'targets': [{'time_s': 0.5, 'position_m': 20.0}],
        'plant': {'cable_length_m': cable_m,
                  'sensors': {'sway_angle_rad': {'latency_s': latency_s, 'stamped': False}}},
        'controller': dict({'v_max_mps': 1.0}, **(controller or {}))})


# On a long cable the start's answer is small against the angle noise: a coarser fit.
@pytest.mark.parametrize('latency_s, cable_m, tolerance_s', [
    (0.03, 10.0, 0.004), (0.1, 3.0, 0.004), (0.06, 30.0, 0.01)])
def test_an_unconfigured_angle_latency_is_found_in_the_first_start(latency_s, cable_m,
                                                                   tolerance_s):
    scenario = late_sensor(latency_s, cable_m)
    law = AntiSwayController(scenario.controller)
    record = run_scenario(scenario, law)
    assert law.identified_angle_latency_s == pytest.approx(latency_s, abs=tolerance_s)
    m = record.metrics
    assert m.settled and m.position_error_m < 0.01 and m.residual_sway_m < 0.02
    zv = run_scenario(scenario, ZVShaper(scenario.controller)).metrics
    assert m.transfer_time_s <= zv.transfer_time_s


def test_a_sensor_on_time_is_left_alone():
    scenario = late_sensor(0.0)
    law = AntiSwayController(scenario.controller)
    run_scenario(scenario, law)
    assert law.identified_angle_latency_s == 0.0
    assert not any('later than configured' in e for e in law.events)


def test_a_configured_latency_leaves_nothing_to_find():
    scenario = late_sensor(0.08, controller={'angle_latency_s': 0.08})
    law = AntiSwayController(scenario.controller)
    assert run_scenario(scenario, law).metrics.settled
    assert law.identified_angle_latency_s == 0.0


def test_without_the_identification_a_late_sensor_costs_time():
    # The defect the identification fixes: 60 ms unconfigured, identification off.
    scenario = late_sensor(0.06, controller={'latency_identification': False})
    slow = run_scenario(scenario, AntiSwayController(scenario.controller)).metrics
    found = run_scenario(late_sensor(0.06)).metrics
    assert found.transfer_time_s < slow.transfer_time_s - 1.0
    assert isinstance(ControllerConfig().latency_identification, bool)


@pytest.mark.parametrize('latency_s', [0.03, 0.1])
def test_an_unconfigured_position_latency_is_found_in_the_first_move(latency_s):
    # A position encoder read late and stamped on arrival: it lags the integrated speed
    # by speed x delay; uncompensated the braking lands ~30 mm per 30 ms short of the
    # target and the regulator brings it in (26.3 s on the mixed-rate crane).
    scenario = Scenario.from_dict({
        'name': 'late_position', 'duration_s': 40.0, 'seed': 3,
        'targets': [{'time_s': 0.5, 'position_m': 20.0}],
        'plant': {'cable_length_m': 10.0, 'sensors': {
            'trolley_position_m': {'latency_s': latency_s, 'stamped': False}}},
        'controller': {'v_max_mps': 1.0}})
    law = AntiSwayController(scenario.controller)
    m = run_scenario(scenario, law).metrics
    assert law.identified_position_latency_s == pytest.approx(latency_s, abs=0.005)
    assert m.settled and m.position_error_m < 0.01
    assert m.transfer_time_s <= run_scenario(scenario, ZVShaper(scenario.controller)) \
        .metrics.transfer_time_s
