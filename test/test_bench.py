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

from antisway_ros.bench.alternatives import (false_settled_samples, METHOD_KEYS,
                                             RecordingController, TimedController)
from antisway_ros.bench.common import BenchSettings, DEFAULT_SCENARIO
from antisway_ros.bench.families import family_cases, MIXED_RATES
from antisway_ros.bench.limits import ISSUE_SOLVER_T_STAR, limit_cases
from antisway_ros.bench.robustness import SWEEPS
from antisway_ros.bench.runner import RESULTS_NAME, run_benchmarks
from antisway_ros.cli.bench import main
from antisway_ros.core.metrics import RunSeries
import numpy as np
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
    assert set(written) == {'meta', 'optimality', 'alternatives', 'robustness', 'compute',
                            'families', 'limits', 'mixed_rate'}
    links = re.findall(r'!\[[^\]]*\]\(([^)]+\.png)\)', markdown)
    assert len(links) == 6 + len(SWEEPS)
    for link in links:
        assert (root / link).is_file(), link
    for heading in ('## 1. Optimality', '## 2. Against the alternatives',
                    '## 3. Off-model cranes', '## 4. Rest to rest: the limit T*',
                    '## 5. Mixed-rate sensors', '## 6. Robustness sweeps',
                    '## 7. Computational figures'):
        assert heading in markdown
    # "bound" is gone: the paper's time is the three-phase time, the limit is T*.
    text = json.dumps(written)
    assert '"bound_s"' not in text and '"excess_over_bound' not in text
    assert 'over the bound' not in markdown and 'bound (s)' not in markdown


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


def test_every_family_case_and_limit_move_is_in_the_results(bench):
    _, results = bench
    rows = results['families']['rows']
    assert [(r['family'], r['label']) for r in rows] == [
        (c.family, c.label) for c in family_cases('tiny')]
    assert rows[0]['family'] == 'nominal'
    for row in rows:
        for run in (row['law'], row['zv']):
            assert run['settled'] == (run['transfer_time_s'] is not None)
        # The ratio is the two transfer times' quotient, where both settled.
        if row['law_over_zv'] is not None:
            assert row['law_over_zv'] == pytest.approx(
                row['law']['transfer_time_s'] / row['zv']['transfer_time_s'])
        assert row['step_cpu_us']['count'] > 0
    summary = results['families']['summary']
    assert summary['cases'] == len(rows)
    assert summary['law_settled'] == sum(r['law']['settled'] for r in rows)
    moves = [(r['distance_m'], r['cable_length_m'], r['v_max_mps'])
             for r in results['limits']['rows']]
    assert moves == limit_cases('tiny')


def test_t_star_matches_the_independent_solver_and_the_velocity_bound(bench):
    _, results = bench
    for row in results['limits']['rows']:
        d, length, v = row['distance_m'], row['cable_length_m'], row['v_max_mps']
        t_star = row['t_star_s']
        # Issue 11's solver (its own discretisation and LP) found these to 0.01 s.
        expected = ISSUE_SOLVER_T_STAR.get((d, length, v))
        if expected is not None:
            assert t_star == pytest.approx(expected, abs=0.015)
        # Any velocity-bounded motion: T - D/Vmax >= 2 |sin(w T / 2)| / w (issue 11).
        w = math.sqrt(G / length)
        assert t_star - d / v >= 2.0 * abs(math.sin(w * t_star / 2.0)) / w - 1e-6
        assert row['lower_bound_s'] <= t_star
        # The three-phase motion is admissible on an ideal drive, not a bound: here it is
        # slower than the limit.
        assert row['three_phase_formula_s'] > t_star


def test_mixed_rate_rows_get_the_readings_at_the_sensor_rates(bench):
    _, results = bench
    rows = results['mixed_rate']['rows']
    in_step, mixed = rows[0], rows[1]
    assert len(in_step['readings_hz']) == 4
    for rate in in_step['readings_hz'].values():
        assert rate == pytest.approx(100.0, rel=0.01)
    angle, velocity, position, cable = MIXED_RATES[0]
    expected = {'sway_angle_rad': angle, 'trolley_velocity_mps': velocity,
                'trolley_position_m': position, 'cable_length_m': cable}
    for name, rate in expected.items():
        assert mixed['readings_hz'][name] == pytest.approx(rate, rel=0.01), name
    # One command per control period whatever the sensors do.
    assert mixed['command_rate_hz'] == pytest.approx(100.0, rel=0.01)


def _series(position_m, amplitude_m, modes):
    n = len(modes)
    length = 10.0
    # A sway at a turning point: amplitude = L sin(theta) (no rate), exact energy aside.
    theta = np.arcsin(np.asarray(amplitude_m, dtype=float) / length)
    return RunSeries(t=np.arange(n) * 0.01, trolley_position_m=np.asarray(position_m, float),
                     trolley_velocity_mps=np.zeros(n), sway_angle_rad=theta,
                     sway_rate_radps=np.zeros(n), cable_length_m=np.full(n, length),
                     cable_rate_mps=np.zeros(n), command_mps=np.zeros(n),
                     mode=np.array(modes), target_position_m=np.full(n, 20.0),
                     g_mps2=G, v_max_mps=1.0)


def test_false_settled_counts_only_settled_samples_outside_the_tolerances():
    modes = ['braking', 'settled', 'settled', 'settled', 'settled']
    position = [19.0, 20.015, 20.005, 20.0, 20.0]   # 15 mm off in the first settled sample
    amplitude = [0.5, 0.0, 0.0, 0.03, 0.001]        # 30 mm of sway in the third
    assert false_settled_samples(_series(position, amplitude, modes), 0.01, 0.02) == 2
    assert false_settled_samples(_series(position, amplitude, modes), 0.02, 0.04) == 0


class _PlansEverything:
    """A controller that says each step was all inline planning."""

    plan_times_s = (1.5,)
    planning_in_step_s = 3600.0

    def set_target(self, position_m, t):
        pass

    def step(self, measurements, t):
        return measurements


def test_timed_controller_takes_inline_planning_out_of_the_step():
    timer = TimedController(_PlansEverything())
    assert timer.step('sample', 0.0) == 'sample'
    summary = timer.summary()
    assert timer.cpu_s == [0.0] and timer.wall_s == [0.0]
    assert summary['plan_times_s'] == [1.5]


def test_timed_controller_over_a_recorder_still_takes_the_planning_out():
    # The off-model runs time a recorder around the law (its inputs are replayed
    # afterwards): the recorder hid the law's planning, and a run's max was its
    # longest plan (5 s) instead of its longest step.
    recorder = RecordingController(_PlansEverything())
    timer = TimedController(recorder)
    assert timer.step('sample', 0.0) == 'sample'
    assert timer.cpu_s == [0.0] and timer.wall_s == [0.0]
    assert timer.summary()['plan_times_s'] == [1.5]
    assert recorder.events == [('step', 0.0, 'sample')]
