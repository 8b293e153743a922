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
The demo records its run by default: the bag holds the run the demo reports.

The independent reader is the bag itself, read back with ``read_bag``; the expectation
is the demo's own report of what its observer node received.
"""

import json

from antisway_ros import interfaces
from antisway_ros.bag import read_bag
from antisway_ros.cli.demo import main as demo_main
import pytest
import yaml


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / 'short.yaml'
    path.write_text(yaml.safe_dump({
        'name': 'short', 'duration_s': 12.0, 'seed': 4,
        'targets': [{'time_s': 0.0, 'position_m': 4.0}], 'plant': {'cable_length_m': 4.0},
        'controller': {'v_max_mps': 1.0}}))
    return path


def test_the_demo_records_a_new_bag_and_says_how_to_analyse_it(scenario, tmp_path, capsys):
    out = tmp_path / 'bags'
    assert demo_main(['--scenario', str(scenario), '--output-dir', str(out), '--bag-name',
                      'run', '--compression', 'zstd', '--marker-every', '20', '--json',
                      '--hold', '0.5']) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert report['bag'] == str(out / 'run')
    assert f'analyze {out / "run"}' in captured.err
    assert report['controller']['v_max_mps'] == 1.0
    bag = read_bag(out / 'run')
    assert bag.custom_data['antisway_ros.scenario'] == 'short'
    states = bag[interfaces.TRUE_STATE]
    assert len(states) == report['samples']
    last = states[-1][1].header.stamp
    assert last.sec + 1e-9 * last.nanosec == pytest.approx(report['duration_s'], abs=1e-9)
    # Markers every 20th sample, from sample 0.
    assert len(bag[interfaces.MARKERS]) == (report['samples'] - 1) // 20 + 1
    # The name is taken now: a second run is refused rather than overwriting it.
    assert demo_main(['--scenario', str(scenario), '--output-dir', str(out), '--bag-name',
                      'run', '--hold', '0.5']) == 2
    assert 'exists already' in capsys.readouterr().err


def test_no_record_runs_without_a_bag(scenario, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert demo_main(['--scenario', str(scenario), '--no-record', '--hold', '0.5']) == 0
    captured = capsys.readouterr()
    assert 'bag' not in captured.out and 'analyze' not in captured.err
    assert not (tmp_path / 'bags').exists()
