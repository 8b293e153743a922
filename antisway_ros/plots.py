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
PNG plots of runs (:class:`~antisway_ros.core.metrics.RunSeries`), for the analysis CLI.

No ROS and no pyplot: each plot is its own matplotlib Figure drawn by the Agg canvas,
so these functions leave no global state behind and work without a display.

* :func:`plot_phase_plane` — the law's phase point (psi, phi) over the theoretical
  (exact) and the implemented (piecewise-linear) switch lines of the start and the
  braking mode, like Figure 2 of the paper.
* :func:`plot_time_series` — trolley position, velocity command and trolley velocity,
  sway angle and cable length against time, with the law's modes shaded.

One run is coloured by mode; several runs are overlaid with one colour per run.
"""

from pathlib import Path
from typing import List, Sequence, Tuple, Union

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
import numpy as np

from .core.metrics import RunSeries, true_phase_point
from .core.switch_lines import SwitchLine

__all__ = ['MODE_COLORS', 'mode_segments', 'plot_phase_plane', 'plot_time_series']

#: Colour of each mode of :class:`antisway_ros.core.law.Mode` ('' = no controller step yet).
MODE_COLORS = {'': '#bbbbbb', 'idle': '#888888', 'start': '#e6851e', 'cruise': '#3a9e3a',
               'braking': '#d62728', 'settled': '#1f77b4', 'fault': '#7f3f98',
               'regulating': '#bcbd22', 'planned': '#8c564b'}
#: Colours of overlaid runs, in order.
RUN_COLORS = ('#1f77b4', '#e7298a', '#ff7f0e', '#7570b3', '#a6761d', '#17becf')
#: psi range of the switch lines, dimensionless: both targets and the arcs around them.
PSI_RANGE = (-1.0, 2.5)
#: Resolution of the PNG files, dots per inch (small files for the README).
DPI = 90


def mode_segments(series: RunSeries) -> List[Tuple[str, int, int]]:
    """
    Return the runs of equal mode as (mode, first index, index after the last).

    The samples ``first ... after - 1`` hold the mode; a segment spans the time from
    ``t[first]`` to ``t[after]`` (to the last sample for the final segment).
    """
    mode = np.asarray(series.mode)
    if len(mode) == 0:
        return []
    changes = np.nonzero(mode[1:] != mode[:-1])[0] + 1
    starts = np.concatenate(([0], changes))
    ends = np.concatenate((changes, [len(mode)]))
    return [(str(mode[a]), int(a), int(b)) for a, b in zip(starts, ends)]


def _run_width(i: int) -> float:
    """Line width of overlaid run i: later runs thinner, so runs that coincide all show."""
    return max(0.8, 2.6 - 0.6 * i)


def _segment_span(series: RunSeries, first: int, after: int, t0: float) -> Tuple[float, float]:
    t = series.t
    return t[first] - t0, t[min(after, len(t) - 1)] - t0


def _mode_legend(modes, alpha: float) -> List[Patch]:
    return [Patch(facecolor=MODE_COLORS[m], alpha=alpha, label=m or '(no step yet)')
            for m in MODE_COLORS if m in modes]


def _check(series_list: Sequence[RunSeries], labels: Sequence[str]) -> None:
    if not series_list:
        raise ValueError('nothing to plot: no runs given')
    if len(labels) != len(series_list):
        raise ValueError(f'{len(series_list)} runs but {len(labels)} labels')


def _save(figure: Figure, path: Union[str, Path], dpi: float) -> Path:
    path = Path(path)
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=dpi, format='png')
    return path


def _phase_points(series: RunSeries) -> Tuple[np.ndarray, np.ndarray]:
    """Return the decision phase points, the true ones where the law plans or regulates."""
    psi, phi = series.psi.copy(), series.phi.copy()
    own = np.isin(series.mode, ('planned', 'regulating')) & ~np.isfinite(psi)
    if own.any():
        true_psi, true_phi = true_phase_point(series)
        psi[own], phi[own] = true_psi[own], true_phi[own]
    return psi, phi


def plot_phase_plane(series_list: Sequence[RunSeries], labels: Sequence[str],
                     path: Union[str, Path], *, dpi: float = DPI) -> Path:
    """
    Draw the phase-plane trajectories over the switch lines into the PNG file ``path``.

    The trajectory is the phase point the law decided on (``psi``, ``phi``:
    dimensionless, move frame, scaled with the velocity level and the cable length); a
    planned motion and the terminal regulator decide on no switch line, and are drawn
    at the true state's phase point (:func:`~antisway_ros.core.metrics.true_phase_point`);
    other samples without one (NaN: no step, or idle) are left out.  The lines are the start
    (target (1, 0)) and braking (target (0, 0)) lines of both kinds at their ideal
    radius.  Returns the path written.
    """
    _check(series_list, labels)
    figure = Figure(figsize=(8.0, 6.0), layout='constrained')
    ax = figure.add_subplot()
    psi = np.linspace(PSI_RANGE[0], PSI_RANGE[1], 1401)
    for mode, color in (('start', '#9a9a9a'), ('braking', '#404040')):
        ax.plot(psi, SwitchLine('exact', mode).phi_f(psi), color=color, lw=1.4,
                label=f'{mode} switch line, theoretical (exact)')
        ax.plot(psi, SwitchLine('piecewise_linear', mode).phi_f(psi), color=color, lw=1.4,
                ls='--', label=f'{mode} switch line, implemented (piecewise-linear)')
    for mode in ('start', 'braking'):
        ax.plot(*SwitchLine('exact', mode).target, marker='o', color='black', ms=5, ls='none')
    seen_modes = set()
    for i, (series, label) in enumerate(zip(series_list, labels)):
        psi_run, phi_run = _phase_points(series)
        if len(series_list) == 1:
            for mode, first, after in mode_segments(series):
                # Each segment runs on to the next one's first point: no gap where it changes.
                stop = min(after + 1, len(series.t))
                if np.isfinite(psi_run[first:stop]).any():
                    seen_modes.add(mode)
                    ax.plot(psi_run[first:stop], phi_run[first:stop], lw=1.6,
                            color=MODE_COLORS[mode])
        else:
            ax.plot(psi_run, phi_run, lw=_run_width(i),
                    color=RUN_COLORS[i % len(RUN_COLORS)], label=label)
    ax.axhline(0.0, color='#cccccc', lw=0.8, zorder=0)
    ax.axvline(0.0, color='#cccccc', lw=0.8, zorder=0)
    ax.set_xlim(*PSI_RANGE)
    ax.set_ylim(-2.4, 2.4)
    ax.set_xlabel('ψ, load velocity / velocity level (move frame)')
    ax.set_ylabel('φ, scaled sway −θ√(gL) / velocity level')
    title = labels[0] if len(series_list) == 1 else ', '.join(labels)
    ax.set_title(f'Phase plane: {title}')
    handles = ax.get_legend_handles_labels()[0] + _mode_legend(seen_modes, alpha=1.0)
    ax.legend(handles=handles, fontsize=8, loc='lower left')
    return _save(figure, path, dpi)


def plot_time_series(series_list: Sequence[RunSeries], labels: Sequence[str],
                     path: Union[str, Path], *, dpi: float = DPI) -> Path:
    """
    Draw the time series of the runs into the PNG file ``path``.

    Panels: trolley position (m, with the target dashed), velocity command (dashed,
    held from one sample to the next) and trolley velocity (m/s), sway angle (deg) and
    cable length (m), against the time since each run's first sample (s).  One run:
    its modes shade every panel.  Several: a strip on top shows each run's modes.
    Returns the path written.
    """
    _check(series_list, labels)
    several = len(series_list) > 1
    ratios = ([0.25 + 0.12 * len(series_list)] if several else []) + [1.0, 1.0, 1.0, 0.7]
    figure = Figure(figsize=(8.0, 9.0 + (1.0 if several else 0.0)), layout='constrained')
    axes = figure.subplots(len(ratios), 1, sharex=True, gridspec_kw={'height_ratios': ratios})
    strip, (ax_x, ax_v, ax_sway, ax_length) = (axes[0], axes[1:]) if several else (None, axes)
    seen_modes = set()
    for i, (series, label) in enumerate(zip(series_list, labels)):
        t = series.t - series.t[0]
        if several:
            line = {'color': RUN_COLORS[i % len(RUN_COLORS)], 'lw': _run_width(i)}
            reference = dict(line, lw=max(0.8, line['lw'] - 0.8))
            name = f'{label}: '
        else:
            line, reference, name = {'color': '#1f77b4', 'lw': 1.5}, {'color': '#000000'}, ''
        ax_x.plot(t, series.trolley_position_m, label=f'{name}trolley position', **line)
        ax_x.plot(t, series.target_position_m, ls=':', label=f'{name}target', **reference)
        ax_v.step(t, series.command_mps, where='post', ls='--',
                  label=f'{name}velocity command', **reference)
        ax_v.plot(t, series.trolley_velocity_mps, label=f'{name}trolley velocity', **line)
        ax_sway.plot(t, np.degrees(series.sway_angle_rad), label=label if several else None,
                     **line)
        ax_length.plot(t, series.cable_length_m, **line)
        for mode, first, after in mode_segments(series):
            seen_modes.add(mode)
            start, end = _segment_span(series, first, after, series.t[0])
            shade = MODE_COLORS[mode]
            if several:
                strip.broken_barh([(start, end - start)], (i - 0.4, 0.8), color=shade)
            else:
                for ax in (ax_x, ax_v, ax_sway, ax_length):
                    ax.axvspan(start, end, color=shade, alpha=0.15, lw=0)
    if several:
        strip.set_yticks(range(len(labels)), labels, fontsize=8)
        strip.set_ylim(len(labels) - 0.5, -0.5)
        strip.set_title('Modes')
    ax_x.set_ylabel('position, m')
    ax_v.set_ylabel('velocity, m/s')
    ax_sway.set_ylabel('sway angle, deg')
    ax_length.set_ylabel('cable length, m')
    ax_length.set_xlabel('time since the first sample, s')
    ax_x.legend(fontsize=8, loc='lower right')
    ax_v.legend(fontsize=8, loc='center')
    if several:
        ax_sway.legend(fontsize=8, loc='upper right')
    figure.legend(handles=_mode_legend(seen_modes, alpha=0.35), loc='outside lower center',
                  ncol=len(seen_modes), fontsize=8, title='mode')
    for ax in (ax_x, ax_v, ax_sway, ax_length):
        ax.grid(True, lw=0.4, alpha=0.5)
    title = labels[0] if not several else ', '.join(labels)
    figure.suptitle(f'Run: {title}')
    return _save(figure, path, dpi)
