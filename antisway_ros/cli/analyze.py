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
               "pairing": {"gantry/velocity_command": "order" or "time",
                           "antisway/state": "order" or "time"},
               "v_max_mps": ..., "g_mps2": ..., "position_tolerance_m": ...,
               "sway_tolerance_m": ..., "metrics": {as simulate --json}}],
     "errors": [{"bag": path, "error": one line}], "plots": [png paths]}

``--plot DIR`` writes ``DIR/phase_plane.png`` and ``DIR/time_series.png``
(:mod:`antisway_ros.plots`), the bags overlaid.  Vmax, g and the settling tolerances
are not in a bag: they come from ``--scenario FILE`` (its controller, plant and
tolerances), or the options, or the defaults of the controller and the scenario files.

Rows and their pairing
----------------------
A row is a ``gantry/true_state`` message: ``t`` from its header stamp, the joints
trolley, hoist, sway.  The law's side comes from ``antisway/state`` (STATE_FIELDS: mode
code, phase point, switch line, braking point, target) and the command from
``gantry/velocity_command``: one message of each per law step, so mode and target are
paired exactly like the command.  Which sample a step answered is not in the message
(no stamp), and the recorder's receive time does not tell it on sim time: a recorder in
another process stamps a step of sample k with t_k, t_k+1 or, when it falls behind,
tens of samples later.  So steps are paired with samples

* by order — step j answered sample j — when the topic has one message per sample.
  That is the lockstep sim-time run, where the simulated gantry waits for one command
  per sample, and any run that lost no sample; it is exact whatever the recorder's
  clock did.  Also with one message less than samples (the recorder stopped before the
  last answer) unless the receive times place every message in a sample of its own.
* by time otherwise — a step answered the last sample stamped at or before its receive
  time — for runs that lost steps.  On a wall clock this is right to within the
  recorder's latency; on sim time a step may land one sample late, and a run that lost
  a step on sim time while its recorder fell behind cannot be paired exactly at all.

A sample without a step (lost, or before the controller's first step) holds the
previous command, mode and target (what the drive and the law hold), with no phase
point (NaN); before the first step the command is 0 and the mode ''.

Bad input (a missing, truncated or corrupt bag, missing topics, a topic of another
type, malformed messages, a run without a target) is reported in one line on stderr
naming the bag and the problem; the other bags are analysed all the same.  Exit status:
0 when every bag was analysed, 2 when one was not or the arguments are bad.
"""

import argparse
from dataclasses import dataclass, replace
import json
import math
import os
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .simulate import format_metrics, json_ready
from ..bag.reader import read_bag, RecordedBag, run_series, RUN_TOPICS
from ..core.config import CONTROLLER_PARAMETERS
from ..core.errors import AntiswayError, BagError
from ..core.law import Mode, STATE_FIELDS
from ..core.metrics import compute_metrics, Metrics, POSITION_TOLERANCE, RunSeries, SWAY_TOLERANCE
from ..core.params import check_value
from ..core.scenario import PLANT_PARAMETERS, Scenario
from ..interfaces import CONTROLLER_STATE, TRUE_STATE, VELOCITY_COMMAND
from ..plots import plot_phase_plane, plot_time_series

__all__ = ['ANALYSIS_TOPICS', 'BagAnalysis', 'analyze_bag', 'bag_series', 'format_comparison',
           'labels_for', 'main', 'pair_with_samples']

#: Topics a bag must have: those of ``bag.reader.run_series`` and the controller state.
ANALYSIS_TOPICS = RUN_TOPICS + (CONTROLLER_STATE,)
#: File names of ``--plot DIR``.
PHASE_PLANE_PNG = 'phase_plane.png'
TIME_SERIES_PNG = 'time_series.png'

_MODE_NAMES = tuple(mode.value for mode in Mode)
_V_MAX = next(spec for spec in CONTROLLER_PARAMETERS if spec.name == 'v_max_mps')
_G = next(spec for spec in PLANT_PARAMETERS if spec.name == 'g_mps2')


def pair_with_samples(stamps_ns: np.ndarray, log_times_ns: np.ndarray) -> Tuple[np.ndarray, str]:
    """
    Return the sample each message of a topic answered, and how that was decided.

    ``stamps_ns`` are the samples' stamps and ``log_times_ns`` the messages' receive
    times (ns, both increasing).  Returns (index into the samples per message, -1 for
    a message before the first sample; ``'order'`` or ``'time'``), by the rule of the
    module docstring.  Pairing by order also needs every message received no earlier
    than one sample period before its sample (a recorder's sim clock lags by at most
    that), else the messages cannot be one per sample from the first.
    """
    n, m = len(stamps_ns), len(log_times_ns)
    by_time = np.searchsorted(stamps_ns, log_times_ns, side='right') - 1
    if m == 0:
        return by_time, 'time'
    one_per_sample = by_time[0] >= 0 and bool(np.all(np.diff(by_time) > 0))
    period_ns = int(np.median(np.diff(stamps_ns))) if n > 1 else 0
    in_order = m <= n and bool(np.all(log_times_ns >= stamps_ns[:m] - period_ns))
    if in_order and (m == n or (m == n - 1 and not one_per_sample)):
        return np.arange(m), 'order'
    return by_time, 'time'


def _message_at_samples(index: np.ndarray, n: int) -> np.ndarray:
    """
    Return for each of ``n`` samples the index of its message (-1: none).

    ``index`` is the nondecreasing sample index of each message; of several messages
    paired with one sample the last counts (the newest command is the one the drive
    holds).
    """
    at = np.full(n, -1)
    last_of_sample = np.append(index[1:] != index[:-1], True) & (index >= 0)
    at[index[last_of_sample]] = np.nonzero(last_of_sample)[0]
    return at


def _take(values: np.ndarray, at: np.ndarray, fill) -> np.ndarray:
    if len(values) == 0:
        return np.full(len(at), fill, dtype=np.asarray(fill).dtype)
    return np.where(at >= 0, values[np.maximum(at, 0)], fill)


def _state_vectors(bag: RecordedBag) -> np.ndarray:
    messages = bag[CONTROLLER_STATE]
    for j, (_, msg) in enumerate(messages):
        if len(msg.data) != len(STATE_FIELDS):
            raise BagError(f'{bag.path}: {CONTROLLER_STATE.name} message {j} has '
                           f'{len(msg.data)} values, expected {len(STATE_FIELDS)} '
                           f'({", ".join(STATE_FIELDS)})')
    vectors = np.array([msg.data for _, msg in messages], dtype=float)
    vectors = vectors.reshape(len(messages), len(STATE_FIELDS))
    codes = vectors[:, STATE_FIELDS.index('mode_code')]
    bad = np.nonzero(~np.isin(codes, np.arange(len(_MODE_NAMES))))[0]
    if len(bad):
        raise BagError(f'{bag.path}: {CONTROLLER_STATE.name} message {bad[0]} has mode_code '
                       f'{float(codes[bad[0]])!r}, expected a whole number in '
                       f'0..{len(_MODE_NAMES) - 1} ({", ".join(_MODE_NAMES)})')
    return vectors


def bag_series(bag: RecordedBag, *, v_max_mps: float,
               g_mps2: float) -> Tuple[RunSeries, Dict[str, str]]:
    """
    Rebuild the RunSeries of a recorded run (see the module docstring).

    ``bag`` was read with at least ANALYSIS_TOPICS.  Returns the series and, for the
    command and the controller-state topics, how their messages were paired with the
    samples ('order' or 'time').  Raises BagError for malformed or missing run data.
    """
    states = bag[TRUE_STATE]
    for k, (_, msg) in enumerate(states):
        if not len(msg.position) == len(msg.velocity) == len(msg.name):
            raise BagError(f'{bag.path}: {TRUE_STATE.name} message {k} has {len(msg.name)} '
                           f'joint names but {len(msg.position)} positions and '
                           f'{len(msg.velocity)} velocities')
    stamps = np.array([msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                       for _, msg in states], dtype=np.int64)
    backwards = np.nonzero(np.diff(stamps) <= 0)[0]
    if len(backwards):
        raise BagError(f'{bag.path}: {TRUE_STATE.name} stamps do not increase at message '
                       f'{backwards[0] + 1} (two runs in one bag?)')
    vectors = _state_vectors(bag)
    if len(vectors) == 0:
        raise BagError(f'{bag.path}: no {CONTROLLER_STATE.name} messages (no controller step '
                       'recorded): nothing to measure')
    series = run_series(bag, v_max_mps=v_max_mps, g_mps2=g_mps2)
    n = len(stamps)
    pairing = {}

    def paired(spec):
        log_times = np.array([log_time for log_time, _ in bag[spec]], dtype=np.int64)
        index, pairing[spec.name] = pair_with_samples(stamps, log_times)
        return _message_at_samples(index, n)

    commands = np.array([msg.data for _, msg in bag[VELOCITY_COMMAND]], dtype=float)
    command_mps = _take(commands, np.maximum.accumulate(paired(VELOCITY_COMMAND)), 0.0)
    column = {name: vectors[:, i] for i, name in enumerate(STATE_FIELDS)}
    stepped = paired(CONTROLLER_STATE)
    held = np.maximum.accumulate(stepped)
    mode_names = np.array(_MODE_NAMES)[column['mode_code'].astype(int)]
    series = replace(
        series, command_mps=command_mps, mode=_take(mode_names, held, ''),
        target_position_m=_take(column['target_position_m'], held, math.nan),
        **{name: _take(column[name], stepped, math.nan)
           for name in ('psi', 'phi', 'switch_line_phi', 'braking_point_m')})
    return series, pairing


@dataclass(frozen=True)
class BagAnalysis:
    """One analysed bag: its folder, name, series, metrics and the pairing used."""

    path: Path
    name: str
    series: RunSeries
    metrics: Metrics
    pairing: Dict[str, str]
    v_max_mps: float
    g_mps2: float
    position_tolerance_m: float
    sway_tolerance_m: float

    def as_dict(self) -> dict:
        """Return the JSON-ready summary (see the module docstring)."""
        return json_ready({
            'bag': str(self.path), 'name': self.name, 'samples': len(self.series.t),
            'duration_s': float(self.series.t[-1] - self.series.t[0]),
            'pairing': self.pairing, 'v_max_mps': self.v_max_mps, 'g_mps2': self.g_mps2,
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
    series, pairing = bag_series(bag, v_max_mps=v_max_mps, g_mps2=g_mps2)
    try:
        metrics = compute_metrics(series, position_tolerance_m, sway_tolerance_m)
    except ValueError as err:
        raise BagError(f'{bag.path}: {err}') from None
    return BagAnalysis(path=bag.path, name=bag.path.name, series=series, metrics=metrics,
                       pairing=pairing, v_max_mps=v_max_mps, g_mps2=g_mps2,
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


def _pairing_text(pairing: Dict[str, str]) -> str:
    command, state = pairing[VELOCITY_COMMAND.name], pairing[CONTROLLER_STATE.name]
    return command if command == state else f'command {command}, state {state}'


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
    lines.append(line('steps paired by', [_pairing_text(a.pairing) for a in analyses]))
    return '\n'.join(lines)


def _single_report(analysis: BagAnalysis) -> str:
    series = analysis.series
    return (f'{format_metrics(analysis.name, analysis.metrics.as_dict())}\n'
            f'  {len(series.t)} samples over {series.t[-1] - series.t[0]:.2f} s of '
            f'{analysis.path}; steps paired by {_pairing_text(analysis.pairing)}')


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
