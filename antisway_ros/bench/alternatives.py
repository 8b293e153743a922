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
The methods compared, and the reference move run with each on the nonlinear simulator.

Every method is a controller object with ``set_target`` / ``step`` run by
:func:`antisway_ros.core.simulator.run_scenario` on the same scenario, seed and plant:

* no anti-sway (:class:`~antisway_ros.core.shapers.VelocityStep`), the open-loop ZV and
  ZVD input shapers, tuned to the cable length measured at the start;
* the paper's law as published (``drive_compensation: false``), exact and
  piecewise-linear lines;
* this project's law (drive compensation on, the default), exact and piecewise-linear.
"""

from dataclasses import dataclass
import math
from pathlib import Path
import time
from typing import Callable, Dict, List, Sequence

import numpy as np

from .common import finite_or_none, percentile_summary, run_fields
from ..core.config import ControllerConfig
from ..core.law import AntiSwayController
from ..core.metrics import sway_amplitude
from ..core.scenario import Scenario
from ..core.shapers import VelocityStep, ZVDShaper, ZVShaper
from ..core.simulator import run_scenario

__all__ = ['Method', 'METHODS', 'METHOD_KEYS', 'LAW_KEYS', 'RecordingController',
           'replay_step_times',
           'TimedController', 'run_case', 'run_alternatives', 'plot_alternatives',
           'sway_at_rest', 'false_settled_samples']


@dataclass(frozen=True)
class Method:
    """One controller compared: key, label, plot style and how to build it."""

    key: str
    label: str
    color: str
    build: Callable[[ControllerConfig], object]
    is_law: bool = False


#: Trolley speed, in Vmax, below which the trolley counts as at rest: a speed change of
#: REST_SPEED Vmax still moves the sway amplitude by up to REST_SPEED Vmax tau0 (1 mm here).
REST_SPEED = 1e-3

METHODS = (
    Method('step', 'no anti-sway (velocity step)', 'tab:gray', VelocityStep),
    Method('zv', 'ZV shaper', 'tab:olive', ZVShaper),
    Method('zvd', 'ZVD shaper', 'tab:brown', ZVDShaper),
    Method('paper_exact', "paper's law, exact lines", 'tab:purple',
           lambda c: AntiSwayController(c.replaced(drive_compensation=False,
                                                   switch_line='exact')), True),
    Method('paper_pwl', "paper's law, piecewise-linear lines", 'tab:pink',
           lambda c: AntiSwayController(c.replaced(drive_compensation=False,
                                                   switch_line='piecewise_linear')), True),
    Method('law_exact', 'this law, exact lines', 'tab:blue',
           lambda c: AntiSwayController(c.replaced(drive_compensation=True,
                                                   switch_line='exact')), True),
    Method('law_pwl', 'this law, piecewise-linear lines', 'tab:green',
           lambda c: AntiSwayController(c.replaced(drive_compensation=True,
                                                   switch_line='piecewise_linear')), True),
)
METHOD_KEYS = tuple(m.key for m in METHODS)
LAW_KEYS = tuple(m.key for m in METHODS if m.is_law)
_BY_KEY: Dict[str, Method] = {m.key: m for m in METHODS}


def method(key: str) -> Method:
    """Return the method of a key."""
    return _BY_KEY[key]


class RecordingController:
    """Pass-through to a controller that keeps every target and sample it was given."""

    def __init__(self, inner):
        self.inner = inner
        self.events: List[tuple] = []

    def set_target(self, position_m: float, t: float) -> None:
        """Record and forward a target (m) given at t (s)."""
        self.events.append(('target', t, position_m))
        self.inner.set_target(position_m, t)

    def step(self, measurements, t: float):
        """Record and forward one sample at t (s)."""
        self.events.append(('step', t, measurements))
        return self.inner.step(measurements, t)

    @property
    def planning_in_step_s(self) -> float:
        """Return the inner law's inline planning of its last step, s (0: none)."""
        return getattr(self.inner, 'planning_in_step_s', 0.0)

    @property
    def plan_times_s(self) -> tuple:
        """Return the inner law's plan times, s (none for a law that does not plan)."""
        return tuple(getattr(self.inner, 'plan_times_s', ()))


class TimedController:
    """
    Pass-through to a controller that times every ``step``.

    Two clocks per step: ``time.thread_time`` (CPU time of this thread: what the step
    costs, not counting the time the shared machine gave to other processes) and
    ``time.perf_counter`` (wall).  A law that plans inline (``planning_in_step_s``)
    has that planning time subtracted from both, so the figures are the control step
    alone; the planning is reported from the law's ``plan_times_s``.  A step whose
    CPU time is below the planning's wall time counts as 0 (the planning took more
    wall time than CPU time: it was preempted).
    """

    def __init__(self, inner):
        self.inner = inner
        self.cpu_s: List[float] = []
        self.wall_s: List[float] = []

    def set_target(self, position_m: float, t: float) -> None:
        """Forward a target (m) given at t (s)."""
        self.inner.set_target(position_m, t)

    def step(self, measurements, t: float):
        """Time and forward one sample at t (s)."""
        cpu0, wall0 = time.thread_time(), time.perf_counter()
        out = self.inner.step(measurements, t)
        wall = time.perf_counter() - wall0
        cpu = time.thread_time() - cpu0
        planning = getattr(self.inner, 'planning_in_step_s', 0.0)
        self.cpu_s.append(max(0.0, cpu - planning))
        self.wall_s.append(max(0.0, wall - planning))
        return out

    def summary(self) -> dict:
        """Return the step times (µs: median, p99, max, ...) and the plan times (s)."""
        plans = [float(v) for v in getattr(self.inner, 'plan_times_s', ())]
        return {'cpu_us': percentile_summary(self.cpu_s, 1e6),
                'wall_us': percentile_summary(self.wall_s, 1e6),
                'plan_times_s': plans}


def replay_step_times(events: Sequence[tuple], build, replays: int,
                      clock=time.perf_counter_ns) -> tuple:
    """
    Replay a run's recorded law inputs into fresh laws, timing every ``step()``.

    ``events`` are RecordingController events, ``build()`` returns a fresh law and
    ``clock()`` a time in ns.  A law's inline planning (``planning_in_step_s``) is taken
    out of its step (a step whose time is below it counts as 0).  Returns (times,
    modes): an array of shape (replays, steps) in microseconds, and the mode after
    each step.  The inputs are the same in every replay, and so is the law's work:
    the smallest of a step's times is what it costs without the shared machine's
    other jobs.
    """
    times, modes = [], []
    for _ in range(replays):
        law = build()
        row, modes = [], []
        for kind, t, payload in events:
            if kind == 'target':
                law.set_target(payload, t)
                continue
            start = clock()
            out = law.step(payload, t)
            elapsed = (clock() - start) * 1e-3
            planning = getattr(law, 'planning_in_step_s', 0.0) * 1e6
            row.append(max(0.0, elapsed - planning))
            modes.append(out.mode.value)
        if hasattr(law, 'close'):
            law.close()
        times.append(row)
    return np.array(times, dtype=float).reshape(replays, -1), modes


def false_settled_samples(series, position_tolerance_m: float,
                          sway_tolerance_m: float) -> int:
    """
    Return how many samples the controller reported ``settled`` while the load was not.

    Not settled: the trolley farther than ``position_tolerance_m`` (m) from the target
    or the sway amplitude (true state) above ``sway_tolerance_m`` (m).
    """
    reported = series.mode == 'settled'
    wrong = ((np.abs(series.trolley_position_m - series.target_position_m)
              > position_tolerance_m) | (sway_amplitude(series) > sway_tolerance_m))
    return int(np.count_nonzero(reported & wrong))


def sway_at_rest(series) -> float:
    """
    Return the largest sway amplitude, m, once the trolley is at rest for good (NaN: never).

    At rest: command 0 and |V| <= REST_SPEED x Vmax from that sample to the end of the
    run.  Unlike ``Metrics.residual_sway_m`` (from 1 s after the last stop command) this
    waits for a slow drive to finish its stop, whose last part still changes the sway.
    """
    still = ((np.abs(series.trolley_velocity_mps) <= REST_SPEED * series.v_max_mps)
             & (series.command_mps == 0.0))
    moving = np.nonzero(~still)[0]
    first = int(moving[-1]) + 1 if len(moving) else 0
    if first >= len(series.t):
        return math.nan
    return float(np.max(sway_amplitude(series)[first:]))


def run_case(job) -> dict:
    """
    Run one method on one scenario (worker process).

    ``job`` is (scenario dict, scenario name, method key, options); options may hold
    ``record`` (keep the law's inputs for the step-time replay), ``series`` (return
    the time series for plots), ``time_steps`` (time every step: ``step_times``,
    see :class:`TimedController`) and ``replays`` (with ``time_steps``: replay the
    run's inputs that many times, :func:`replay_step_times`, into
    ``step_times['best_of']``).  Returns the metrics, the run's wall time, the
    samples in which the controller reported ``settled`` wrongly, the peak sway
    amplitude after the target and the readings delivered per measurement.
    """
    data, name, key, options = job
    scenario = Scenario.from_dict(data, default_name=name)
    controller = method(key).build(scenario.controller)
    recorder = (RecordingController(controller)
                if options.get('record') or options.get('replays') else None)
    timer = TimedController(recorder or controller) if options.get('time_steps') else None
    start = time.perf_counter()
    try:
        record = run_scenario(scenario, timer or recorder or controller)
    finally:
        if hasattr(controller, 'close'):
            controller.close()
    wall = time.perf_counter() - start
    series = record.series
    amplitude = sway_amplitude(series)
    after_target = np.isfinite(series.target_position_m)
    out = {'method': key, 'metrics': record.metrics.as_dict(),
           'rejected_commands': record.rejected_commands, 'wall_s': wall,
           'simulated_s': scenario.duration_s,
           'samples': int(len(series.t)),
           'final_amplitude_m': float(amplitude[-1]),
           'sway_at_rest_m': sway_at_rest(series),
           'peak_amplitude_m': float(np.max(amplitude[after_target])),
           'false_settled_samples': false_settled_samples(
               series, scenario.position_tolerance_m, scenario.sway_tolerance_m),
           'final_mode': str(series.mode[-1]),
           'readings_delivered': dict(record.readings_delivered)}
    if timer is not None:
        out['step_times'] = timer.summary()
        replays = options.get('replays', 0)
        if replays and recorder is not None:
            # The run's own inputs again, CPU time per step, the least of the replays.
            times, _ = replay_step_times(
                recorder.events, lambda: method(key).build(scenario.controller), replays,
                time.thread_time_ns)
            out['step_times']['best_of'] = {'replays': replays, **percentile_summary(
                np.min(times, axis=0))}
    if recorder is not None and options.get('record'):
        out['events'] = recorder.events
    if options.get('series'):
        s = record.series
        out['series'] = {
            't': s.t, 'trolley_velocity_mps': s.trolley_velocity_mps,
            'trolley_position_m': s.trolley_position_m,
            'sway_m': s.cable_length_m * np.sin(s.sway_angle_rad),
            'amplitude_m': sway_amplitude(s), 'mode': s.mode}
    return out


def _row(result: dict) -> dict:
    m = result['metrics']
    return {
        'method': result['method'], 'label': method(result['method']).label,
        **run_fields(result),
        'zv_time_s': finite_or_none(m['zv_time_s']),
        'start_phase_s': finite_or_none(m['start_phase_s']),
        'braking_phase_s': finite_or_none(m['braking_phase_s']),
    }


def run_alternatives(scenario_data: dict, scenario_name: str, pool) -> dict:
    """
    Run every method on the reference move; return the JSON section and the extras.

    Returns (section, extras): extras holds the time series (for the plot) and the
    recorded law inputs (for the step-time replay), which do not go into the JSON.
    """
    jobs = [(scenario_data, scenario_name, m.key, {'series': True, 'record': m.is_law})
            for m in METHODS]
    results = pool.run(run_case, jobs, cost=lambda j: 4.0 if method(j[2]).is_law else 1.0)
    scenario = Scenario.from_dict(scenario_data, default_name=scenario_name)
    plant = scenario.plant
    tau0 = math.sqrt(plant.cable_length_m / plant.g_mps2)
    section = {
        'scenario': {
            'name': scenario.name, 'description': scenario.description,
            'distance_m': abs(scenario.targets[0][1] - plant.trolley_position_m),
            'v_max_mps': scenario.controller.v_max_mps,
            'cable_length_m': plant.cable_length_m, 'tau0_s': tau0,
            'drive': {'lag_s': plant.drive.lag_s,
                      'accel_limit_mps2': finite_or_none(plant.drive.accel_limit_mps2)},
            'rate_hz': plant.sensors.rate_hz, 'angle_noise_rad': plant.sensors.angle_noise_rad,
            'duration_s': scenario.duration_s, 'seed': scenario.seed,
            'position_tolerance_m': scenario.position_tolerance_m,
            'sway_tolerance_m': scenario.sway_tolerance_m,
        },
        'rows': [_row(r) for r in results],
    }
    extras = {'series': {r['method']: r['series'] for r in results},
              'events': {r['method']: r['events'] for r in results if 'events' in r}}
    return section, extras


def plot_alternatives(section: dict, extras: dict, out_dir: Path) -> List[str]:
    """Plot trolley velocity, sway and sway amplitude of every method on the reference move."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for m in METHODS:
        s = extras['series'].get(m.key)
        if s is None:
            continue
        style = {'color': m.color, 'lw': 1.0, 'label': m.label}
        axes[0].plot(s['t'], s['trolley_velocity_mps'], **style)
        axes[1].plot(s['t'], 1000.0 * s['sway_m'], **style)
        axes[2].semilogy(s['t'], np.maximum(1000.0 * s['amplitude_m'], 1e-1), **style)
    sc = section['scenario']
    axes[0].set_ylabel('trolley velocity (m/s)')
    axes[1].set_ylabel('load sway L sin θ (mm)')
    axes[2].set_ylabel('sway amplitude (mm)')
    axes[2].axhline(50.0, color='k', ls=':', lw=1, label='50 mm')
    axes[2].set_xlabel('time (s)')
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.legend(*axes[2].get_legend_handles_labels(), loc='lower center', ncol=4, fontsize=7)
    axes[0].set_title(f"Reference move {sc['name']}: {sc['distance_m']:g} m at "
                      f"{sc['v_max_mps']:g} m/s, {sc['cable_length_m']:g} m cable, drive "
                      f"{1000 * sc['drive']['lag_s']:g} ms lag + "
                      f"{sc['drive']['accel_limit_mps2']:g} m/s²", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    name = 'alternatives_nominal.png'
    fig.savefig(out_dir / name, dpi=80)
    plt.close(fig)
    return [name]
