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
Off-model cranes: this law against the ZV shaper on cranes unlike the law's model.

Each case is the reference move (``nominal_20m``: 20 m at 1 m/s, 10 m cable, 50 ms +
3 m/s^2 drive, sensor noise, seed 1) with one family's change (:func:`family_cases`):

* **S-curve drives** — the drive's ramp generator also limits the jerk (2-50 m/s^3);
  the controller is told the jerk limit (a data-sheet value);
* **drive mismatch** — the true drive's acceleration is 0.5-2 x and its lag 0-0.3 s
  while the controller keeps its default 3 m/s^2 / 50 ms setting (online
  identification must find the truth);
* **angle latency** — the angle readings 0-100 ms late: stamped with the instant
  they were taken (the law sees their age), or unstamped with the controller told
  ``angle_latency_s``;
* **hook + load** — a double pendulum, rigging 0.5-3 m below the hook, load 1-10 x
  the hook's mass; the controller is told the rigging;
* **acceleration** 0.1-10 m/s^2 and **Vmax** 0.25-3 m/s, controller matched;
* **long moves** — 50 and 90 m at 1 and 2 m/s;
* **hoisting during braking** — hoisting or lowering the load through the braking;
* **absurd single readings** — one reading of 3 rad, 1e308 rad, 1e9 m/s, 1e6 m or a
  NaN cable length, each alone and all five in one move.

Both methods run on the same plant, noise and seed.  A case *settles* when the run's
metrics say so (within 10 mm of the target, at rest, sway amplitude <= 20 mm to the
end of the run); *reported settled but not* counts the samples in which a controller's
mode was ``settled`` while the true state was outside those tolerances.  The law's
step is timed on the CPU clock of its thread with inline planning taken out
(:class:`~antisway_ros.bench.alternatives.TimedController`).
"""

import copy
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .alternatives import run_case
from .common import finite_or_none, percentile_summary

__all__ = ['Case', 'FAMILIES', 'family_cases', 'run_families', 'run_mixed_rate',
           'MIXED_RATES', 'case_duration']

#: Family keys and titles, in the table's order.
FAMILIES = (
    ('nominal', 'nominal move (matched drive)'),
    ('scurve', 'S-curve drive (jerk limit)'),
    ('mismatch', 'drive mismatch (controller keeps 3 m/s², 50 ms)'),
    ('latency', 'angle sensor latency'),
    ('rigging', 'hook + load (double pendulum)'),
    ('accel', 'drive acceleration (matched)'),
    ('lag', 'drive lag (matched)'),
    ('vmax', 'velocity level Vmax'),
    ('long', 'long moves'),
    ('hoist_braking', 'hoisting during braking'),
    ('absurd', 'absurd single readings'),
)
_TITLES = dict(FAMILIES)

#: The five absurd readings of config/scenarios/glitch_readings.yaml: (label, glitch).
_ABSURD = (
    ('sway 3 rad in the start', {'time_s': 1.2, 'measurement': 'sway_angle_rad',
                                 'value': 3.0}),
    ('velocity 1e9 m/s in cruise', {'time_s': 6.0, 'measurement': 'trolley_velocity_mps',
                                    'value': 1.0e9}),
    ('position 1e6 m in cruise', {'time_s': 9.0, 'measurement': 'trolley_position_m',
                                  'value': 1.0e6}),
    ('cable NaN in cruise', {'time_s': 12.0, 'measurement': 'cable_length_m',
                             'value': math.nan}),
    ('sway 1e308 rad while braking', {'time_s': 21.0, 'measurement': 'sway_angle_rad',
                                      'value': 1.0e308}),
)


@dataclass(frozen=True)
class Case:
    """One crane of the table: family key, label, and the changes to the reference."""

    family: str
    label: str
    plant: dict
    controller: dict
    distance_m: float = 20.0
    extra_s: float = 0.0


def _grid(profile: str, full: tuple, quick: tuple, tiny: tuple = ()) -> tuple:
    return {'full': full, 'quick': quick}.get(profile, tiny)


def family_cases(profile: str) -> List[Case]:
    """Return the cases of a profile ('full', 'quick' or 'tiny'), nominal first."""
    cases = [Case('nominal', 'nominal 20 m, 10 m cable, 3 m/s² + 50 ms', {}, {})]
    for jerk in _grid(profile, (2.0, 5.0, 10.0, 20.0, 50.0), (2.0, 50.0)):
        cases.append(Case('scurve', f'jerk {jerk:g} m/s³', {'drive': {'jerk_limit_mps3': jerk}},
                          {}))
    mismatch = _grid(profile, tuple((f, lag) for f in (0.5, 1.0, 2.0) for lag in (0.0, 0.1, 0.3)),
                     ((0.5, 0.3), (2.0, 0.0)))
    for factor, lag in mismatch:
        cases.append(Case('mismatch', f'true {3.0 * factor:g} m/s², lag {1000 * lag:g} ms',
                          {'drive': {'accel_limit_mps2': 3.0 * factor, 'lag_s': lag}},
                          {'drive_accel_limit_mps2': 3.0, 'drive_lag_s': 0.05}))
    for latency in _grid(profile, (0.01, 0.03, 0.05, 0.1), (0.1,)):
        cases.append(Case('latency', f'{1000 * latency:g} ms, stamped',
                          {'sensors': {'sway_angle_rad': {'latency_s': latency}}}, {}))
    for latency in _grid(profile, (0.03, 0.1), ()):
        cases.append(Case('latency', f'{1000 * latency:g} ms, unstamped, controller told',
                          {'sensors': {'sway_angle_rad': {'latency_s': latency,
                                                          'stamped': False}}},
                          {'angle_latency_s': latency}))
    rigging = _grid(profile, ((0.5, 1.0), (0.5, 10.0), (1.5, 5.0), (3.0, 1.0), (3.0, 10.0)),
                    ((0.5, 1.0), (3.0, 10.0)))
    for length, ratio in rigging:
        cases.append(Case('rigging', f'rigging {length:g} m, mass ratio {ratio:g}',
                          {'rigging': {'length_m': length, 'mass_ratio': ratio}},
                          {'rigging_length_m': length, 'rigging_mass_ratio': ratio},
                          extra_s=10.0))
    for accel in _grid(profile, (0.1, 0.3, 1.0, 10.0), (0.1, 10.0)):
        cases.append(Case('accel', f'{accel:g} m/s²', {'drive': {'accel_limit_mps2': accel}},
                          {}))
    # Issue 8's drive range reaches a 1 s lag: the step's work must not grow with it.
    for lag in _grid(profile, (0.5, 1.0), (1.0,)):
        cases.append(Case('lag', f'lag {lag:g} s', {'drive': {'lag_s': lag}},
                          {'drive_lag_s': lag}))
    for v_max in _grid(profile, (0.25, 0.5, 2.0, 3.0), (0.25, 3.0)):
        cases.append(Case('vmax', f'Vmax {v_max:g} m/s', {}, {'v_max_mps': v_max}))
    for distance, v_max in _grid(profile, ((50.0, 1.0), (90.0, 1.0), (50.0, 2.0), (90.0, 2.0)),
                                 ((90.0, 2.0),)):
        cases.append(Case('long', f'{distance:g} m at {v_max:g} m/s', {}, {'v_max_mps': v_max},
                          distance_m=distance))
    # The nominal braking runs from about 20.6 s to 22.6 s.  Hoisting and lowering, 3 m
    # and 6 m, from 17.5 s (under way before the braking; the 3 m at 1 m/s ends at its
    # start), 19 s (through it), 20.5 s and 21.5 s (begun within it).
    hoists = _grid(profile, tuple((to_m, speed, start)
                                  for to_m, speed in ((7.0, 1.0), (4.0, 1.0), (13.0, 1.0),
                                                      (16.0, 1.0), (7.0, 0.5), (13.0, 0.5))
                                  for start in (17.5, 19.0, 20.5, 21.5)),
                   ((4.0, 1.0, 18.5),))
    for to_m, speed, start in hoists:
        verb = 'hoist' if to_m < 10.0 else 'lower'
        cases.append(Case('hoist_braking', f'{verb} 10 → {to_m:g} m at {speed:g} m/s from '
                          f'{start:g} s', {'hoist': [{'start_s': start, 'to_m': to_m,
                                                      'speed_mps': speed}]}, {}))
    absurd = _grid(profile, tuple(range(len(_ABSURD))) + (None,), (None,), (None,))
    for index in absurd:
        if index is None:
            label, glitches = 'all five in one move', [g for _, g in _ABSURD]
        else:
            label, glitches = _ABSURD[index][0], [_ABSURD[index][1]]
        cases.append(Case('absurd', label, {'glitches': copy.deepcopy(glitches)}, {}))
    return cases


def _merge(into: dict, changes: dict) -> None:
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = copy.deepcopy(value)


def case_duration(distance_m: float, v_max_mps: float, cable_m: float, accel_mps2: float,
                  lag_s: float, jerk_mps3: float = math.inf, g_mps2: float = 9.80665, *,
                  periods: float = 3.0, margin_s: float = 10.0) -> float:
    """
    Return the simulated time of a case, s.

    ``0.5 s + D/Vmax + periods x 2 pi tau0 + 4 ramps + 10 lags + margin_s``: by default
    room for a controller that needs two or three settling manoeuvres to show it (a
    run too short to settle in counts as not settled).
    """
    period = 2.0 * math.pi * math.sqrt(cable_m / g_mps2)
    ramp = v_max_mps / accel_mps2 + (accel_mps2 / jerk_mps3 if math.isfinite(jerk_mps3)
                                     else 0.0)
    return round(0.5 + distance_m / v_max_mps + periods * period + 4.0 * ramp + 10.0 * lag_s
                 + margin_s, 1)


def case_scenario(base: dict, case: Case) -> dict:
    """Return the scenario dict of a case (the reference with the case's changes)."""
    data = copy.deepcopy(base)
    data.setdefault('plant', {}).setdefault('drive', {})
    data.setdefault('controller', {})
    _merge(data['plant'], case.plant)
    _merge(data['controller'], case.controller)
    v_max = data['controller'].get('v_max_mps', 1.0)
    drive = data['plant']['drive']
    drive['velocity_limit_mps'] = max(drive.get('velocity_limit_mps', 2.5), 1.25 * v_max)
    start = data['plant'].get('trolley_position_m', 0.0)
    data['targets'] = [{'time_s': 0.5, 'position_m': start + case.distance_m}]
    cable = max([data['plant'].get('cable_length_m', 10.0)]
                + [h['to_m'] for h in data['plant'].get('hoist', [])])
    cable += data['plant'].get('rigging', {}).get('length_m', 0.0)
    data['duration_s'] = case_duration(case.distance_m, v_max, cable,
                                       drive.get('accel_limit_mps2', 3.0),
                                       drive.get('lag_s', 0.05),
                                       drive.get('jerk_limit_mps3', math.inf)) + case.extra_s
    data['name'] = f'{case.family}: {case.label}'
    return data


def _run_row(raw: dict) -> dict:
    m = raw['metrics']
    return {
        'settled': bool(m['settled']),
        'transfer_time_s': finite_or_none(m['transfer_time_s']),
        'three_phase_time_s': finite_or_none(m['three_phase_time_s']),
        'residual_sway_m': finite_or_none(m['residual_sway_m']),
        'sway_at_rest_m': finite_or_none(raw['sway_at_rest_m']),
        'final_amplitude_m': finite_or_none(raw['final_amplitude_m']),
        'max_sway_m': finite_or_none(m['max_sway_m']),
        'position_error_m': finite_or_none(m['position_error_m']),
        'false_settled_samples': int(raw['false_settled_samples']),
        'final_mode': raw['final_mode'],
        'wall_s': raw['wall_s'],
        'simulated_s': raw['simulated_s'],
    }


def _cost(job) -> float:
    data, _, key, _ = job
    # The law plans hook + load and slow drives (minutes of LPs); the shaper is cheap.
    weight = 1.0 if key != 'law_exact' else (
        8.0 if 'rigging' in data['plant'] else 3.0)
    return weight * data['duration_s']


def _ratio(law: dict, zv: dict) -> Optional[float]:
    if law['settled'] and zv['settled'] and zv['transfer_time_s']:
        return law['transfer_time_s'] / zv['transfer_time_s']
    return None


def _not_above_zv(law: dict, zv: dict) -> bool:
    """Law settles and is no slower than ZV (or ZV does not settle at all)."""
    if not law['settled']:
        return False
    return not zv['settled'] or law['transfer_time_s'] <= zv['transfer_time_s']


#: Replays of each law run's inputs for the step time's least-of-replays (per profile).
_REPLAYS = {'full': 3, 'quick': 2}


def run_families(base: dict, profile: str, pool) -> dict:
    """Run this law and the ZV shaper on every case of the profile; return the JSON section."""
    cases = family_cases(profile)
    replays = _REPLAYS.get(profile, 1)
    jobs = []
    for case in cases:
        data = case_scenario(base, case)
        jobs.append((data, data['name'], 'law_exact',
                     {'time_steps': True, 'replays': replays}))
        jobs.append((data, data['name'], 'zv', {}))
    raws = pool.run(run_case, jobs, cost=_cost)
    rows = []
    cpu_samples: Dict[str, List[float]] = {'median': [], 'p99': [], 'max': []}
    plan_times: List[float] = []
    for i, case in enumerate(cases):
        law_raw, zv_raw = raws[2 * i], raws[2 * i + 1]
        law, zv = _run_row(law_raw), _run_row(zv_raw)
        steps = law_raw['step_times']
        ratio = _ratio(law, zv)
        rows.append({'family': case.family, 'family_title': _TITLES[case.family],
                     'label': case.label, 'duration_s': jobs[2 * i][0]['duration_s'],
                     'law': law, 'zv': zv, 'law_over_zv': ratio,
                     'law_not_above_zv': _not_above_zv(law, zv),
                     'step_cpu_us': steps['cpu_us'], 'step_wall_us': steps['wall_us'],
                     'step_best_of_us': steps.get('best_of'),
                     'plans': len(steps['plan_times_s']),
                     'plan_time_max_s': (max(steps['plan_times_s'])
                                         if steps['plan_times_s'] else None)})
        for key in cpu_samples:
            if key in steps['cpu_us']:
                cpu_samples[key].append(steps['cpu_us'][key])
        plan_times += steps['plan_times_s']
    return {'rows': rows, 'summary': _summary(rows, cpu_samples, plan_times),
            'runs': len(jobs), 'cpu_s': float(sum(r['wall_s'] for r in raws))}


def _summary(rows: List[dict], cpu: Dict[str, List[float]], plan_times: List[float]) -> dict:
    n = len(rows)
    ratios = [r['law_over_zv'] for r in rows if r['law_over_zv'] is not None]
    nominal = rows[0]['law']
    worst_case = max(rows, key=lambda r: r['step_cpu_us'].get('max', 0.0))
    best_of = [r for r in rows if r.get('step_best_of_us')]
    worst_best = max(best_of, key=lambda r: r['step_best_of_us']['max']) if best_of else None
    failures = []
    for r in rows:
        law = r['law']
        why = []
        if not law['settled']:
            why.append('does not settle')
        if law['false_settled_samples']:
            why.append(f"reports settled while not in {law['false_settled_samples']} samples")
        if r['law_over_zv'] is not None and r['law_over_zv'] > 1.10:
            why.append(f"{100 * (r['law_over_zv'] - 1):.0f} % slower than ZV")
        if why:
            failures.append({'family': r['family'], 'label': r['label'], 'why': why})
    return {
        'cases': n,
        'law_settled': sum(r['law']['settled'] for r in rows),
        'zv_settled': sum(r['zv']['settled'] for r in rows),
        'law_false_settled_cases': sum(r['law']['false_settled_samples'] > 0 for r in rows),
        'zv_false_settled_cases': sum(r['zv']['false_settled_samples'] > 0 for r in rows),
        'law_not_above_zv_pct': 100.0 * sum(r['law_not_above_zv'] for r in rows) / n,
        'max_law_over_zv': max(ratios) if ratios else None,
        'median_law_over_zv': float(np.median(ratios)) if ratios else None,
        'nominal': {'transfer_time_s': nominal['transfer_time_s'],
                    'residual_sway_m': nominal['residual_sway_m'],
                    'position_error_m': nominal['position_error_m'],
                    'settled': nominal['settled'],
                    'meets_issue': bool(nominal['settled'] and nominal['transfer_time_s'] <= 22.6
                                        and (nominal['residual_sway_m'] or 0.0) <= 0.005
                                        and nominal['position_error_m'] <= 0.010)},
        # Per-case statistics pooled: the median of the medians, the largest p99 and max.
        'step_cpu_us': {'median': float(np.median(cpu['median'])) if cpu['median'] else None,
                        'p99': max(cpu['p99']) if cpu['p99'] else None,
                        'max': max(cpu['max']) if cpu['max'] else None,
                        'max_case': f"{worst_case['family']}: {worst_case['label']}"},
        # The same inputs replayed: each step's least CPU time, its worst over the cases.
        'step_best_of_us': None if worst_best is None else {
            'replays': worst_best['step_best_of_us']['replays'],
            'median': float(np.median([r['step_best_of_us']['median'] for r in best_of])),
            'p99': max(r['step_best_of_us']['p99'] for r in best_of),
            'max': worst_best['step_best_of_us']['max'],
            'max_case': f"{worst_best['family']}: {worst_best['label']}",
            'cases_over_2ms': [f"{r['family']}: {r['label']}" for r in best_of
                               if r['step_best_of_us']['max'] >= 2000.0]},
        'plan_time_s': percentile_summary(plan_times),
        'failures': failures,
    }


#: Sensor rates of the mixed-rate rows, Hz: angle, velocity and position encoders, cable.
MIXED_RATES = ((30.0, 250.0, 250.0, 10.0), (50.0, 250.0, 250.0, 10.0),
               (100.0, 250.0, 250.0, 10.0))


def _mixed_case(base: dict, rates: Optional[Tuple[float, ...]]) -> dict:
    data = copy.deepcopy(base)
    data['control_rate_hz'] = 100.0
    if rates is not None:
        angle, velocity, position, cable = rates
        # Phases chosen so that no sensor is in step with the 100 Hz control clock.
        data['plant'].setdefault('sensors', {}).update({
            'sway_angle_rad': {'rate_hz': angle, 'phase_s': 0.0037},
            'trolley_velocity_mps': {'rate_hz': velocity, 'phase_s': 0.0011},
            'trolley_position_m': {'rate_hz': position, 'phase_s': 0.0023},
            'cable_length_m': {'rate_hz': cable, 'phase_s': 0.047}})
        name = (f'angle {angle:g} Hz, encoders {velocity:g}/{position:g} Hz, '
                f'cable {cable:g} Hz')
    else:
        name = 'in step: every sensor at 100 Hz with the control'
    data['name'] = name
    data['duration_s'] = 35.0
    return data


def run_mixed_rate(base: dict, profile: str, pool) -> dict:
    """Run the law on the reference move with mixed-rate sensors and in step (issue 10)."""
    rates = MIXED_RATES if profile != 'tiny' else MIXED_RATES[:1]
    datas = [_mixed_case(base, None)] + [_mixed_case(base, r) for r in rates]
    raws = pool.run(run_case, [(d, d['name'], 'law_exact', {'time_steps': True})
                               for d in datas])
    rows = []
    for data, raw in zip(datas, raws):
        simulated = raw['simulated_s']
        delivered = raw['readings_delivered']
        rows.append({'label': data['name'], **_run_row(raw),
                     'command_rate_hz': raw['samples'] / simulated,
                     'readings_hz': {k: v / simulated for k, v in sorted(delivered.items())},
                     'step_cpu_us': raw['step_times']['cpu_us']})
    return {'rows': rows}


def _finite(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def plot_families(section: dict, out_dir: Path) -> List[str]:
    """Plot law / ZV transfer time per case, grouped by family."""
    import matplotlib.pyplot as plt

    rows = section['rows']
    fig, ax = plt.subplots(figsize=(12, 4.5))
    x = np.arange(len(rows))
    law = _finite([r['law']['transfer_time_s'] for r in rows])
    zv = _finite([r['zv']['transfer_time_s'] for r in rows])
    ax.plot(x, zv, 's', color='tab:olive', label='ZV shaper', ms=5)
    ax.plot(x, law, 'o', color='tab:blue', label='this law', ms=5)
    top = np.nanmax(np.concatenate([law, zv, [1.0]])) * 1.08
    for i, r in enumerate(rows):
        if not r['law']['settled']:
            ax.plot(i, top, 'x', color='tab:blue', ms=9, mew=2)
        if not r['zv']['settled']:
            ax.plot(i, top * 1.03, 'x', color='tab:olive', ms=7, mew=1.5)
    edges = [i for i in range(1, len(rows)) if rows[i]['family'] != rows[i - 1]['family']]
    for e in edges:
        ax.axvline(e - 0.5, color='k', lw=0.5, alpha=0.4)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{r['family']}: {r['label']}" for r in rows], rotation=90,
                       fontsize=6)
    ax.set_yscale('log')
    ax.set_ylabel('transfer time (s)\n× at the top: did not settle')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title('Off-model cranes: this law against the ZV shaper on the same crane',
                 fontsize=10)
    fig.tight_layout()
    name = 'families_transfer_time.png'
    fig.savefig(out_dir / name, dpi=80)
    plt.close(fig)
    return [name]
