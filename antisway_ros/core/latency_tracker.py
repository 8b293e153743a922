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
The sway sensor's and the position sensor's latencies, identified from the first move.

A camera-type sway sensor delivers its angle 30-100 ms late, and often stamps it on
arrival: a latency left off the configuration turns every terminal switch of the three
phases into a late one.  The start from rest shows it plainly: the trolley's motion is
measured, the pendulum's answer to it is known (the linear pendulum ``p'' = omega^2
(x - p)`` of the load's position p under the trolley's x, with the measured cable
length), and the measured angle is that answer shifted by the unknown delay.

:class:`LatencyTracker` records the angle and velocity readings of the first
:data:`WINDOW_S` seconds of a start from rest (load at rest, cable steady), then finds
the extra delay ``d`` (on top of the configured latency) and the sensor's bias that
fit the readings best, by a grid search over ``d`` with the bias solved in closed
form.  The fit is taken only when the sway it saw stands well above the sensor's noise.
:class:`PositionLatencyTracker` does the same for a position encoder read late (its
readings lag the integrated speed by speed x delay).  Units: s, rad, m, m/s.
"""

import math
from typing import List, Optional, Tuple

import numpy as np
from scipy.signal import lfilter

__all__ = ['LatencyTracker', 'PositionLatencyTracker', 'WINDOW_S', 'MAX_EXTRA_S',
           'POSITION_WINDOW_S', 'MAX_POSITION_EXTRA_S']

#: Readings of the start kept for the fit, s after the first command.
WINDOW_S = 0.6
#: Largest extra delay searched, s (camera-type sensors: up to 0.1 s and more).
MAX_EXTRA_S = 0.2
#: Grid step of the search, s; the minimum is refined by a parabola through its
#: neighbours.
_GRID_S = 0.0025
#: Integration step of the pendulum's answer, s.
_DT = 0.001
#: A delay is taken only if it leaves at most this fraction of the misfit at none.
_SIGNIFICANT = 0.8
#: Smallest peak of the pendulum's answer, rad, for the fit to count (the angle
#: sensor's noise is ~5e-4 rad).
_MIN_SWAY_RAD = 0.005


class LatencyTracker:
    """
    The extra latency of the angle readings (see the module docstring).

    ``begin(t)`` when a start from rest is commanded at t (s); feed every accepted
    reading with :meth:`angle` and :meth:`velocity` (their times with the configured
    latency taken off); :meth:`update` returns the extra latency, s, once, when the
    window is over and the fit is good; else None.
    """

    def __init__(self, g_mps2: float):
        self._g = g_mps2
        self._t0: Optional[float] = None
        self._length = math.nan
        self._angles: List[Tuple[float, float]] = []
        self._speeds: List[Tuple[float, float]] = []
        self.done = False
        self.extra_s = 0.0   # the identified extra latency, s (0 until identified)

    def begin(self, t: float, velocity_mps: float, length_m: float) -> None:
        """Start recording at time t (s), the trolley at ``velocity_mps`` (m/s)."""
        if self.done or self._t0 is not None:
            return
        self._t0 = t
        self._length = length_m
        self._speeds = [(t - 1.0, velocity_mps), (t, velocity_mps)]

    def cancel(self) -> None:
        """Drop the recording (the start was not from rest, or the cable moved)."""
        self._t0 = None
        self._angles, self._speeds = [], []

    def angle(self, t: float, value_rad: float) -> None:
        """Take an angle reading measured at t (s)."""
        if self._t0 is not None:
            self._angles.append((t, value_rad))

    def velocity(self, t: float, value_mps: float) -> None:
        """Take a trolley speed reading measured at t (s)."""
        if self._t0 is not None and t > self._speeds[-1][0]:
            self._speeds.append((t, value_mps))

    def update(self, t: float) -> Optional[float]:
        """Return the extra latency, s, when the window closes at t with a good fit."""
        if self._t0 is None or self.done or t < self._t0 + WINDOW_S:
            return None
        self.done = True
        extra = self._fit()
        self._angles, self._speeds = [], []
        self._t0 = None
        if extra is None:
            return None
        self.extra_s = extra
        return extra

    def _answer(self, t_end: float) -> Tuple[np.ndarray, np.ndarray]:
        """Return (grid s, the linear pendulum's angle rad) under the measured speed."""
        ts, vs = np.array(self._speeds).T
        grid = np.arange(self._t0 - MAX_EXTRA_S, t_end + _DT, _DT)
        v = np.interp(grid, ts, vs)
        omega2 = self._g / self._length
        # Semi-implicit Euler of the load's offset q = p - x: q'' = -omega^2 q - x''.
        # x'' from the speed's differences; the load at rest before the start.
        accel = np.gradient(v, _DT)
        # The same recursion as a filter (one call, not a Python loop over the grid):
        # q_k = (2 - omega^2 dt^2) q_{k-1} - q_{k-2} - dt^2 x''_k.
        out = lfilter([-_DT * _DT], [1.0, -(2.0 - omega2 * _DT * _DT), 1.0], accel)
        return grid, out / self._length

    def _fit(self) -> Optional[float]:
        if len(self._angles) < 10 or not math.isfinite(self._length):
            return None
        t, theta = np.array(self._angles).T
        delays = np.arange(0.0, MAX_EXTRA_S + 1e-12, _GRID_S)
        # The answer once, on its grid; each delay only shifts where it is read.
        grid, answer = self._answer(float(t.max()))
        # Every delay at once: row i reads the answer at t - delays[i].
        models = np.interp((t[None, :] - delays[:, None]).ravel(), grid, answer).reshape(
            len(delays), len(t))
        peak = float(np.max(np.abs(models)))
        r = theta[None, :] - models
        r -= r.mean(axis=1, keepdims=True)           # each delay's own bias taken off
        costs = np.einsum('ij,ij->i', r, r)
        if peak < _MIN_SWAY_RAD:
            return None
        k = int(np.argmin(costs))
        if costs[k] > _SIGNIFICANT * costs[0]:
            return None  # a delay explains too little of the misfit: the sensor's noise
        if 0 < k < len(delays) - 1:
            c0, c1, c2 = costs[k - 1], costs[k], costs[k + 1]
            denom = c0 - 2.0 * c1 + c2
            shift = 0.5 * (c0 - c2) / denom if denom > 0.0 else 0.0
            return float(delays[k] + max(-1.0, min(1.0, shift)) * _GRID_S)
        return float(delays[k])


#: Position readings of the first move kept for the fit, s after its start (at least).
POSITION_WINDOW_S = 3.0
#: Largest position latency searched, s.
MAX_POSITION_EXTRA_S = 0.3


class PositionLatencyTracker:
    """
    The extra latency of the trolley-position readings.

    A position read ``d`` late at speed v is v d behind: the readings, less the travel
    the drive model integrates from the commands and the measured speed, are
    ``c - d v`` with c a constant offset.  Fitted by least squares over the first
    :data:`POSITION_WINDOW_S` seconds of the first move, once the trolley has been both
    at rest and at speed (the two columns apart).  ``step(t, travel_m, speed_mps)``
    every control step: the modelled travel since the previous step and the modelled
    speed; :meth:`position` with each new reading.
    """

    def __init__(self):
        self._t0: Optional[float] = None
        self._x = 0.0
        self._track: List[Tuple[float, float, float]] = []  # (t, X, v) at control steps
        self._rows: List[Tuple[float, float]] = []           # (reading - X, v)
        self.done = False
        self.extra_s = 0.0

    def begin(self, t: float) -> None:
        """Start recording at time t (s), the trolley at rest."""
        if not self.done and self._t0 is None:
            self._t0 = t

    def cancel(self) -> None:
        """Drop the recording."""
        self._t0 = None
        self._x = 0.0
        self._track, self._rows = [], []

    def step(self, t: float, travel_m: float, speed_mps: float) -> None:
        """Advance the modelled position by ``travel_m`` (m) to time t (s)."""
        if self._t0 is None:
            return
        self._x += travel_m
        self._track.append((t, self._x, speed_mps))

    def position(self, t: float, value_m: float) -> None:
        """Take a position reading measured at t (s)."""
        if self._t0 is None or len(self._track) < 2 or t < self._track[0][0]:
            return
        ts, xs, vs = (np.array(c) for c in zip(*self._track[-50:]))
        if t > ts[-1]:
            return
        self._rows.append((value_m - float(np.interp(t, ts, xs)),
                           float(np.interp(t, ts, vs))))

    def update(self, t: float, v_level_mps: float) -> Optional[float]:
        """Return the extra latency, s, once the window is over and the fit is good."""
        if self._t0 is None or self.done or t < self._t0 + POSITION_WINDOW_S:
            return None
        rows = np.array(self._rows) if self._rows else np.empty((0, 2))
        self.cancel()
        if len(rows) < 10:
            return None
        speeds = rows[:, 1]
        if np.max(np.abs(speeds)) - np.min(np.abs(speeds)) < 0.5 * v_level_mps:
            return None  # no rest-and-speed contrast: try again on a later move
        self.done = True
        design = np.column_stack([np.ones(len(rows)), -speeds])
        (_, extra), *_ = np.linalg.lstsq(design, rows[:, 0], rcond=None)
        extra = float(extra)
        if not 0.0 < extra <= MAX_POSITION_EXTRA_S:
            return None
        self.extra_s = extra
        return extra
