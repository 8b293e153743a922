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
The benchmark in its tiny profile: what it writes, and properties its numbers must have.

No timing is asserted.  The sanity checks compare the benchmark's figures with
expectations worked out here independently: closed-form pendulum numbers and the LP
minimum time, a method that shares no code with the switch lines.
"""

import json
import math
from pathlib import Path
import re

from antisway_ros.bench.alternatives import METHOD_KEYS
from antisway_ros.bench.common import BenchSettings, DEFAULT_SCENARIO
from antisway_ros.bench.robustness import SWEEPS
from antisway_ros.bench.runner import RESULTS_NAME, run_benchmarks
from antisway_ros.cli.bench import main
import pytest

G = 9.80665


def _strict(text: str):
    """Parse JSON that must not contain NaN or Infinity."""
    def refuse(name):
        raise ValueError(f'non-standard JSON constant {name}')
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope='module')
def bench(tmp_path_factory):
    """Run the tiny benchmark once into a temporary folder: (root, results)."""
    root = tmp_path_factory.mktemp('bench')
    results = run_benchmarks(BenchSettings.tiny(workers=2), DEFAULT_SCENARIO,
                             root / 'docs' / 'bench', root / 'BENCHMARKS.md')
    return root, results


def test_writes_the_markdown_json_and_every_plot_it_links(bench):
    root, results = bench
    markdown = (root / 'BENCHMARKS.md').read_text(encoding='utf-8')
    written = _strict((root / 'docs' / 'bench' / RESULTS_NAME).read_text(encoding='utf-8'))
    assert written == results
    assert set(written) == {'meta', 'optimality', 'alternatives', 'robustness', 'compute'}
    links = re.findall(r'!\[[^\]]*\]\(([^)]+\.png)\)', markdown)
    assert len(links) == 4 + len(SWEEPS)
    for link in links:
        assert (root / link).is_file(), link
    for heading in ('## 1. Optimality', '## 2. Against the alternatives',
                    '## 3. Robustness', '## 4. Computational figures'):
        assert heading in markdown


def test_json_sections_hold_every_method_sweep_and_figure(bench):
    _, results = bench
    assert [r['method'] for r in results['alternatives']['rows']] == list(METHOD_KEYS)
    assert [s['key'] for s in results['robustness']['sweeps']] == [s.key for s in SWEEPS]
    for sweep in results['robustness']['sweeps']:
        methods = {c['method'] for c in sweep['cases']}
        assert methods == set(METHOD_KEYS)
    for mode in ('start', 'braking'):
        assert set(results['optimality']['summary'][mode]) >= {'exact', 'pwl', 'pwl_dead_zone'}
        assert len(results['optimality']['states'][mode]) == 3
        assert len(results['optimality']['near_nominal'][mode]) == 3
    compute = results['compute']
    assert compute['law_step']['law_exact']['step_us']['count'] > 0
    assert compute['simulator']['closed_loop_real_time_factor'] > 0
    assert compute['bag']['messages'] > 0
    # The analysis of the run's bag reproduces the metrics of the core run exactly.
    assert compute['bag']['analysis_matches_core'] is True
    assert 'skipped' in compute['ros']  # the tiny profile leaves ROS out


def test_lp_minimum_of_the_nominal_start_is_the_closed_form_time(bench):
    _, results = bench
    # From rest to (1, 0): arcs u = +1 then u = -1, acos(1/4) + acos(7/8) (THEORY.md Sec. 4).
    expected = math.acos(0.25) + math.acos(0.875)
    for mode in ('start', 'braking'):
        assert results['optimality']['nominal'][mode]['t_min'] == pytest.approx(expected,
                                                                                rel=1e-3)


def test_exact_lines_are_within_one_percent_of_the_lp_minimum(bench):
    _, results = bench
    radius = BenchSettings.tiny().relay_tolerance
    for mode in ('start', 'braking'):
        for row in results['optimality']['states'][mode]:
            assert row['t_min'] is not None and row['exact'] is not None
            # Arriving anywhere in the arrival radius may save up to about radius tau0.
            assert row['exact'] >= row['t_min'] - radius
            assert row['exact'] <= 1.01 * row['t_min'], row


def test_velocity_step_sways_as_a_linear_pendulum_and_far_more_than_the_law(bench):
    _, results = bench
    rows = {r['method']: r for r in results['alternatives']['rows']}
    sc = results['alternatives']['scenario']
    tau0 = math.sqrt(sc['cable_length_m'] / G)
    coast = sc['distance_m'] / sc['v_max_mps']
    # Two velocity steps of Vmax, D/Vmax apart, each start a swing of amplitude Vmax tau0;
    # the drive's short ramp and lag filter them by well under 5 %.
    expected = 2.0 * sc['v_max_mps'] * tau0 * abs(math.sin(coast / (2.0 * tau0)))
    assert rows['step']['residual_sway_m'] == pytest.approx(expected, rel=0.05)
    assert rows['law_exact']['settled']
    assert rows['step']['residual_sway_m'] > 20.0 * rows['law_exact']['residual_sway_m']


def test_bad_reference_scenario_is_refused_before_anything_is_written(tmp_path, capsys):
    missing = tmp_path / 'no_such.yaml'
    status = main(['--scenario', str(missing), '--output-dir', str(tmp_path / 'out'),
                   '--markdown', str(tmp_path / 'B.md'), '--no-ros'])
    assert status == 2
    assert str(missing) in capsys.readouterr().err
    assert sorted(p.name for p in Path(tmp_path).iterdir()) == []


@pytest.mark.parametrize('argv', [['--workers', '0'], ['--seed', '-1'], ['--seed', 'x']])
def test_bad_arguments_exit_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert 'must be an integer' in capsys.readouterr().err
