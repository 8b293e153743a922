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
Full moves with the controller and sim_gantry nodes in one executor, on sim time.

The second method is the pure core: :func:`antisway_ros.core.simulator.run_scenario`
on the same scenario.  The lockstep makes the node run the same computation (same
plant, seed, sample timing, call order), so every sample must agree to rounding; the
only difference is time passing through integer nanoseconds on /clock.
"""

import json
import math

from antisway_ros.cli.demo import default_scenario_path, run_in_process
from antisway_ros.cli.demo import main as demo_main
from antisway_ros.core.metrics import THREE_PHASE_EXTRA
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_scenario
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
import yaml

WALL_LIMIT_S = 300.0   # safety net against a hung run, not a timing check
ROUNDING = 1e-9        # s, m, m/s, rad: far above the 1e-14 seen, far below any effect

SERIES_FIELDS = ('t', 'trolley_position_m', 'trolley_velocity_mps', 'sway_angle_rad',
                 'sway_rate_radps', 'cable_length_m', 'cable_rate_mps', 'command_mps',
                 'target_position_m', 'psi', 'phi', 'braking_point_m')


def scenario_file(tmp_path, name, targets, duration_s, **plant):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({
        'name': name, 'duration_s': duration_s, 'seed': 5,
        'targets': [{'time_s': t, 'position_m': x} for t, x in targets],
        'plant': {'cable_length_m': 8.0, **plant}, 'controller': {'v_max_mps': 1.0}}))
    return path


def run_nodes(path):
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        return run_in_process(path, context=ctx, until_settled=False,
                              wall_limit_s=WALL_LIMIT_S)
    finally:
        ctx.try_shutdown()


def assert_same_run(node_run, core_run):
    a, b = node_run.series, core_run.series
    assert len(a.t) == len(b.t)
    for name in SERIES_FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0.0,
                                   atol=ROUNDING, equal_nan=True, err_msg=name)
    assert list(a.mode) == list(b.mode)
    for key, value in core_run.metrics.as_dict().items():
        other = node_run.metrics.as_dict()[key]
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(other), key
        else:
            assert other == pytest.approx(value, rel=0.0, abs=ROUNDING), key


def test_node_run_equals_the_core_run(tmp_path):
    path = scenario_file(tmp_path, 'move_12m', [(0.3, 12.0)], duration_s=20.0)
    node_run = run_nodes(path)
    assert_same_run(node_run, run_scenario(Scenario.load(str(path))))
    # And the move itself is what the theory says: at the target, near the bound
    # D / Vmax + 2.0215 tau0 (THEORY.md Sec. 4), drive lag and sampling included.
    m = node_run.metrics
    tau0 = math.sqrt(8.0 / 9.80665)
    assert m.settled and m.position_error_m < 0.01
    assert m.transfer_time_s == pytest.approx(12.0 + THREE_PHASE_EXTRA * tau0, rel=0.1)
    assert m.residual_sway_m < 0.02


def test_target_change_while_moving(tmp_path):
    # At 4 s the trolley cruises past 3 m toward 12 m; the new target 1 m lies behind:
    # brake to rest, then move back.
    path = scenario_file(tmp_path, 'reverse', [(0.3, 12.0), (4.0, 1.0)], duration_s=22.0)
    node_run = run_nodes(path)
    assert_same_run(node_run, run_scenario(Scenario.load(str(path))))
    s = node_run.series
    assert s.trolley_position_m.max() > 3.0             # it was under way
    assert abs(s.trolley_position_m[-1] - 1.0) < 0.01     # and ends at the new target
    assert np.any(s.command_mps < 0.0)                    # having driven back
    assert node_run.metrics.settled
    amplitude = s.cable_length_m[-100:] * np.abs(np.sin(s.sway_angle_rad[-100:]))
    assert amplitude.max() < 0.02


def test_demo_default_scenario_exists():
    assert default_scenario_path().is_file()
    assert Scenario.load(str(default_scenario_path())).targets


def test_demo_prints_the_summary_as_json(tmp_path, capsys):
    path = scenario_file(tmp_path, 'short', [(0.0, 6.0)], duration_s=15.0)
    assert demo_main(['--scenario', str(path), '--json', '--hold', '1.0', '--no-record']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['scenario'] == 'short' and report['settled'] is True
    assert report['position_error_m'] < 0.01
    # It stopped once settled (plus the hold), before the scenario's 15 s.
    assert report['samples'] < 1501
