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
Optimality: the relay of each switch line against the independent minimum time.

For random initial states in the (psi, phi) plane and both targets (start -> (1, 0),
braking -> (0, 0)) three closed loops run on the linear model with an ideal drive
(:func:`antisway_ros.core.phase_relay.relay_transfer`):

* the exact lines, arriving within ``relay_tolerance``;
* the paper's piecewise-linear lines, arriving within the same radius;
* the piecewise-linear lines with a dead zone: arriving within ``dead_zone_radius``
  (the law's ``cruise_tolerance``), as the paper's implementation does.

Each time is compared with the LP minimum time to the exact target
(:func:`antisway_ros.core.minimum_time.minimum_time_bounds`), which knows nothing of
switch lines.  All times are dimensionless (units of tau0 = sqrt(L/g)).
"""

import math
from pathlib import Path
from typing import Dict, List

import numpy as np

from .common import BenchSettings, finite_or_none, percentile_summary
from ..core.errors import ParameterError
from ..core.minimum_time import minimum_time_bounds, TARGETS
from ..core.phase_relay import relay_transfer
from ..core.switch_lines import SwitchLine

__all__ = ['LINES', 'random_states', 'run_optimality', 'plot_optimality', 'PAPER_CLAIM']

#: The closed loops compared: key -> (switch-line kind, arrival radius setting, label).
LINES = {
    'exact': ('exact', 'relay_tolerance', 'exact lines'),
    'pwl': ('piecewise_linear', 'relay_tolerance', 'piecewise-linear lines'),
    'pwl_dead_zone': ('piecewise_linear', 'dead_zone_radius',
                      'piecewise-linear lines + dead zone'),
}
#: The paper's claim for its piecewise-linear lines: within 10 % of the optimum.
PAPER_CLAIM = 0.10
#: Half-width of the box of initial states around the target, phase-plane units.
BOX = 2.0
#: The nominal manoeuvre of each target: start from rest, braking from cruise.
NOMINAL = {'start': (0.0, 0.0), 'braking': (1.0, 0.0)}
#: Largest initial sway |phi0| of the sweep through the nominal manoeuvre: the load at a
#: turning point of its swing, displaced by up to half of Vmax tau0.
NEAR_NOMINAL_SWAY = 0.5


def random_states(n: int, mode: str, rng: np.random.Generator) -> np.ndarray:
    """Return n states (psi0, phi0) uniform in the box of half-width BOX around the target."""
    psi_t, phi_t = TARGETS[mode]
    return np.column_stack([psi_t + rng.uniform(-BOX, BOX, n),
                            phi_t + rng.uniform(-BOX, BOX, n)])


def _state_job(job) -> dict:
    """Run the LP and the three relays from one state (worker process)."""
    mode, psi0, phi0, settings = job
    row = {'mode': mode, 'psi0': psi0, 'phi0': phi0}
    try:
        lo, hi = minimum_time_bounds(psi0, phi0, mode, settings.lp_tol)
        row.update(t_min=0.5 * (lo + hi), t_min_lo=lo, t_min_hi=hi)
    except ParameterError:
        # Within ~1e-6 of a last arc the LP cannot resolve the time: the state is dropped.
        row.update(t_min=math.nan, t_min_lo=math.nan, t_min_hi=math.nan)
    for key, (kind, radius_name, _) in LINES.items():
        run = relay_transfer(SwitchLine(kind, mode), psi0, phi0, step=settings.relay_step,
                             tolerance=getattr(settings, radius_name))
        row[key] = {'time': run.time, 'switches': run.switches, 'reached': run.reached}
    return row


def _excess(row: dict, key: str) -> float:
    """Relative excess of a relay's time over the minimum (NaN: not reached or no LP)."""
    t = row[key]['time']
    if not row[key]['reached'] or not math.isfinite(row['t_min']) or row['t_min'] <= 0.0:
        return math.nan
    return t / row['t_min'] - 1.0


def _summary(rows: List[dict], key: str) -> dict:
    with_lp = [r for r in rows if math.isfinite(r['t_min'])]
    excess = np.array([_excess(r, key) for r in with_lp])
    absolute = np.array([r[key]['time'] - r['t_min'] if r[key]['reached'] else math.nan
                         for r in with_lp])
    reached = np.array([r[key]['reached'] for r in with_lp], dtype=bool)
    good = excess[np.isfinite(excess)]
    return {
        'states': len(with_lp),
        'reached': int(reached.sum()),
        'not_reached': int((~reached).sum()),
        'excess_pct': percentile_summary(excess, 100.0),
        'excess_abs_tau0': percentile_summary(absolute),
        'within_paper_claim': int(np.count_nonzero(good <= PAPER_CLAIM)),
        'within_paper_claim_share': (float(np.count_nonzero(good <= PAPER_CLAIM)) / len(with_lp)
                                     if with_lp else math.nan),
        'switches_median': float(np.median([r[key]['switches'] for r in with_lp]))
        if with_lp else math.nan,
    }


def run_optimality(settings: BenchSettings, pool) -> dict:
    """Run the optimality benchmark; return its JSON section (with every state's row)."""
    rng = np.random.default_rng(settings.seed)
    sways = np.linspace(-NEAR_NOMINAL_SWAY, NEAR_NOMINAL_SWAY, settings.near_nominal_points)
    jobs = []
    for mode in ('start', 'braking'):
        psi0, phi0 = NOMINAL[mode]
        jobs.append((mode, psi0, phi0, settings))
        for psi0, phi0 in random_states(settings.states_per_target, mode, rng):
            jobs.append((mode, float(psi0), float(phi0), settings))
        jobs += [(mode, NOMINAL[mode][0], float(phi0), settings) for phi0 in sways]
    rows = pool.run(_state_job, jobs)
    nominal = {}
    near_nominal = {}
    out_rows = {}
    summary: Dict[str, dict] = {}
    n_random = settings.states_per_target
    for mode in ('start', 'braking'):
        mode_rows = [r for r in rows if r['mode'] == mode]
        nominal_row = mode_rows[0]
        random_rows = mode_rows[1:1 + n_random]
        near_nominal[mode] = [{
            'psi0': r['psi0'], 'phi0': r['phi0'], 't_min': finite_or_none(r['t_min']),
            **{key: finite_or_none(r[key]['time']) for key in LINES},
            **{key + '_excess_pct': finite_or_none(100.0 * _excess(r, key)) for key in LINES}}
            for r in mode_rows[1 + n_random:]]
        nominal[mode] = {
            'psi0': nominal_row['psi0'], 'phi0': nominal_row['phi0'],
            't_min': nominal_row['t_min'],
            **{key: {'time': nominal_row[key]['time'],
                     'excess_pct': 100.0 * _excess(nominal_row, key)} for key in LINES}}
        summary[mode] = {key: _summary(random_rows, key) for key in LINES}
        summary[mode]['lp_unresolved'] = sum(1 for r in random_rows
                                             if not math.isfinite(r['t_min']))
        out_rows[mode] = [{
            'psi0': r['psi0'], 'phi0': r['phi0'], 't_min': finite_or_none(r['t_min']),
            **{key: finite_or_none(r[key]['time']) for key in LINES},
            **{key + '_switches': r[key]['switches'] for key in LINES}} for r in random_rows]
    return {
        'method': {
            'model': 'linear phase-plane model, ideal drive, continuous relay integrated '
                     'exactly in steps of relay_step',
            'box': f'psi0 in target_psi +- {BOX:g}, phi0 in +- {BOX:g}, uniform, '
                   f'seed {settings.seed}',
            'relay_step_tau0': settings.relay_step,
            'relay_tolerance': settings.relay_tolerance,
            'dead_zone_radius': settings.dead_zone_radius,
            'lp_tol': settings.lp_tol,
            'lines': {key: label for key, (_, _, label) in LINES.items()},
        },
        'nominal': nominal,
        'near_nominal': near_nominal,
        'summary': summary,
        'states': out_rows,
    }


def plot_optimality(section: dict, out_dir: Path) -> List[str]:
    """Write the excess maps and distributions; return the file names."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    names = []
    keys = ('pwl', 'pwl_dead_zone')
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 9.5), sharex=False)
    norm = TwoSlopeNorm(vmin=0.0, vcenter=100.0 * PAPER_CLAIM, vmax=200.0)
    scatter = None
    for i, mode in enumerate(('start', 'braking')):
        rows = section['states'][mode]
        psi = np.array([r['psi0'] for r in rows])
        phi = np.array([r['phi0'] for r in rows])
        t_min = np.array([np.nan if r['t_min'] is None else r['t_min'] for r in rows])
        line = SwitchLine('exact', mode)
        grid = np.linspace(psi.min() if len(psi) else -1, psi.max() if len(psi) else 1, 400)
        for j, key in enumerate(keys):
            ax = axes[i, j]
            t = np.array([np.nan if r[key] is None else r[key] for r in rows])
            excess = 100.0 * (t / t_min - 1.0)
            ok = np.isfinite(excess)
            scatter = ax.scatter(psi[ok], phi[ok], c=np.clip(excess[ok], 0.0, 200.0),
                                 cmap='RdYlGn_r', norm=norm, s=14, edgecolors='none')
            if (~ok).any():
                ax.scatter(psi[~ok], phi[~ok], marker='x', color='k', s=18,
                           label='not reached')
            ax.plot(grid, line.phi_f(grid), color='0.3', lw=1.0, label='exact switch line')
            pwl = SwitchLine('piecewise_linear', mode)
            ax.plot(grid, pwl.phi_f(grid), color='tab:blue', lw=1.0, ls='--',
                    label='piecewise-linear line')
            psi_n, phi_n = NOMINAL[mode]
            ax.plot([psi_n], [phi_n], marker='*', color='k', ms=11, ls='none',
                    label='nominal manoeuvre')
            ax.plot(*TARGETS[mode], marker='o', mfc='none', color='k', ms=8, ls='none',
                    label='target')
            ax.set_xlim(TARGETS[mode][0] - BOX, TARGETS[mode][0] + BOX)
            ax.set_ylim(-BOX, BOX)
            ax.set_xlabel('initial load velocity ψ0 (Vmax)')
            ax.set_ylabel('initial scaled sway φ0 (Vmax)')
            radius = (section['method']['relay_tolerance'] if key == 'pwl'
                      else section['method']['dead_zone_radius'])
            ax.set_aspect('equal')
            dead_zone = ' + dead zone' if key == 'pwl_dead_zone' else ''
            ax.set_title(f'{mode}{dead_zone}: arrival radius {radius:g}', fontsize=9)
            ax.legend(fontsize=6, loc='lower left')
    fig.colorbar(scatter, ax=axes, label='excess over the LP minimum time (%)  [10 % = '
                 "paper's claim]", shrink=0.8)
    fig.suptitle('Piecewise-linear switch lines: time excess over the minimum, by initial state')
    names.append('optimality_pwl_excess_map.png')
    fig.savefig(out_dir / names[-1], dpi=80)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, mode in zip(axes, ('start', 'braking')):
        rows = section['states'][mode]
        t_min = np.array([np.nan if r['t_min'] is None else r['t_min'] for r in rows])
        for key, (_, _, label) in LINES.items():
            t = np.array([np.nan if r[key] is None else r[key] for r in rows])
            excess = 100.0 * (t / t_min - 1.0)[np.isfinite(t_min)]
            total = len(excess)
            # A state never reached keeps the curve below 1.
            excess = np.sort(excess[np.isfinite(excess)])
            if not len(excess):
                continue
            share = np.arange(1, len(excess) + 1) / total
            ax.step(excess, share, where='post', label=label)
        ax.axvline(100.0 * PAPER_CLAIM, color='k', ls=':', lw=1, label="paper's 10 %")
        ax.set_xscale('symlog', linthresh=1.0)
        ax.set_xlim(left=-3.0)
        ax.set_xlabel('excess over the LP minimum time (%)')
        ax.set_ylabel('share of initial states')
        ax.set_title(f'{mode} target: cumulative distribution', fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    names.append('optimality_excess_cdf.png')
    fig.savefig(out_dir / names[-1], dpi=80)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, mode in zip(axes, ('start', 'braking')):
        rows = section['near_nominal'][mode]
        phi0 = np.array([r['phi0'] for r in rows])
        for key, (_, _, label) in LINES.items():
            excess = np.array([np.nan if r[key + '_excess_pct'] is None
                               else r[key + '_excess_pct'] for r in rows])
            ax.plot(phi0, excess, marker='o', ms=3, label=label)
        ax.axhline(100.0 * PAPER_CLAIM, color='k', ls=':', lw=1, label="paper's 10 %")
        ax.set_yscale('symlog', linthresh=1.0)
        ax.set_xlabel('initial scaled sway φ0 (Vmax)')
        ax.set_ylabel('excess over the LP minimum time (%)')
        psi_n = NOMINAL[mode][0]
        what = 'start from rest' if mode == 'start' else 'braking from cruise'
        ax.set_title(f'{what} with an initial sway: ψ0 = {psi_n:g}, φ0 varied', fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    names.append('optimality_near_nominal.png')
    fig.savefig(out_dir / names[-1], dpi=80)
    plt.close(fig)
    return names
