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
"""Shared pieces of the benchmarks: settings, the worker pool, statistics, the machine."""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
import math
import multiprocessing
import os
from pathlib import Path
import platform
import subprocess
from typing import Callable, Iterable, List, Optional, Sequence

import numpy as np

__all__ = ['BenchSettings', 'DEFAULT_SCENARIO', 'Pool', 'machine_info', 'percentile_summary',
           'finite_or_none', 'source_version']

#: The reference move of the benchmark (20 m, 1 m/s, 10 m cable, default drive, noise).
DEFAULT_SCENARIO = (Path(__file__).resolve().parents[2] / 'config' / 'scenarios'
                    / 'nominal_20m.yaml')


@dataclass(frozen=True)
class BenchSettings:
    """
    How much to run; ``full()``, ``quick()`` and ``tiny()`` are the three sizes.

    Attributes
    ----------
    profile : str
        'full', 'quick' or 'tiny' (the test's size); picks the sweep values.
    seed : int
        Seed of the random initial states and of every simulated run's sensor noise.
    states_per_target : int
        Random initial states per target (start and braking) in the optimality benchmark.
    near_nominal_points : int
        Initial sways swept through each nominal manoeuvre (start from rest, braking
        from cruise) in the optimality benchmark.
    relay_step : float
        Integration step of the ideal relay, tau0.
    relay_tolerance : float
        Arrival radius of the ideal relay (phase-plane units).
    dead_zone_radius : float
        Arrival radius of the dead-zone variant of the piecewise-linear relay (the law's
        default ``cruise_tolerance``).
    lp_tol : float
        Relative accuracy of the LP minimum time.
    step_replays : int
        Times the recorded measurements are replayed into a fresh law for the step timing.
    speed_repeats : int
        Repetitions of the simulator-speed measurement (the median is quoted).
    ros : bool
        Measure the ROS nodes (skipped, with the reason, if they cannot be imported).
    ros_samples : int
        Samples (one per control period) of each ROS lockstep run.
    workers : int
        Processes for the optimality and robustness runs.

    """

    profile: str = 'full'
    seed: int = 2026
    states_per_target: int = 300
    near_nominal_points: int = 21
    relay_step: float = 5e-4
    relay_tolerance: float = 2e-3
    dead_zone_radius: float = 0.03
    lp_tol: float = 1e-4
    step_replays: int = 3
    speed_repeats: int = 3
    ros: bool = True
    ros_samples: int = 2000
    workers: int = 2

    @classmethod
    def full(cls, **changes) -> 'BenchSettings':
        """Return the full benchmark (under ~10 minutes on two cores)."""
        return replace(cls(), **changes)

    @classmethod
    def quick(cls, **changes) -> 'BenchSettings':
        """Return the smaller sweep of ``--quick`` (a few minutes)."""
        return replace(cls(profile='quick', states_per_target=40, near_nominal_points=11,
                           step_replays=1, speed_repeats=1, ros_samples=500), **changes)

    @classmethod
    def tiny(cls, **changes) -> 'BenchSettings':
        """Return the smallest run that exercises every section (for the test)."""
        return replace(cls(profile='tiny', states_per_target=3, near_nominal_points=3,
                           step_replays=1, speed_repeats=1, ros=False, ros_samples=100),
                       **changes)

    def as_dict(self) -> dict:
        """Return the settings as a plain dict."""
        return asdict(self)


class Pool:
    """
    Run a function over jobs, in ``workers`` processes (or inline for one worker).

    The processes come from a fork server, not a plain fork: the benchmark process may
    hold DDS threads (the ROS part), and forking a threaded process can deadlock.
    """

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self._executor: Optional[ProcessPoolExecutor] = None

    def run(self, fn: Callable, jobs: Sequence,
            cost: Optional[Callable] = None) -> List:
        """
        Return ``[fn(job) for job in jobs]``, in the order of ``jobs``.

        ``cost(job)`` (optional) estimates a job's run time: the dearest are started
        first so that the two workers finish together.
        """
        jobs = list(jobs)
        if self.workers == 1 or len(jobs) < 2:
            return [fn(job) for job in jobs]
        if self._executor is None:
            self._executor = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context('forkserver'))
        order = list(range(len(jobs)))
        if cost is not None:
            order.sort(key=lambda i: -cost(jobs[i]))
        futures = {i: self._executor.submit(fn, jobs[i]) for i in order}
        return [futures[i].result() for i in range(len(jobs))]

    def close(self) -> None:
        """Stop the worker processes."""
        if self._executor is not None:
            self._executor.shutdown()
            self._executor = None

    def __enter__(self) -> 'Pool':
        """Return the pool."""
        return self

    def __exit__(self, *exc) -> None:
        """Stop the worker processes."""
        self.close()


def finite_or_none(value) -> Optional[float]:
    """Return value as a float, or None if it is NaN or infinite (for strict JSON)."""
    v = float(value)
    return v if math.isfinite(v) else None


def run_fields(raw: dict) -> dict:
    """Return the JSON fields every benchmark row of a simulated run reports (strict JSON)."""
    m = raw['metrics']
    return {
        'settled': bool(m['settled']),
        'transfer_time_s': finite_or_none(m['transfer_time_s']),
        'three_phase_time_s': finite_or_none(m['three_phase_time_s']),
        'excess_over_three_phase_pct': finite_or_none(100.0 * m['excess_over_three_phase']),
        'max_sway_m': finite_or_none(m['max_sway_m']),
        'residual_sway_m': finite_or_none(m['residual_sway_m']),
        'position_error_m': finite_or_none(m['position_error_m']),
        'switch_count': int(m['switch_count']),
        'final_amplitude_m': finite_or_none(raw['final_amplitude_m']),
        'sway_at_rest_m': finite_or_none(raw['sway_at_rest_m']),
        'wall_s': raw['wall_s'],
    }


def percentile_summary(values: Iterable[float], scale: float = 1.0) -> dict:
    """
    Return count, median, p95, p99, max and min of the finite values, times ``scale``.

    Non-finite values are counted in ``not_finite`` and left out of the statistics.
    """
    arr = np.asarray(list(values), dtype=float)
    good = arr[np.isfinite(arr)] * scale
    out = {'count': int(arr.size), 'not_finite': int(arr.size - good.size)}
    if good.size:
        out.update(median=float(np.median(good)), p95=float(np.percentile(good, 95)),
                   p99=float(np.percentile(good, 99)), max=float(np.max(good)),
                   min=float(np.min(good)), mean=float(np.mean(good)))
    return out


def source_version() -> dict:
    """Return the git commit of the code measured and whether the core differs from it."""
    root = Path(__file__).resolve().parents[2]

    def git(*args) -> Optional[str]:
        try:
            done = subprocess.run(['git', '-C', str(root), *args], capture_output=True,
                                  text=True, timeout=10, check=True)
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout.strip()

    commit = git('rev-parse', 'HEAD')
    changed = git('status', '--porcelain', '--', 'antisway_ros/core')
    return {'commit': commit or 'unknown',
            'core_modified': None if changed is None else bool(changed)}


def machine_info() -> dict:
    """Return the CPU model, core count, load, Python and library versions."""
    model = 'unknown'
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as f:
            for line in f:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = (math.nan,) * 3
    import matplotlib
    import scipy
    return {
        'cpu_model': model,
        'cores': os.cpu_count(),
        'load_average_1_5_15min': [round(v, 2) for v in load],
        'python': platform.python_version(),
        'implementation': platform.python_implementation(),
        'platform': platform.platform(),
        'numpy': np.__version__,
        'scipy': scipy.__version__,
        'matplotlib': matplotlib.__version__,
    }
