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
The physical limit T* and how close each strategy comes to it (rest to rest).

For each move (distance D, cable L, Vmax) on the default drive (3 m/s^2 ramp, 50 ms
lag, no jerk limit):

* T* (the limit) — the true minimum rest-to-rest time on that drive model, with no sway
  limit and no rail: :func:`antisway_ros.core.rest_to_rest.minimum_time_move` on its
  fine grid (REFERENCE_STEP_S), from rest to rest.  The LP's time is a feasible
  horizon, an upper bound of the continuous optimum within about a grid step; its
  proven lower bound (:func:`~antisway_ros.core.rest_to_rest.rest_to_rest_lower_bound`)
  is reported beside it.  Where issue 11's independent solver gave a value, it is
  shown as a cross-check.
* the law with ``strategy: minimum_time`` and ``max_sway_m: inf``;
* the law with ``strategy: three_phase`` (the paper's start / sway-free cruise /
  braking) and its peak sway amplitude during the move;
* the law with ``strategy: minimum_time`` and ``max_sway_m`` = that peak (never
  more sway than the three phases; it should never be slower);
* the ZV shaper.

All closed-loop runs are on the nonlinear simulator with the reference move's sensor
noise and seed (``nominal_20m``); each law step is timed (CPU time of its thread,
inline planning taken out) and every plan's time is recorded.
"""

import copy
import math
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from .alternatives import run_case
from .common import finite_or_none, percentile_summary
from .families import case_duration
from ..core.rest_to_rest import minimum_time_move, REFERENCE_STEP_S, single_pendulum

__all__ = ['limit_cases', 'reference_minimum_time', 'run_limits', 'plot_limits',
           'ISSUE_SOLVER_T_STAR', 'PLOT_CABLE_M']

#: The default drive the grid runs on (the controller is told it).
DRIVE = {'accel_limit_mps2': 3.0, 'lag_s': 0.05}
#: T* of issue 11's independent solver (exact ZOH discretisation, one LP per horizon,
#: bisection), s, by (D m, L m, Vmax m/s): an outside check of the project's LP.
ISSUE_SOLVER_T_STAR = {(20.0, 10.0, 1.0): 22.44, (8.0, 20.0, 1.0): 8.90,
                       (50.0, 10.0, 1.0): 50.79, (3.0, 5.0, 1.0): 4.15,
                       (1.0, 20.0, 1.0): 4.37, (20.0, 10.0, 2.0): 12.05}
#: The cable length of the transfer-time plot, m.
PLOT_CABLE_M = 10.0
#: Distance of every move's start from the rail's lower end, m (the rail is [0, 100] m).
START_FROM_RAIL_M = 10.0
#: Strategies run on every move: (key, controller overrides).
_RUNS = ('minimum_time', 'three_phase', 'zv')


def limit_cases(profile: str) -> List[Tuple[float, float, float]]:
    """Return the (D m, L m, Vmax m/s) moves of a profile, in table order."""
    if profile == 'full':
        grid = [(d, length, 1.0) for length in (2.0, 5.0, 10.0, 20.0)
                for d in (1.0, 3.0, 8.0, 20.0, 50.0)]
        for v_max in (0.5, 2.0):
            grid += [(d, 10.0, v_max) for d in (1.0, 3.0, 8.0, 20.0, 50.0)]
        return grid
    if profile == 'quick':
        return [(3.0, 5.0, 1.0), (20.0, 10.0, 1.0), (8.0, 20.0, 1.0), (20.0, 10.0, 2.0)]
    return [(3.0, 5.0, 1.0)]


def reference_minimum_time(case: Tuple[float, float, float]) -> dict:
    """Return T* (s), its proven lower bound and the planning time of one move (worker)."""
    distance, cable, v_max = case
    plan = minimum_time_move(distance, v_max, single_pendulum(cable),
                             accel_limit_mps2=DRIVE['accel_limit_mps2'],
                             lag_s=DRIVE['lag_s'], step_s=REFERENCE_STEP_S)
    return {'t_star_s': plan.time_s, 'lower_bound_s': plan.lower_bound_s,
            'lp_solves': plan.lp_solves, 'solve_s': plan.planning_time_s,
            'peak_amplitude_m': float(np.max(plan.sway_amplitude_m))}


def _scenario(base: dict, case, strategy: str, max_sway_m: float = math.inf) -> dict:
    distance, cable, v_max = case
    data = copy.deepcopy(base)
    plant = data.setdefault('plant', {})
    plant['cable_length_m'] = cable
    plant.setdefault('drive', {}).update(DRIVE)
    plant['drive']['velocity_limit_mps'] = max(2.5, 1.25 * v_max)
    # T* is the limit in free space: a move starting at the rail's end would meet it
    # when its motion swings back behind the start (1 m on a 20 m cable does).
    plant['trolley_position_m'] = plant.get('trolley_position_m', 0.0) + START_FROM_RAIL_M
    start = plant['trolley_position_m']
    data['targets'] = [{'time_s': 0.5, 'position_m': start + distance}]
    data['controller'] = {**data.get('controller', {}), 'v_max_mps': v_max}
    if strategy != 'zv':
        data['controller'].update(strategy=strategy, max_sway_m=max_sway_m)
    # Two periods and 5 s past D/Vmax: a strategy that needs more misses its target anyway.
    data['duration_s'] = case_duration(distance, v_max, cable, DRIVE['accel_limit_mps2'],
                                       DRIVE['lag_s'], periods=2.0, margin_s=5.0)
    data['name'] = f'D {distance:g} m, L {cable:g} m, Vmax {v_max:g} m/s, {strategy}'
    return data


def _run(raw: dict) -> dict:
    m = raw['metrics']
    out = {'settled': bool(m['settled']),
           'transfer_time_s': finite_or_none(m['transfer_time_s']),
           'residual_sway_m': finite_or_none(m['residual_sway_m']),
           'sway_at_rest_m': finite_or_none(raw['sway_at_rest_m']),
           'position_error_m': finite_or_none(m['position_error_m']),
           'peak_amplitude_m': finite_or_none(raw['peak_amplitude_m']),
           'false_settled_samples': int(raw['false_settled_samples']),
           'wall_s': raw['wall_s']}
    if 'step_times' in raw:
        out['step_cpu_us'] = raw['step_times']['cpu_us']
        out['plan_times_s'] = raw['step_times']['plan_times_s']
    return out


def _cost(job) -> float:
    data, _, key, _ = job
    strategy = data['controller'].get('strategy', 'zv' if key == 'zv' else 'three_phase')
    return data['duration_s'] * {'minimum_time': 10.0, 'three_phase': 2.0}.get(strategy, 1.0)


def _within(t: float, t_star: float) -> bool:
    """Issue 11's target: within max(2 %, 0.1 s) of T*."""
    return t - t_star <= max(0.02 * t_star, 0.1)


def run_limits(base: dict, profile: str, pool) -> dict:
    """Run the grid of the profile; return the JSON section."""
    cases = limit_cases(profile)
    references = pool.run(reference_minimum_time, cases,
                          cost=lambda c: c[0] / c[2] + 10.0 * c[1] ** 0.5)
    jobs = []
    for case in cases:
        for strategy in _RUNS:
            data = _scenario(base, case, strategy)
            options = {} if strategy == 'zv' else {'time_steps': True}
            jobs.append((data, data['name'], 'zv' if strategy == 'zv' else 'law_exact',
                         options))
    raws = pool.run(run_case, jobs, cost=_cost)
    firsts = {}
    for i, case in enumerate(cases):
        firsts[case] = {key: _run(raws[3 * i + j]) for j, key in enumerate(_RUNS)}
    # The sway limit of the second minimum-time run is the three-phase run's own peak.
    limited_jobs = []
    for case in cases:
        peak = firsts[case]['three_phase']['peak_amplitude_m']
        data = _scenario(base, case, 'minimum_time', peak if peak else math.inf)
        limited_jobs.append((data, data['name'], 'law_exact', {'time_steps': True}))
    limited = pool.run(run_case, limited_jobs, cost=_cost)
    rows = []
    for i, case in enumerate(cases):
        distance, cable, v_max = case
        ref = references[i]
        runs = dict(firsts[case])
        runs['minimum_time_limited'] = _run(limited[i])
        t_star = ref['t_star_s']
        mt, tp, mtl = runs['minimum_time'], runs['three_phase'], runs['minimum_time_limited']
        three_phase_formula = distance / v_max + 4.0 * math.acos(7.0 / 8.0) * math.sqrt(
            cable / 9.80665)
        rows.append({
            'distance_m': distance, 'cable_length_m': cable, 'v_max_mps': v_max,
            **ref, 'issue_solver_t_star_s': ISSUE_SOLVER_T_STAR.get(case),
            'three_phase_formula_s': three_phase_formula,
            'max_sway_limit_m': runs['three_phase']['peak_amplitude_m'],
            'runs': runs,
            'minimum_time_excess_s': (mt['transfer_time_s'] - t_star if mt['settled']
                                      else None),
            'minimum_time_within_target': bool(
                mt['settled'] and _within(mt['transfer_time_s'], t_star)
                and (mt['sway_at_rest_m'] or 0.0) <= 0.02),
            'limited_win_s': (tp['transfer_time_s'] - mtl['transfer_time_s']
                              if tp['settled'] and mtl['settled'] else None),
            'limited_not_slower': bool(mtl['settled'] and (
                not tp['settled'] or mtl['transfer_time_s'] <= tp['transfer_time_s'])),
        })
    return {'rows': rows, 'summary': _summary(rows),
            'runs': len(jobs) + len(limited_jobs),
            'cpu_s': float(sum(r['wall_s'] for r in raws + limited)
                           + sum(r['solve_s'] for r in references))}


def _summary(rows: List[dict]) -> dict:
    plans: List[float] = []
    cpu: Dict[str, List[float]] = {'median': [], 'p99': [], 'max': []}
    for r in rows:
        for key in ('minimum_time', 'minimum_time_limited', 'three_phase'):
            run = r['runs'][key]
            plans += run.get('plan_times_s', [])
            for stat in cpu:
                if stat in run.get('step_cpu_us', {}):
                    cpu[stat].append(run['step_cpu_us'][stat])
    failures = []
    for r in rows:
        where = f"D {r['distance_m']:g} m, L {r['cable_length_m']:g} m, Vmax {r['v_max_mps']:g}"
        if not r['minimum_time_within_target']:
            mt = r['runs']['minimum_time']
            failures.append(f'{where}: minimum_time (no sway limit) '
                            + (f"{mt['transfer_time_s']:.2f} s against T* {r['t_star_s']:.2f} s"
                               if mt['settled'] else 'does not settle'))
        if not r['limited_not_slower']:
            failures.append(f'{where}: minimum_time under the three-phase peak sway is '
                            'slower than three_phase (or does not settle)')
    n = len(rows)
    return {
        'cases': n,
        'minimum_time_within_target': sum(r['minimum_time_within_target'] for r in rows),
        'limited_not_slower': sum(r['limited_not_slower'] for r in rows),
        'plan_time_s': percentile_summary(plans),
        'step_cpu_us': {'median': float(np.median(cpu['median'])) if cpu['median'] else None,
                        'p99': max(cpu['p99']) if cpu['p99'] else None,
                        'max': max(cpu['max']) if cpu['max'] else None},
        'failures': failures,
    }


def plot_limits(section: dict, out_dir: Path) -> List[str]:
    """Plot transfer time against D for one cable at Vmax 1 m/s: T*, the strategies, ZV."""
    import matplotlib.pyplot as plt

    rows = [r for r in section['rows'] if r['cable_length_m'] == PLOT_CABLE_M
            and r['v_max_mps'] == 1.0]
    if not rows:
        rows = section['rows']
    rows = sorted(rows, key=lambda r: r['distance_m'])
    d = np.array([r['distance_m'] for r in rows])

    def series(get):
        return np.array([np.nan if get(r) is None else get(r) for r in rows], dtype=float)

    lines = (
        ('T* (LP limit)', series(lambda r: r['t_star_s']), 'k', '-', '.'),
        ('minimum_time, no sway limit', series(
            lambda r: r['runs']['minimum_time']['transfer_time_s']), 'tab:red', '-', 'o'),
        ('minimum_time, sway ≤ three-phase peak', series(
            lambda r: r['runs']['minimum_time_limited']['transfer_time_s']), 'tab:orange',
         '--', 'v'),
        ('three_phase', series(lambda r: r['runs']['three_phase']['transfer_time_s']),
         'tab:blue', '-', 's'),
        ('ZV shaper', series(lambda r: r['runs']['zv']['transfer_time_s']), 'tab:olive', '-',
         'D'),
    )
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for label, t, color, ls, marker in lines:
        axes[0].plot(d, t, color=color, ls=ls, marker=marker, ms=4, label=label)
        t_star = series(lambda r: r['t_star_s'])
        axes[1].plot(d, t - t_star, color=color, ls=ls, marker=marker, ms=4, label=label)
    for ax in axes:
        ax.set_xscale('log')
        ax.set_xticks(d)
        ax.set_xticklabels([f'{v:g}' for v in d])
        ax.minorticks_off()
        ax.set_xlabel('distance D (m)')
        ax.grid(alpha=0.3)
    axes[0].set_yscale('log')
    axes[0].set_ylabel('transfer time (s)')
    axes[1].set_ylabel('transfer time − T* (s)\n(gaps: did not settle)')
    axes[0].legend(fontsize=7)
    length = rows[0]['cable_length_m']
    fig.suptitle(f'Transfer time against distance, L = {length:g} m, Vmax = '
                 f"{rows[0]['v_max_mps']:g} m/s, drive 3 m/s² + 50 ms", fontsize=10)
    fig.tight_layout()
    name = 'limits_transfer_time.png'
    fig.savefig(out_dir / name, dpi=80)
    plt.close(fig)
    return [name]
