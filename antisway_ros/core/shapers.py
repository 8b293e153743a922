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
Industrial alternatives to the time-optimal law, for the benchmark: open-loop shapers.

Each generates a trolley velocity reference for a move to a target position, with the
same ``set_target(position_m, t)`` / ``step(measurements, t) -> ControlOutput``
interface as :class:`antisway_ros.core.law.AntiSwayController`:

* :class:`VelocityStep` — no anti-sway: +-Vmax for ``D / Vmax`` seconds, then 0.
* :class:`ZVShaper` — that step convolved with the zero-vibration impulses
  ``[1/2, 1/2]`` at ``[0, pi / w]``, ``w = sqrt(g / L)`` (undamped pendulum):
  ``D / Vmax + pi tau0`` long, no residual sway on the linear pendulum of length L.
* :class:`ZVDShaper` — ``[1/4, 1/2, 1/4]`` at ``[0, pi / w, 2 pi / w]``: ``2 pi tau0``
  longer than the step, less sensitive to a wrong cable length.

The moves are open loop: the start position and the cable length are read from the
first usable sample after ``set_target`` (the latest reading of each in a
:class:`~antisway_ros.core.sample.Sample`, or a
:class:`~antisway_ros.core.plant.Measurements`), and the shaper is tuned to that length for
the whole move (a wrong cable reading mistunes it; that is the point of the
robustness benchmark).  A target that arrives during a move redirects the *unshaped*
reference from where that reference has got to, and the shaper goes on filtering it
with the same tuning, so the move still ends at the new target without residual
sway on the tuned pendulum.

With ``drive_compensation`` (as for the law) the unshaped steps are ramped at the
drive's ``drive_accel_limit_mps2``: the shaped command then never asks for more than
the limit (two ramps overlap only for very short cables), so the drive's ramp
generator never limits it and the drive acts as a linear filter, which a shaper
passes through undisturbed.  A rate limiter fed with raw steps is not linear: it
delays a larger step more, which detunes the shaper (ZVD, whose steps differ in
size, by far the most: measured 36 mm of residual sway at L = 8 m, Vmax = 1 m/s,
3 m/s^2).  The ramp adds ``Vmax / a`` to each move.  Without compensation the
reference is the textbook one above.

The command is the mean of the shaped reference over the coming sample period
(the interval between the last two steps), so that a drive holding it for one
period covers exactly the shaped distance although the shaper's edges fall between
samples.  A shaper therefore needs one step before its first move can begin.
Units: m, s, m/s.
"""

from dataclasses import dataclass, field
import math
from typing import List, Optional, Tuple

from .config import ControllerConfig
from .errors import ParameterError
from .law import ControlOutput, Mode
from .plant import Measurements
from .sample import Sample

__all__ = ['ShapedMove', 'VelocityStep', 'ZVShaper', 'ZVDShaper']


def _ramp(s: float, ramp_s: float) -> float:
    """Return a unit step seen through a ramp of ``ramp_s`` seconds, s seconds after it."""
    if ramp_s == 0.0:
        return 1.0 if s >= 0.0 else 0.0
    return min(max(s / ramp_s, 0.0), 1.0)


def _ramp_integral(s: float, ramp_s: float) -> float:
    """Integral of :func:`_ramp` from the step to s seconds after it, s."""
    if s <= 0.0:
        return 0.0
    if s < ramp_s:
        return 0.5 * s * s / ramp_s
    return s - 0.5 * ramp_s


@dataclass
class ShapedMove:
    """
    One open-loop move: the unshaped reference and the shaper it is filtered with.

    The unshaped reference is a sum of velocity steps, each seen through a linear ramp
    of ``ramp_s`` (a moving average, so still a linear filter): ``velocity`` from
    ``t_on`` until ``t_off``, reaching full speed ``ramp_s`` after each edge.  The
    distance of a segment is ``velocity (t_off - t_on)`` whatever ``ramp_s``.

    Attributes
    ----------
    start_m : float
        Trolley position at the start of the move, m.
    target_m : float
        Where the move ends, m.
    v_max_mps : float
        Speed of the unshaped reference, m/s.
    impulses : tuple of (amplitude, delay s)
        The shaper, amplitudes summing to 1.
    ramp_s : float
        Time the unshaped reference takes from rest to ``v_max_mps``, s (0: a step).
    segments : list of (t_on s, t_off s, velocity m/s)
        The unshaped steps.

    """

    start_m: float
    target_m: float
    v_max_mps: float
    impulses: Tuple[Tuple[float, float], ...]
    ramp_s: float = 0.0
    segments: List[Tuple[float, float, float]] = field(default_factory=list)

    def velocity(self, t: float) -> float:
        """Return the shaped velocity reference at time t, m/s."""
        r = self.ramp_s
        return sum(a * v * (_ramp(t - d - t_on, r) - _ramp(t - d - t_off, r))
                   for a, d in self.impulses for t_on, t_off, v in self.segments)

    def position(self, t: float) -> float:
        """Return the trolley position the shaped reference has reached at time t, m."""
        r = self.ramp_s
        return self.start_m + sum(
            a * v * (_ramp_integral(t - d - t_on, r) - _ramp_integral(t - d - t_off, r))
            for a, d in self.impulses for t_on, t_off, v in self.segments)

    def mean_velocity(self, t0: float, t1: float) -> float:
        """Return the mean of the shaped reference over [t0, t1), m/s (t1 > t0)."""
        edges = (e + d + ramp for _, d in self.impulses for t_on, t_off, _ in self.segments
                 for e in (t_on, t_off) for ramp in (0.0, self.ramp_s))
        if not any(t0 < e < t1 for e in edges):
            # Affine in between: the midpoint value is the mean, without the rounding
            # of a difference of positions.
            return self.velocity(0.5 * (t0 + t1))
        return (self.position(t1) - self.position(t0)) / (t1 - t0)

    def step_position(self, t: float) -> float:
        """Return where the unshaped steps have got to at time t (ramps aside), m."""
        return self.start_m + sum(v * min(max(t - t_on, 0.0), t_off - t_on)
                                  for t_on, t_off, v in self.segments)

    def redirect(self, target_m: float, t: float) -> None:
        """Send the unshaped steps from where they are at time t (s) to ``target_m``."""
        here = self.step_position(t)
        self.segments = [(t_on, min(t_off, t), v) for t_on, t_off, v in self.segments
                         if t_on < t]
        distance = target_m - here
        if distance != 0.0:
            self.segments.append((t, t + abs(distance) / self.v_max_mps,
                                  math.copysign(self.v_max_mps, distance)))
        self.target_m = target_m

    @property
    def acceleration_end_s(self) -> float:
        """Time the shaped reference reaches full speed on its last segment, s."""
        if not self.segments:
            return -math.inf
        return self.segments[-1][0] + self.impulses[-1][1] + self.ramp_s

    @property
    def braking_start_s(self) -> float:
        """Time the shaped reference starts to slow down for the end point, s."""
        return self.segments[-1][1] if self.segments else -math.inf

    @property
    def end_s(self) -> float:
        """Time the shaped reference is back at rest at the target, s."""
        if not self.segments:
            return -math.inf
        return self.segments[-1][1] + self.impulses[-1][1] + self.ramp_s


class _OpenLoopShaper:
    """
    Common machinery: targets, the first usable sample, modes and the sampled command.

    Subclasses set ``IMPULSES``: (amplitude, delay in half natural periods pi tau0).
    """

    IMPULSES: Tuple[Tuple[float, int], ...] = ()

    def __init__(self, config: ControllerConfig = ControllerConfig()):
        if not isinstance(config, ControllerConfig):
            raise ParameterError(f'config must be a ControllerConfig, got {type(config)}')
        self.config = config
        self.move: Optional[ShapedMove] = None
        self._pending: Optional[float] = None        # target m, taken up at the next step
        self._waiting_since: Optional[float] = None  # first step without a usable sample
        self._t_prev: Optional[float] = None
        self._period = 0.0
        self._fault = False

    def set_target(self, position_m: float, t: float = math.nan) -> None:
        """
        Accept a new target position (m), taken up at the next step.

        Raises ParameterError if it is non-finite or outside [rail_min_m, rail_max_m].
        """
        self._pending = self.config.checked_target(position_m)

    def _usable(self, m: Measurements) -> bool:
        try:
            if not (math.isfinite(float(m.trolley_position_m))
                    and math.isfinite(float(m.cable_length_m))):
                return False
        except (TypeError, ValueError):
            return False
        return self.config.cable_min_m <= m.cable_length_m <= self.config.cable_max_m

    def _plan(self, target_m: float, m: Measurements, t: float) -> ShapedMove:
        """Plan a move from the measured position, tuned to the measured cable length."""
        half_period = math.pi * math.sqrt(m.cable_length_m / self.config.g_mps2)
        impulses = tuple((a, k * half_period) for a, k in self.IMPULSES)
        cfg = self.config
        ramp_s = cfg.v_max_mps / cfg.drive_accel_limit_mps2 if cfg.drive_compensation else 0.0
        move = ShapedMove(m.trolley_position_m, target_m, cfg.v_max_mps, impulses, ramp_s)
        move.redirect(target_m, t)
        return move

    def _take_pending(self, m: Measurements, t: float) -> None:
        if self.move is not None and t < self.move.end_s:
            self.move.redirect(self._pending, t)
        elif self._usable(m):
            self.move = self._plan(self._pending, m, t)
        else:
            # No usable sample to start from: wait, and give up after measurement_timeout_s.
            if self._waiting_since is None:
                self._waiting_since = t
            if t - self._waiting_since > self.config.measurement_timeout_s:
                self._fault, self._pending, self.move = True, None, None
            return
        self._pending = self._waiting_since = None
        self._fault = False

    def step(self, measurements, t: float) -> ControlOutput:
        """
        Advance to time t (s) and return the velocity command (m/s) and mode.

        ``measurements`` is a :class:`~antisway_ros.core.sample.Sample` (its latest
        readings are used, whatever their age: the move is open loop) or a
        :class:`~antisway_ros.core.plant.Measurements`.
        """
        if isinstance(measurements, Sample):
            measurements = Measurements(*(math.nan if r is None else r.value
                                          for r in (measurements.sway_angle_rad,
                                                    measurements.trolley_velocity_mps,
                                                    measurements.trolley_position_m,
                                                    measurements.cable_length_m)))
        if self._t_prev is not None and t > self._t_prev:
            self._period = t - self._t_prev
        self._t_prev = t
        if self._pending is not None and self._period > 0.0:
            # The first command of a move must cover its first sample period; until
            # two steps have shown how long that is, the move waits.
            self._take_pending(measurements, t)
        if self._fault:
            return ControlOutput(0.0, Mode.FAULT, velocity_level_mps=self.config.v_max_mps)
        move = self.move
        if move is None:
            target = math.nan if self._pending is None else self._pending
            return ControlOutput(0.0, Mode.IDLE, target_position_m=target,
                                 velocity_level_mps=self.config.v_max_mps)
        if t >= move.end_s:
            mode, command = Mode.SETTLED, 0.0
        else:
            if t >= move.braking_start_s:
                mode = Mode.BRAKING
            elif t >= move.acceleration_end_s:
                mode = Mode.CRUISE
            else:
                mode = Mode.START
            command = move.mean_velocity(t, t + self._period)
        return ControlOutput(command, mode, target_position_m=move.target_m,
                             braking_point_m=move.position(move.braking_start_s),
                             velocity_level_mps=move.v_max_mps)


class VelocityStep(_OpenLoopShaper):
    """No anti-sway: the plain velocity step, +-Vmax for D / Vmax seconds."""

    IMPULSES = ((1.0, 0),)


class ZVShaper(_OpenLoopShaper):
    """Zero-vibration shaper: impulses 1/2, 1/2 at 0 and pi tau0 (half a period)."""

    IMPULSES = ((0.5, 0), (0.5, 1))


class ZVDShaper(_OpenLoopShaper):
    """Zero-vibration-derivative shaper: 1/4, 1/2, 1/4 at 0, pi tau0 and 2 pi tau0."""

    IMPULSES = ((0.25, 0), (0.5, 1), (0.25, 2))
