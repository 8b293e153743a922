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
Robustness: one parameter of the reference move varied at a time, every method each time.

Each case is the reference scenario with one change (the table :data:`SWEEPS`), run
for ``0.5 s + D/Vmax + 2 pi tau0 + max(4 s, 2 pi tau0)`` plus the drive's ramp and lag
times (long enough for the slowest method, ZVD, to finish and for the settling to be
seen), with the same noise seed for every method.

Drive model: unless a sweep is about the drive, plant and controller share the
default drive (50 ms lag, 3 m/s^2).  In the drive-lag and acceleration-limit sweeps the
plant's drive changes, and the laws run twice: *matched* (the controller is told the
plant's drive, the scenario files' default) and *mismatched* (the controller keeps the
default 50 ms / 3 m/s^2 model).  The shapers do not use a drive model.

A method *breaks* in a case when the run does not settle (trolley within 10 mm of the
target, at rest, sway amplitude below 20 mm, to the end of the run) or the sway
amplitude once the trolley is at rest for good
(:func:`~antisway_ros.bench.alternatives.sway_at_rest`) exceeds :data:`BREAK_SWAY_M`.
"""

import copy
from dataclasses import dataclass
import math
from pathlib import Path
import textwrap
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from .alternatives import LAW_KEYS, method, METHOD_KEYS, METHODS, run_case
from .common import finite_or_none, run_fields

__all__ = ['Sweep', 'SWEEPS', 'BREAK_SWAY_M', 'case_scenario', 'run_robustness',
           'plot_robustness', 'sweep_values']

#: Residual sway above which a method counts as broken, m.
BREAK_SWAY_M = 0.05
#: When the gust of the gust sweep starts and how long it lasts, s (during the cruise).
GUST_START_S, GUST_DURATION_S = 8.0, 2.0
#: When hoisting starts in the hoisting sweep, s, and its speed, m/s.
HOIST_START_S, HOIST_SPEED_MPS = 3.0, 0.5
#: Controller drive model kept in the mismatched runs (the defaults).
DEFAULT_DRIVE = {'drive_lag_s': 0.05, 'drive_accel_limit_mps2': 3.0}


def _set(path: Tuple[str, ...]):
    """Return apply(data, value) setting data[path[0]]...[path[-1]] = value."""
    def apply(data: dict, value: float) -> None:
        node = data
        for name in path[:-1]:
            node = node.setdefault(name, {})
        node[path[-1]] = value
    return apply


def _distance(data: dict, value: float) -> None:
    data['targets'] = [{'time_s': 0.5, 'position_m': value}]


def _hoist(data: dict, value: float) -> None:
    if value != data['plant']['cable_length_m']:
        data['plant']['hoist'] = [{'start_s': HOIST_START_S, 'to_m': value,
                                   'speed_mps': HOIST_SPEED_MPS}]


def _gust(data: dict, value: float) -> None:
    if value:
        data['plant']['gusts'] = [{'start_s': GUST_START_S, 'duration_s': GUST_DURATION_S,
                                   'force_n': value}]


@dataclass(frozen=True)
class Sweep:
    """One swept parameter: values of the full, quick and tiny runs and how to apply one."""

    key: str
    title: str
    unit: str
    nominal: float
    values: Tuple[float, ...]
    quick: Tuple[float, ...]
    apply: Callable[[dict, float], None]
    tiny: Tuple[float, ...] = ()
    mismatched: bool = False
    log_x: bool = False
    note: str = ''


SWEEPS = (
    Sweep('cable_length_m', 'Cable length', 'm', 10.0, (2.0, 3.5, 5.0, 10.0, 20.0),
          (2.0, 10.0, 20.0), _set(('plant', 'cable_length_m')), log_x=True),
    Sweep('v_max_mps', 'Velocity level Vmax', 'm/s', 1.0, (0.5, 0.75, 1.0, 1.5, 2.0),
          (0.5, 1.0, 2.0), _set(('controller', 'v_max_mps'))),
    Sweep('distance_m', 'Transfer distance', 'm', 20.0, (0.5, 1.0, 1.5, 3.0, 8.0, 20.0, 50.0),
          (1.0, 20.0, 50.0), _distance, tiny=(1.0,), log_x=True,
          note='below 2 x 0.8128 Vmax tau0 = 1.64 m the move is short: the laws lower '
               'the velocity level, and D/Vmax + 2.0215 tau0 is no longer their time'),
    Sweep('hoist_to_m', 'Hoisting during the move (cable length reached)', 'm', 10.0,
          (4.0, 7.0, 10.0, 13.0, 16.0), (4.0, 10.0, 16.0), _hoist,
          note=f'from 10 m, starting at {HOIST_START_S:g} s at {HOIST_SPEED_MPS:g} m/s; '
               '10 m = no hoisting; the three-phase time uses the initial length'),
    Sweep('drive_lag_s', 'Drive lag', 's', 0.05, (0.0, 0.05, 0.1, 0.2, 0.3),
          (0.0, 0.05, 0.3), _set(('plant', 'drive', 'lag_s')), mismatched=True),
    Sweep('drive_accel_limit_mps2', 'Drive acceleration limit', 'm/s²', 3.0,
          (0.5, 1.0, 2.0, 3.0, math.inf), (0.5, 3.0, math.inf),
          _set(('plant', 'drive', 'accel_limit_mps2')), mismatched=True, log_x=True,
          note='inf = ideal ramp (the controller is told 1e6 m/s² when matched)'),
    Sweep('cable_length_scale_error', 'Cable-length sensor error', '', 0.0,
          (-0.2, -0.1, 0.0, 0.1, 0.2), (-0.2, 0.0, 0.2),
          _set(('plant', 'sensors', 'cable_length_scale_error')),
          note='relative: +0.2 = the sensor reads 20 % long'),
    Sweep('angle_noise_rad', 'Angle sensor noise (std)', 'rad', 0.0005,
          (0.0, 0.0005, 0.002, 0.005, 0.01), (0.0, 0.0005, 0.01),
          _set(('plant', 'sensors', 'angle_noise_rad'))),
    Sweep('rate_hz', 'Control rate', 'Hz', 100.0, (10.0, 20.0, 50.0, 100.0), (10.0, 100.0),
          _set(('plant', 'sensors', 'rate_hz')), log_x=True),
    Sweep('sway_angle_rad', 'Initial sway angle', 'rad', 0.0, (0.0, 0.02, 0.05, 0.1),
          (0.0, 0.1), _set(('plant', 'sway_angle_rad')),
          note='load at rest, displaced toward +x by L sin(theta0) when the target arrives'),
    Sweep('gust_force_n', 'Wind gust during the cruise', 'N', 0.0, (0.0, 100.0, 300.0, 1000.0),
          (0.0, 1000.0), _gust,
          note=f'force on the 1000 kg load from {GUST_START_S:g} s for {GUST_DURATION_S:g} s'),
)
_BY_KEY = {s.key: s for s in SWEEPS}


def sweep_values(sweep: Sweep, profile: str) -> Tuple[float, ...]:
    """Return the values of a sweep in a profile ('full', 'quick', 'tiny')."""
    if profile == 'full':
        return sweep.values
    if profile == 'quick':
        return sweep.quick
    return tuple(sorted(set(sweep.tiny) | {sweep.nominal}))


def _duration(data: dict) -> float:
    """Run length, s: the slowest method's end plus time to see it settle."""
    plant = data['plant']
    g = plant.get('g_mps2', 9.80665)
    length = max([plant['cable_length_m']] + [h['to_m'] for h in plant.get('hoist', [])])
    tau0 = math.sqrt(length / g)
    v = data['controller']['v_max_mps']
    distance = abs(data['targets'][0]['position_m'] - plant.get('trolley_position_m', 0.0))
    drive = plant.get('drive', {})
    accel = drive.get('accel_limit_mps2', 3.0)
    ramps = 0.0 if math.isinf(accel) else 4.0 * v / accel
    period = 2.0 * math.pi * tau0
    return round(0.5 + distance / v + period + max(4.0, period) + ramps
                 + 10.0 * drive.get('lag_s', 0.05), 2)


def case_scenario(base: dict, sweep_key: Optional[str], value: float,
                  mismatched: bool = False) -> Tuple[dict, str]:
    """
    Return (scenario dict, name) of the reference move with one parameter changed.

    ``sweep_key`` None gives the reference case itself (with the sweeps' run length).
    """
    data = copy.deepcopy(base)
    data.setdefault('controller', {})
    data.setdefault('plant', {})
    name = 'nominal'
    if sweep_key is not None:
        sweep = _BY_KEY[sweep_key]
        sweep.apply(data, value)
        name = f'{sweep_key}={value:g}'
        if mismatched:
            data['controller'].update(DEFAULT_DRIVE)
            name += ' (controller keeps the default drive)'
    data['duration_s'] = _duration(data)
    data['name'] = name
    return data, name


def _broken(raw: dict) -> bool:
    rest = raw['sway_at_rest_m']
    return not raw['metrics']['settled'] or not math.isfinite(rest) or rest > BREAK_SWAY_M


def _result(raw: dict) -> dict:
    return {**run_fields(raw), 'broken': _broken(raw), 'duration_s': raw['simulated_s']}


def _cost(job) -> float:
    data, _, key, _ = job
    rate = data['plant'].get('sensors', {}).get('rate_hz', 100.0)
    return data['duration_s'] * rate * (4.0 if method(key).is_law else 1.0)


def run_robustness(base: dict, profile: str, pool) -> dict:
    """Run every sweep of the profile; return the JSON section."""
    jobs, where = [], []
    for key in METHOD_KEYS:
        data, name = case_scenario(base, None, 0.0)
        jobs.append((data, name, key, {}))
        where.append((None, None, key, False))
    for sweep in SWEEPS:
        for value in sweep_values(sweep, profile):
            if value == sweep.nominal:
                continue
            for key in METHOD_KEYS:
                data, name = case_scenario(base, sweep.key, value)
                jobs.append((data, name, key, {}))
                where.append((sweep.key, value, key, False))
            if sweep.mismatched:
                for key in LAW_KEYS:
                    data, name = case_scenario(base, sweep.key, value, mismatched=True)
                    jobs.append((data, name, key, {}))
                    where.append((sweep.key, value, key, True))
    raws = pool.run(run_case, jobs, cost=_cost)
    nominal = {}
    by_case: Dict[tuple, dict] = {}
    for (sweep_key, value, key, mismatched), raw in zip(where, raws):
        if sweep_key is None:
            nominal[key] = _result(raw)
        else:
            by_case[(sweep_key, value, key, mismatched)] = _result(raw)
    sweeps = []
    for sweep in SWEEPS:
        values = sweep_values(sweep, profile)
        cases = []
        for value in values:
            for key in METHOD_KEYS:
                variants = [False] + ([True] if sweep.mismatched and key in LAW_KEYS else [])
                for mismatched in variants:
                    result = (nominal[key] if value == sweep.nominal
                              else by_case[(sweep.key, value, key, mismatched)])
                    cases.append({'value': finite_or_none(value) if math.isfinite(value)
                                  else 'inf', 'method': key,
                                  'drive_model': ('default (mismatched)' if mismatched
                                                  else 'matched'), **result})
        sweeps.append({'key': sweep.key, 'title': sweep.title, 'unit': sweep.unit,
                       'nominal': sweep.nominal, 'note': sweep.note,
                       'values': [v if math.isfinite(v) else 'inf' for v in values],
                       'mismatched_runs': sweep.mismatched, 'cases': cases,
                       'breaks': _breaks(sweep, cases)})
    return {
        'method': {
            'break_criterion': f'the run does not settle (within 10 mm, at rest, sway '
                               f'amplitude below 20 mm, to the end of the run) or the sway '
                               f'amplitude once the trolley is at rest for good exceeds '
                               f'{1000 * BREAK_SWAY_M:g} mm',
            'run_length': '0.5 s + D/Vmax + 2 pi tau0 + max(4 s, 2 pi tau0) + 4 Vmax/a + '
                          '10 x lag',
            'noise_seed': base.get('seed', 0),
        },
        'nominal': nominal,
        'sweeps': sweeps,
        'runs': len(jobs),
        'cpu_s': float(sum(r['wall_s'] for r in raws)),
    }


def _breaks(sweep: Sweep, cases: List[dict]) -> Dict[str, List]:
    """Return, per method (and drive variant), the values at which it breaks."""
    out: Dict[str, List] = {}
    for case in cases:
        name = case['method'] + (' (mismatched)' if case['drive_model'] != 'matched' else '')
        out.setdefault(name, [])
        if case['broken']:
            out[name].append(case['value'])
    return out


def _x(value) -> float:
    return math.inf if value == 'inf' else float(value)


def plot_robustness(section: dict, out_dir: Path) -> List[str]:
    """Write one PNG per sweep: residual sway, time excess and position error vs the value."""
    import matplotlib.pyplot as plt

    names = []
    for sweep_data in section['sweeps']:
        sweep = _BY_KEY[sweep_data['key']]
        values = [_x(v) for v in sweep_data['values']]
        finite = [v for v in values if math.isfinite(v)]
        # An infinite value (ideal drive) is drawn one decade past the largest finite one.
        stand_in = (max(finite) * 10.0 if sweep.log_x else max(finite) * 2.0) if finite else 1.0
        xs = [v if math.isfinite(v) else stand_in for v in values]
        fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
        for m in METHODS:
            for mismatched in (False, True):
                drive = 'default (mismatched)' if mismatched else 'matched'
                rows = [c for c in sweep_data['cases']
                        if c['method'] == m.key and c['drive_model'] == drive]
                if not rows:
                    continue
                x = np.array([xs[values.index(_x(c['value']))] for c in rows])
                label = m.label + (', controller keeps default drive' if mismatched else '')
                style = {'color': m.color, 'ls': '--' if mismatched else '-',
                         'marker': 's' if mismatched else 'o', 'ms': 4, 'lw': 1.2}
                # A run that never comes to rest: its final amplitude stands in.
                residual = np.array([1000.0 * (c['sway_at_rest_m'] if c['sway_at_rest_m']
                                               is not None else c['final_amplitude_m'])
                                     for c in rows])
                excess = np.array([np.nan if c['excess_over_three_phase_pct'] is None
                                   else c['excess_over_three_phase_pct'] for c in rows])
                error = np.array([np.nan if c['position_error_m'] is None
                                  else 1000.0 * c['position_error_m'] for c in rows])
                axes[0].plot(x, np.maximum(residual, 0.1), label=label, **style)
                axes[1].plot(x, excess, **style)
                axes[2].plot(x, np.maximum(error, 0.01), **style)
                broken = np.array([c['broken'] for c in rows])
                if broken.any():
                    # Crosses on the sway panel mark the cases where the method breaks.
                    axes[0].plot(x[broken], np.maximum(residual[broken], 0.1), ls='none',
                                 marker='x', color=m.color, ms=9, mew=2)
        axes[0].axhline(1000.0 * BREAK_SWAY_M, color='k', ls=':', lw=1)
        axes[0].set_yscale('log')
        axes[2].set_yscale('log')
        axes[0].set_ylabel('sway amplitude at rest (mm)\n(never at rest: at the end)')
        axes[1].set_ylabel('over the three-phase time D/Vmax + 2.0215 τ0 (%)\n'
                           '(gaps: did not settle)')
        axes[2].set_ylabel('final position error (mm)')
        unit = f' ({sweep.unit})' if sweep.unit else ''
        for ax in axes:
            ax.set_xlabel(sweep.title + unit)
            if sweep.log_x:
                ax.set_xscale('log')
            ax.set_xticks(xs)
            ax.set_xticklabels([('ideal' if not math.isfinite(v) else f'{v:g}')
                                for v in values], fontsize=8)
            if sweep.log_x:
                ax.minorticks_off()
            ax.grid(alpha=0.3)
        fig.legend(*axes[0].get_legend_handles_labels(), loc='lower center', ncol=4,
                   fontsize=7)
        title = f'Robustness: {sweep.title.lower()}. × = breaks (dotted: 50 mm)'
        if sweep.note:
            title += '\n' + textwrap.shorten(sweep.note, 160)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout(rect=(0, 0.13, 1, 0.93))
        name = f'robustness_{sweep.key}.png'
        fig.savefig(out_dir / name, dpi=80)
        plt.close(fig)
        names.append(name)
    return names
