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
``analyze BAG [BAG ...] [--json] [--plot DIR] [--scenario FILE] ...``: metrics of recorded runs.

Needs no running ROS.  Each BAG is a rosbag2 (MCAP) folder written by
:mod:`antisway_ros.bag.writer` (the recorder node).  The run is rebuilt as the core's
:class:`~antisway_ros.core.metrics.RunSeries`, one row per control sample as
:func:`antisway_ros.core.simulator.run_closed_loop` makes it (the true state at t_k,
the command and the law's state computed from sample k), and the metrics of
:func:`antisway_ros.core.metrics.compute_metrics` are printed: one table for one bag,
a comparison table with one column per bag for several, or JSON with ``--json``::

    {"bags": [{"bag": path, "name": folder name, "samples": n, "duration_s": s,
               "v_max_mps": ..., "g_mps2": ..., "position_tolerance_m": ...,
               "sway_tolerance_m": ..., "metrics": {as simulate --json}}],
     "errors": [{"bag": path, "error": one line}], "plots": [png paths]}

``--plot DIR`` writes ``DIR/phase_plane.png`` and ``DIR/time_series.png``
(:mod:`antisway_ros.plots`), the bags overlaid.  Vmax, g and the settling tolerances
are not in a bag: they come from ``--scenario FILE`` (its controller, plant and
tolerances), or the options, or the defaults of the controller and the scenario files.

Rows
----
A row is a ``gantry/true_state`` message: ``t`` from its header stamp, the joints
trolley, hoist, sway.  The law's side comes from the decision records on
``antisway/state`` (:mod:`antisway_ros.decisions`), each carrying the stamp of the
sample it decided on, which places it at the latest true state stamped at or before
it: row k holds the command, mode and target of the last decision made on sample k or
before, and the phase point, switch line and braking point of a decision made on
sample k itself (NaN for a sample the controller did not decide on).  Before the first
decision the command is 0 and the mode ''.  When the recorder received a message plays
no part.

Bad input (a missing, truncated or corrupt bag, missing topics, a topic of another
type, malformed messages, a run without a target) is reported in one line on stderr
naming the bag and the problem; the other bags are analysed all the same.  Exit status:
0 when every bag was analysed, 2 when one was not or the arguments are bad.
"""

import argparse
from dataclasses import dataclass
import json
import math
import os
from pathlib import Path
import sys
from typing import List, Optional, Sequence

from .simulate import format_metrics, json_ready
from ..bag.reader import read_bag, RecordedBag, run_series, RUN_TOPICS
from ..core.config import CONTROLLER_PARAMETERS
from ..core.errors import AntiswayError, BagError
from ..core.metrics import compute_metrics, Metrics, POSITION_TOLERANCE, RunSeries, SWAY_TOLERANCE
from ..core.params import check_value
from ..core.scenario import PLANT_PARAMETERS, Scenario
from ..interfaces import CONTROLLER_STATE
from ..plots import plot_phase_plane, plot_time_series

__all__ = ['ANALYSIS_TOPICS', 'BagAnalysis', 'analyze_bag', 'bag_series', 'format_comparison',
           'labels_for', 'main']

#: Topics a bag must have: those of ``bag.reader.run_series`` (true state, decisions).
ANALYSIS_TOPICS = RUN_TOPICS
#: File names of ``--plot DIR``.
PHASE_PLANE_PNG = 'phase_plane.png'
TIME_SERIES_PNG = 'time_series.png'

_V_MAX = next(spec for spec in CONTROLLER_PARAMETERS if spec.name == 'v_max_mps')
_G = next(spec for spec in PLANT_PARAMETERS if spec.name == 'g_mps2')


def bag_series(bag: RecordedBag, *, v_max_mps: float, g_mps2: float) -> RunSeries:
    """
    Rebuild the RunSeries of a recorded run (see the module docstring).

    ``bag`` was read with at least ANALYSIS_TOPICS.  Raises BagError for malformed or
    missing run data.
    """
    series = run_series(bag, v_max_mps=v_max_mps, g_mps2=g_mps2)
    if not bag[CONTROLLER_STATE]:
        raise BagError(f'{bag.path}: no {CONTROLLER_STATE.name} messages (no controller step '
                       'recorded): nothing to measure')
    return series


@dataclass(frozen=True)
class BagAnalysis:
    """One analysed bag: its folder, name, series and metrics."""

    path: Path
    name: str
    series: RunSeries
    metrics: Metrics
    v_max_mps: float
    g_mps2: float
    position_tolerance_m: float
    sway_tolerance_m: float

    def as_dict(self) -> dict:
        """Return the JSON-ready summary (see the module docstring)."""
        return json_ready({
            'bag': str(self.path), 'name': self.name, 'samples': len(self.series.t),
            'duration_s': float(self.series.t[-1] - self.series.t[0]),
            'v_max_mps': self.v_max_mps, 'g_mps2': self.g_mps2,
            'position_tolerance_m': self.position_tolerance_m,
            'sway_tolerance_m': self.sway_tolerance_m, 'metrics': self.metrics.as_dict()})


def analyze_bag(path, *, v_max_mps: float = _V_MAX.default, g_mps2: float = _G.default,
                position_tolerance_m: float = POSITION_TOLERANCE.default,
                sway_tolerance_m: float = SWAY_TOLERANCE.default) -> BagAnalysis:
    """
    Read the bag folder ``path`` and compute its run metrics.

    Raises BagError naming the bag for every problem with it (including a run without
    a target, which has nothing to measure).
    """
    bag = read_bag(path, ANALYSIS_TOPICS)
    series = bag_series(bag, v_max_mps=v_max_mps, g_mps2=g_mps2)
    try:
        metrics = compute_metrics(series, position_tolerance_m, sway_tolerance_m)
    except ValueError as err:
        raise BagError(f'{bag.path}: {err}') from None
    return BagAnalysis(path=bag.path, name=bag.path.name, series=series, metrics=metrics,
                       v_max_mps=v_max_mps, g_mps2=g_mps2,
                       position_tolerance_m=position_tolerance_m,
                       sway_tolerance_m=sway_tolerance_m)


#: Rows of the comparison table: label, metric, scale, format.
_TABLE_ROWS = (
    ('distance, m', 'distance_m', 1.0, '.3f'),
    ('transfer time, s', 'transfer_time_s', 1.0, '.2f'),
    ('  three-phase time D/Vmax + 2.0215 tau0, s', 'three_phase_time_s', 1.0, '.2f'),
    ('  excess over the three-phase time, %', 'excess_over_three_phase', 100.0, '.2f'),
    ('  ZV shaper D/Vmax + pi tau0, s', 'zv_time_s', 1.0, '.2f'),
    ('start phase, s', 'start_phase_s', 1.0, '.2f'),
    ('cruise phase, s', 'cruise_phase_s', 1.0, '.2f'),
    ('braking phase, s', 'braking_phase_s', 1.0, '.2f'),
    ('max sway during the move, mm', 'max_sway_m', 1000.0, '.1f'),
    ('residual sway after the stop, mm', 'residual_sway_m', 1000.0, '.1f'),
    ('position error, mm', 'position_error_m', 1000.0, '.1f'),
    ('relay switchings', 'switch_count', 1, 'd'),
)


def labels_for(analyses: Sequence[BagAnalysis]) -> List[str]:
    """Return a label per bag: its folder name, or its path where folder names repeat."""
    names = [a.name for a in analyses]
    if len(set(names)) == len(names):
        return names
    return [str(a.path) for a in analyses]


def format_comparison(analyses: Sequence[BagAnalysis]) -> str:
    """Return the metrics of several bags as one table, one column per bag."""
    names = labels_for(analyses)
    width = max([10] + [len(name) for name in names])
    label_width = max(len(row[0]) for row in _TABLE_ROWS)

    def line(label, cells):
        return f'{label:<{label_width}}  ' + '  '.join(f'{c:>{width}}' for c in cells)

    lines = [line('', names), line('settled', ['yes' if a.metrics.settled else 'NO'
                                               for a in analyses])]
    for label, key, scale, fmt in _TABLE_ROWS:
        cells = []
        for a in analyses:
            value = getattr(a.metrics, key)
            cells.append('n/a' if isinstance(value, float) and math.isnan(value)
                         else format(value * scale, fmt))
        lines.append(line(label, cells))
    lines.append(line('samples', [str(len(a.series.t)) for a in analyses]))
    return '\n'.join(lines)


def _single_report(analysis: BagAnalysis) -> str:
    series = analysis.series
    return (f'{format_metrics(analysis.name, analysis.metrics.as_dict())}\n'
            f'  {len(series.t)} samples over {series.t[-1] - series.t[0]:.2f} s of '
            f'{analysis.path}')


def _settings(args) -> dict:
    """Vmax, g and tolerances from the options over the scenario over the defaults."""
    values = {'v_max_mps': _V_MAX.default, 'g_mps2': _G.default,
              'position_tolerance_m': POSITION_TOLERANCE.default,
              'sway_tolerance_m': SWAY_TOLERANCE.default}
    if args.scenario is not None:
        scenario = Scenario.load(args.scenario)
        values.update(v_max_mps=scenario.controller.v_max_mps, g_mps2=scenario.plant.g_mps2,
                      position_tolerance_m=scenario.position_tolerance_m,
                      sway_tolerance_m=scenario.sway_tolerance_m)
    for spec, given in ((_V_MAX, args.v_max), (_G, args.gravity),
                        (POSITION_TOLERANCE, args.position_tolerance),
                        (SWAY_TOLERANCE, args.sway_tolerance)):
        if given is not None:
            values[spec.name] = check_value(spec, given)
    return values


def _plot(analyses: Sequence[BagAnalysis], directory: str) -> List[str]:
    os.makedirs(directory, exist_ok=True)
    series = [a.series for a in analyses]
    labels = labels_for(analyses)
    return [str(plot_phase_plane(series, labels, Path(directory) / PHASE_PLANE_PNG)),
            str(plot_time_series(series, labels, Path(directory) / TIME_SERIES_PNG))]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``ros2 run antisway_ros analyze``."""
    parser = argparse.ArgumentParser(
        prog='analyze', description='Print the run metrics of recorded bags (no ROS '
        'needed); several bags give a comparison table.')
    parser.add_argument('bags', nargs='+', metavar='BAG',
                        help='rosbag2 (MCAP) bag folder written by the recorder')
    parser.add_argument('--json', action='store_true', help='print the metrics as JSON')
    parser.add_argument('--plot', metavar='DIR', help=f'write {PHASE_PLANE_PNG} and '
                        f'{TIME_SERIES_PNG} into DIR (created if missing)')
    parser.add_argument('--scenario', metavar='FILE', help='scenario YAML the run was '
                        'made from: Vmax, g and the tolerances are taken from it')
    parser.add_argument('--v-max', type=float, metavar='MPS',
                        help=f'velocity level Vmax, m/s (default {_V_MAX.default:g})')
    parser.add_argument('--gravity', type=float, metavar='MPS2',
                        help=f'gravity, m/s^2 (default {_G.default:g})')
    parser.add_argument('--position-tolerance', type=float, metavar='M',
                        help='settled: trolley within this of the target, m (default '
                        f'{POSITION_TOLERANCE.default:g})')
    parser.add_argument('--sway-tolerance', type=float, metavar='M',
                        help='settled: sway amplitude below this, m (default '
                        f'{SWAY_TOLERANCE.default:g})')
    args = parser.parse_args(argv)
    try:
        settings = _settings(args)
    except AntiswayError as err:
        print(f'analyze: {err}', file=sys.stderr)
        return 2
    analyses, errors = [], []
    for path in args.bags:
        try:
            analyses.append(analyze_bag(path, **settings))
        except AntiswayError as err:
            errors.append({'bag': path, 'error': str(err)})
            print(f'analyze: {err}', file=sys.stderr)
    plots = []
    if args.plot is not None and analyses:
        try:
            plots = _plot(analyses, args.plot)
        except OSError as err:
            errors.append({'bag': None, 'error': f'{args.plot}: cannot write the plots '
                           f'({err.strerror})'})
            print(f'analyze: {errors[-1]["error"]}', file=sys.stderr)
    if args.json:
        print(json.dumps({'bags': [a.as_dict() for a in analyses], 'errors': errors,
                          'plots': plots}, indent=2))
    elif analyses:
        print(_single_report(analyses[0]) if len(analyses) == 1
              else format_comparison(analyses))
        for path in plots:
            print(f'wrote {path}')
    return 2 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
