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
The sample gate: the first step of the law's data path, and its one fault detector.

Every control period the gate takes the latest reading of each measurement
(:class:`~antisway_ros.core.sample.Sample`) and decides what the law may use:

* **New or held.**  A reading whose stamp the gate has not seen is new; it is checked
  once.  A held reading is the last accepted one, used with its age.
* **Plausible.**  A new reading must be finite, inside the measurement's physical
  range and no further from the last accepted reading than the physics allows in the
  time between them (plus an allowance for sensor noise).  A reading that fails is
  rejected with the reason, counted, and never reaches the law; the last accepted
  reading stays in use.
* **Fresh.**  A reading's age is the control time minus the time it was taken (its
  stamp minus the measurement's configured latency).  It is stale when older than
  ``latency + max(measurement_timeout_s, STALE_PERIODS x the measurement's own
  period)``, so each sensor is judged at its own rate.  A required measurement that is
  stale is a fault.
* **Time.**  A control clock that goes backwards, or jumps forward by more than
  :data:`CLOCK_JUMP_S`, is reported: the law cannot predict across it.

The gate only reports; the mode machine decides what a fault does (one fault path).
Units: s, rad, m, m/s.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Optional, Tuple

from .sample import MEASUREMENTS, REQUIRED_MEASUREMENTS, Sample

__all__ = ['GatedReading', 'GateResult', 'SampleGate', 'Plausibility', 'gate_settings',
           'STALE_PERIODS', 'CLOCK_JUMP_S']

#: A reading is stale after this many of its sensor's own periods (beyond its latency,
#: and never sooner than measurement_timeout_s).
STALE_PERIODS = 3.0
#: A forward step of the control clock longer than this, s, is a jump, not a late tick.
CLOCK_JUMP_S = 1.0
#: A stamp this far ahead of the control clock, s, is from another time base.
FUTURE_TOLERANCE_S = 0.05


@dataclass(frozen=True)
class Plausibility:
    """
    The physical limits of one measurement.

    A reading must lie in [low, high] and within ``max_rate * dt + allowance`` of the
    last accepted reading ``dt`` seconds before it (``allowance`` covers sensor noise).
    """

    low: float
    high: float
    max_rate: float
    allowance: float

    def problem(self, value: float, last: Optional[Tuple[float, float]],
                measured_s: float, unit: str) -> Optional[str]:
        """Return why ``value`` is implausible, or None; ``last`` = (value, time s)."""
        if not math.isfinite(value):
            return f'non-finite reading {value!r}'
        if not self.low <= value <= self.high:
            return f'{value:g} {unit} outside the plausible [{self.low:g}, {self.high:g}] {unit}'
        if last is not None and math.isfinite(self.max_rate):
            dt = max(measured_s - last[1], 0.0)
            reach = self.max_rate * dt + self.allowance
            if abs(value - last[0]) > reach:
                return (f'{value:g} {unit} jumped {value - last[0]:+g} {unit} from '
                        f'{last[0]:g} {unit} in {dt:.3g} s (at most {reach:.3g} {unit})')
        return None


@dataclass(frozen=True)
class GatedReading:
    """A reading the law may use: its value, when it was taken (s), and whether it is new."""

    value: float
    measured_s: float
    new: bool


@dataclass(frozen=True)
class GateResult:
    """
    What the gate passes on for one control instant.

    Attributes
    ----------
    readings : dict
        Measurement name -> :class:`GatedReading` for every measurement with an
        accepted reading that is not stale.
    stale : tuple of str
        Required measurements whose last reading is too old, or that sent none (or none
        acceptable) for longer than their limit since the start: a fault.
    missing : tuple of str
        Required measurements not heard from yet, still within their limit of the start.
    rejected : tuple of (str, str)
        (measurement, reason) of the readings rejected at this instant.
    clock_jump_s : float
        How far the control clock jumped since the last call, s (0: no jump; negative:
        backwards).

    """

    readings: Dict[str, GatedReading]
    stale: Tuple[str, ...]
    missing: Tuple[str, ...]
    rejected: Tuple[Tuple[str, str], ...]
    clock_jump_s: float = 0.0


_UNITS = {'sway_angle_rad': 'rad', 'trolley_velocity_mps': 'm/s', 'trolley_position_m': 'm',
          'cable_length_m': 'm', 'sway_rate_radps': 'rad/s'}


class _Track:
    """What the gate remembers of one measurement."""

    __slots__ = ('seen_stamp', 'accepted', 'period_s', 'rejected')

    def __init__(self):
        self.seen_stamp = math.nan        # stamp of the last reading looked at
        self.accepted = None              # (value, measured_s) of the last accepted one
        self.period_s = math.nan          # running estimate of the sensor's period, s
        self.rejected = 0


class SampleGate:
    """
    Check readings for plausibility and freshness (see the module docstring).

    Parameters
    ----------
    limits : dict
        Measurement name -> :class:`Plausibility`.
    latencies_s : dict
        Measurement name -> known latency, s, subtracted from its stamps.
    timeout_s : float
        The shortest silence that makes a reading stale, s (``measurement_timeout_s``).

    """

    def __init__(self, limits: Dict[str, Plausibility], latencies_s: Dict[str, float],
                 timeout_s: float):
        self._limits = dict(limits)
        self._latency = {name: latencies_s.get(name, 0.0) for name in MEASUREMENTS}
        self._timeout = timeout_s
        self._tracks = {name: _Track() for name in MEASUREMENTS}
        self._t_prev: Optional[float] = None
        self._t_start: Optional[float] = None

    def reconfigure(self, limits: Dict[str, Plausibility], latencies_s: Dict[str, float],
                    timeout_s: float) -> None:
        """Apply new limits, latencies and timeout; what was learned is kept."""
        self._limits = dict(limits)
        self._latency = {name: latencies_s.get(name, 0.0) for name in MEASUREMENTS}
        self._timeout = timeout_s

    def restart(self, t: float) -> None:
        """
        Forget the accepted readings and count the grace from ``t`` (s).

        After a clock jump the readings held so far are on another time base: they are
        not taken again (their stamps stay seen), only readings that arrive from now on.
        """
        for track in self._tracks.values():
            track.accepted = None
        self._t_prev = self._t_start = t

    # -- views -------------------------------------------------------------------------
    def rate_hz(self, name: str) -> float:
        """Return the measured rate of a measurement's readings, Hz (NaN: not known yet)."""
        period = self._tracks[name].period_s
        return 1.0 / period if period > 0.0 else math.nan

    def rejected_counts(self) -> Dict[str, int]:
        """Return the readings rejected so far, per measurement."""
        return {name: track.rejected for name, track in self._tracks.items()}

    def stale_limit_s(self, name: str) -> float:
        """Return the age, s, beyond which a reading of ``name`` is stale."""
        period = self._tracks[name].period_s
        spread = STALE_PERIODS * period if period > 0.0 else 0.0
        return self._latency[name] + max(self._timeout, spread)

    # -- the check ---------------------------------------------------------------------
    def check(self, sample: Sample, t: float) -> GateResult:
        """Gate one sample at control time ``t`` (s)."""
        jump = 0.0
        if self._t_prev is not None and not (0.0 <= t - self._t_prev <= CLOCK_JUMP_S):
            jump = t - self._t_prev
            self.restart(t)
        if self._t_start is None:
            self._t_start = t
        self._t_prev = t
        rejected: List[Tuple[str, str]] = []
        readings: Dict[str, GatedReading] = {}
        stale: List[str] = []
        missing: List[str] = []
        for name, reading in sample.items():
            track = self._tracks[name]
            new = False
            if reading is not None and reading.stamp_s != track.seen_stamp:
                problem = self._take(name, track, reading.value, reading.stamp_s, t)
                if problem is None:
                    new = True
                else:
                    track.rejected += 1
                    rejected.append((name, problem))
            limit = self.stale_limit_s(name)
            if track.accepted is not None and t - track.accepted[1] <= limit:
                readings[name] = GatedReading(track.accepted[0], track.accepted[1], new)
            elif name in REQUIRED_MEASUREMENTS:
                # Never heard from (or all rejected): missing during the first limit after
                # the start, stale after it; heard from but too old: stale.
                since = self._t_start if track.accepted is None else track.accepted[1]
                (stale if t - since > limit else missing).append(name)
        return GateResult(readings, tuple(stale), tuple(missing), tuple(rejected), jump)

    def _take(self, name: str, track: _Track, value: float, stamp_s: float,
              t: float) -> Optional[str]:
        """Check a new reading; on success remember it.  Return the problem or None."""
        if math.isfinite(track.seen_stamp) and stamp_s > track.seen_stamp:
            period = stamp_s - track.seen_stamp
            track.period_s = (period if math.isnan(track.period_s)
                              else track.period_s + 0.1 * (period - track.period_s))
        track.seen_stamp = stamp_s
        measured = stamp_s - self._latency[name]
        if not math.isfinite(stamp_s) or measured > t + FUTURE_TOLERANCE_S:
            return f'stamp {stamp_s!r} s is ahead of the control clock ({t:.3f} s)'
        limit = self._limits.get(name)
        try:
            value = float(value)
        except (TypeError, ValueError):
            return f'not a number: {value!r}'
        problem = (None if limit is None
                   else limit.problem(value, track.accepted, measured, _UNITS[name]))
        if problem is None:
            track.accepted = (value, measured)
        return problem


#: Noise allowances of the rate-of-change checks: a reading may differ from the last
#: accepted one by this much more than the physics allows (rad, m/s, m, m, rad/s).
_ALLOWANCE = {'sway_angle_rad': 0.05, 'trolley_velocity_mps': 0.1, 'trolley_position_m': 0.05,
              'cable_length_m': 0.05, 'sway_rate_radps': 0.2}
#: Margin on the speeds and accelerations a drive of the configured size can reach: a
#: drive up to this many times faster than configured is still plausible.
_DRIVE_MARGIN = 3.0


def gate_settings(config) -> Tuple[Dict[str, Plausibility], Dict[str, float], float]:
    """
    Return (limits, latencies s, timeout s) of the gate for a controller configuration.

    The limits follow from the crane's physics: the sway of a pendulum no shorter than
    ``cable_min_m`` within ``max_sway_angle_rad`` changes at most at ``3 omega_max
    theta_max``; the trolley moves no faster than 1.5 ``v_max_mps`` (+0.2 m/s) and
    accelerates no faster than :data:`_DRIVE_MARGIN` times the configured drive; the
    position stays on the rail widened by ``position_margin_m``; the cable changes no
    faster than ``max_hoist_speed_mps``.
    """
    theta = config.max_sway_angle_rad
    omega_max = math.sqrt(config.g_mps2 / config.cable_min_m)
    speed = 1.5 * config.v_max_mps + 0.2
    accel = _DRIVE_MARGIN * config.drive_accel_limit_mps2
    margin = config.position_margin_m
    sway_rate = 3.0 * omega_max * theta
    limits = {
        'sway_angle_rad': Plausibility(-theta, theta, sway_rate, _ALLOWANCE['sway_angle_rad']),
        'trolley_velocity_mps': Plausibility(-speed, speed, accel,
                                             _ALLOWANCE['trolley_velocity_mps']),
        'trolley_position_m': Plausibility(config.rail_min_m - margin,
                                           config.rail_max_m + margin, speed,
                                           _ALLOWANCE['trolley_position_m']),
        'cable_length_m': Plausibility(config.cable_min_m, config.cable_max_m,
                                       config.max_hoist_speed_mps,
                                       _ALLOWANCE['cable_length_m']),
        'sway_rate_radps': Plausibility(-sway_rate, sway_rate, omega_max * sway_rate
                                        + accel / config.cable_min_m,
                                        _ALLOWANCE['sway_rate_radps']),
    }
    latencies = {'sway_angle_rad': config.angle_latency_s,
                 'trolley_velocity_mps': config.velocity_latency_s,
                 'trolley_position_m': config.position_latency_s,
                 'cable_length_m': config.cable_latency_s,
                 'sway_rate_radps': config.angle_latency_s}
    return limits, latencies, config.measurement_timeout_s
