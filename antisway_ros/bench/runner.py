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
"""Run every benchmark section and write the markdown, the plots and the JSON."""

import datetime
import json
import os
from pathlib import Path
import random
import time
from typing import Callable, Dict, List, Union

import yaml

from .alternatives import plot_alternatives, run_alternatives
from .common import BenchSettings, machine_info, Pool, source_version
from .compute import bag_throughput, simulator_speed, time_law_steps
from .families import plot_families, run_families, run_mixed_rate
from .limits import plot_limits, run_limits
from .optimality import plot_optimality, run_optimality
from .report import render_markdown
from .robustness import plot_robustness, run_robustness
from ..cli.simulate import json_ready
from ..core.errors import ScenarioError
from ..core.scenario import Scenario

__all__ = ['run_benchmarks', 'RESULTS_NAME', 'PLOT_PATTERNS']

#: Name of the raw results file in the output folder.
RESULTS_NAME = 'results.json'
#: Sections finished so far by a run under way (``--resume`` takes them up); removed
#: when the run completes.
PARTIAL_NAME = 'results.partial.json'
#: Sections a resumed run may take from the partial file (the others are cheap and
#: give the plots and the timings data that is not in the JSON).
RESUMABLE = ('optimality', 'families', 'mixed_rate', 'limits', 'robustness')
#: The files the benchmark writes into its output folder (stale ones are removed).
PLOT_PATTERNS = ('optimality_*.png', 'alternatives_*.png', 'robustness_*.png',
                 'families_*.png', 'limits_*.png')
#: Laws whose step time is measured.
TIMED_LAWS = ('law_exact', 'law_pwl', 'paper_exact')


def _isolate_ros() -> None:
    """
    Put this run's ROS traffic on a domain discovered on this host only.

    A ROS_DOMAIN_ID already set (a machine shared with other ROS jobs) is kept; else a
    random one is drawn.
    """
    if not os.environ.get('ROS_DOMAIN_ID'):
        os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 101))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_STATIC_PEERS'] = ''


def _load_base(path: Path) -> dict:
    """Read the reference scenario as a dict (validated by loading it once)."""
    Scenario.load(str(path))
    with open(path, encoding='utf-8') as f:
        data = yaml.safe_load(f)
    data.setdefault('name', path.stem)
    return data


def _same_run(settings: BenchSettings, scenario_path: Path) -> dict:
    """Return what a partial file must match to be resumed: settings, scenario, code."""
    kept = {k: v for k, v in settings.as_dict().items() if k not in ('workers', 'ros')}
    return {'settings': kept, 'reference_scenario': str(scenario_path),
            'source': source_version()}


def _load_partial(path: Path, key: dict) -> Dict[str, dict]:
    """Return the finished sections of a partial file made by the same run, else {}."""
    try:
        data = json.loads(path.read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return {}
    if data.get('key') != json.loads(json.dumps(json_ready(key))):
        return {}
    return {k: v for k, v in data.get('sections', {}).items() if k in RESUMABLE}


def run_benchmarks(settings: BenchSettings, scenario_path: Union[str, Path],
                   out_dir: Union[str, Path], markdown_path: Union[str, Path],
                   log: Callable[[str], None] = lambda text: None,
                   resume: bool = False) -> dict:
    """
    Run the benchmarks of ``settings``; write the markdown, the plots and the JSON.

    ``out_dir`` receives the PNGs and ``results.json`` (stale benchmark PNGs there are
    removed first); ``markdown_path`` is the report, which links the plots relative to
    itself.  Each finished section is saved at once in ``results.partial.json``; with
    ``resume`` the sections found there from an interrupted run with the same
    settings, reference scenario and code commit are taken up instead of run again
    (their section runtimes are those of the run that made them).  Returns the results
    (as written to the JSON).  Raises ScenarioError for a bad reference scenario.
    """
    import matplotlib
    matplotlib.use('Agg')

    started = time.perf_counter()
    scenario_path = Path(scenario_path)
    if not scenario_path.is_file():
        raise ScenarioError(f'{scenario_path}: no such reference scenario file')
    base = _load_base(scenario_path)
    scenario = Scenario.from_dict(base, default_name=base['name'])
    out_dir, markdown_path = Path(out_dir), Path(markdown_path)
    out_dir.mkdir(parents=True, exist_ok=True)
    markdown_path.parent.mkdir(parents=True, exist_ok=True)
    for pattern in PLOT_PATTERNS:
        for stale in out_dir.glob(pattern):
            stale.unlink()
    results: Dict[str, dict] = {'meta': {
        'date': datetime.datetime.now().astimezone().isoformat(timespec='seconds'),
        'settings': settings.as_dict(), 'reference_scenario': str(scenario_path),
        'machine': machine_info(), 'source': source_version()}}
    section_s: Dict[str, float] = {}
    partial_path = out_dir / PARTIAL_NAME
    key = _same_run(settings, scenario_path)
    done = _load_partial(partial_path, key) if resume else {}
    partial = {'key': key, 'sections': dict(done)}

    def timed(name: str, fn, *args):
        if name in done:
            log(f'bench: {name} taken from {partial_path}')
            section_s[name] = done[name]['runtime_s']
            return done[name]['value']
        log(f'bench: {name} ...')
        t0 = time.perf_counter()
        value = fn(*args)
        section_s[name] = time.perf_counter() - t0
        log(f'bench: {name} done in {section_s[name]:.1f} s')
        if name in RESUMABLE:
            # JSON round trip: a resumed section is exactly what a fresh one writes.
            value = json.loads(json.dumps(json_ready(value)))
            partial['sections'][name] = {'value': value, 'runtime_s': section_s[name]}
            partial_path.write_text(json.dumps(json_ready(partial)) + '\n', encoding='utf-8')
        return value

    with Pool(settings.workers) as pool:
        alternatives, extras = timed('alternatives', run_alternatives, base, base['name'], pool)
        results['alternatives'] = alternatives
        results['families'] = timed('families', run_families, base, settings.profile, pool)
        results['mixed_rate'] = timed('mixed_rate', run_mixed_rate, base, settings.profile,
                                      pool)
        results['limits'] = timed('limits', run_limits, base, settings.profile, pool)
        results['optimality'] = timed('optimality', run_optimality, settings, pool)
        results['robustness'] = timed('robustness', run_robustness, base, settings.profile,
                                      pool)
    # Timings run last, in this process alone, with the worker processes gone.
    results['compute'] = timed('compute', _compute, settings, scenario, scenario_path, extras)

    log('bench: plots ...')
    plots: Dict[str, List[str]] = {
        'optimality': plot_optimality(results['optimality'], out_dir),
        'alternatives': plot_alternatives(results['alternatives'], extras, out_dir),
        'robustness': plot_robustness(results['robustness'], out_dir),
        'families': plot_families(results['families'], out_dir),
        'limits': plot_limits(results['limits'], out_dir),
    }
    results['meta']['plots'] = plots
    results['meta']['section_runtime_s'] = section_s
    results['meta']['runtime_s'] = time.perf_counter() - started
    results = json_ready(results)
    (out_dir / RESULTS_NAME).write_text(json.dumps(results, indent=1) + '\n', encoding='utf-8')
    if partial_path.exists():
        partial_path.unlink()
    plot_dir = os.path.relpath(out_dir.resolve(), markdown_path.resolve().parent)
    markdown_path.write_text(render_markdown(results, Path(plot_dir).as_posix(), plots),
                             encoding='utf-8')
    log(f'bench: wrote {markdown_path}, {out_dir / RESULTS_NAME} and '
        f'{sum(len(v) for v in plots.values())} plots in {results["meta"]["runtime_s"]:.0f} s')
    return results


def _compute(settings: BenchSettings, scenario: Scenario, scenario_path: Path,
             extras: dict) -> dict:
    out = {'law_step': {key: time_law_steps(extras['events'][key], scenario, key,
                                            settings.step_replays)
                        for key in TIMED_LAWS if key in extras['events']},
           'simulator': simulator_speed(scenario, settings.speed_repeats),
           'bag': _bag(scenario)}
    out['ros'] = _ros(settings, scenario_path)
    return out


def _bag(scenario: Scenario) -> dict:
    try:
        return bag_throughput(scenario)
    except ImportError as err:  # the bag modules or their libraries are not installed
        return {'skipped': f'cannot import the bag modules ({err})'}


def _ros(settings: BenchSettings, scenario_path: Path) -> dict:
    if not settings.ros:
        return {'skipped': 'not requested (--no-ros or the tiny profile)'}
    from .ros_bench import ros_unavailable, run_ros_benchmarks
    reason = ros_unavailable()
    if reason:
        return {'skipped': reason}
    _isolate_ros()
    return run_ros_benchmarks(str(scenario_path), settings.ros_samples)
