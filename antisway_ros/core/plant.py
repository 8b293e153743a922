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
The simulated gantry: nonlinear pendulum, drive, hoisting profile, gusts and sensors.

This is the plant both the closed-loop simulator and the simulated-gantry node run.
It integrates the full nonlinear equations of :func:`antisway_ros.core.model.sway_dynamics`
with fixed-step RK4, splitting every step at the drive's ramp kinks, the hoisting
profile's corners and the gusts' edges so the integrator never steps across a jump.
Deterministic for a given seed.
"""

from dataclasses import dataclass, field, replace
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .drive import DriveModel, ramp_pieces
from .errors import ParameterError
from .model import G_STANDARD, load_position, load_velocity, sway_dynamics
from .params import check_value, ParamSpec

__all__ = ['PLANT_PARAMETERS', 'SENSOR_PARAMETERS', 'HoistMove', 'Gust', 'Dropout',
           'SensorModel', 'PlantConfig', 'PlantState', 'Measurements', 'CableProfile',
           'GantryPlant']


PLANT_PARAMETERS = (
    ParamSpec('trolley_position_m', 0.0, 'Initial trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('trolley_velocity_mps', 0.0, 'Initial trolley velocity', 'm/s', -10.0, 10.0),
    ParamSpec('cable_length_m', 10.0, 'Initial cable length', 'm', 0.0, 1000.0, low_open=True),
    ParamSpec('sway_angle_rad', 0.0, 'Initial sway angle (+ = load toward +x)', 'rad',
              -1.5, 1.5),
    ParamSpec('sway_rate_radps', 0.0, 'Initial sway rate', 'rad/s', -10.0, 10.0),
    ParamSpec('g_mps2', 9.80665, 'Gravity', 'm/s^2', 0.0, 30.0, low_open=True),
    ParamSpec('load_mass_kg', 1000.0, 'Load mass (for gust forces)', 'kg', 0.0, 1.0e6,
              low_open=True),
    ParamSpec('integration_step_s', 0.002, 'RK4 step of the plant', 's', 0.0, 0.05,
              low_open=True),
)
SENSOR_PARAMETERS = (
    ParamSpec('rate_hz', 100.0, 'Sampling (and control) rate', 'Hz', 1.0, 10000.0),
    ParamSpec('angle_noise_rad', 0.0005, 'Angle sensor noise (std)', 'rad', 0.0, 1.0),
    ParamSpec('angle_bias_rad', 0.0, 'Angle sensor bias', 'rad', -1.0, 1.0),
    ParamSpec('velocity_noise_mps', 0.002, 'Velocity sensor noise (std)', 'm/s', 0.0, 10.0),
    ParamSpec('position_noise_m', 0.0005, 'Position sensor noise (std)', 'm', 0.0, 10.0),
    ParamSpec('cable_length_noise_m', 0.005, 'Cable-length sensor noise (std)', 'm', 0.0, 10.0),
    ParamSpec('cable_length_scale_error', 0.0, 'Relative error of the cable-length reading '
              '(0.2 = reads 20 % long)', '', -0.9, 10.0),
)


#: Tolerance, s, of the dropout edges against the plant's summed sample times.
_EDGE_S = 1e-9


def _validate(obj, specs, where: str) -> None:
    """Check every field of a frozen dataclass against its table, coercing the type."""
    for spec in specs:
        object.__setattr__(obj, spec.name, check_value(spec, getattr(obj, spec.name),
                                                       where=where))


@dataclass(frozen=True)
class Measurements:
    """
    One sample of the four sensors of the paper's Fig. 3.

    Attributes
    ----------
    sway_angle_rad : float
        Angle sensor, rad (sign convention of :mod:`antisway_ros.core.model`).
    trolley_velocity_mps : float
        Linear velocity sensor, m/s.
    trolley_position_m : float
        Trolley position, m.
    cable_length_m : float
        Suspension length sensor, m.

    """

    sway_angle_rad: float
    trolley_velocity_mps: float
    trolley_position_m: float
    cable_length_m: float


@dataclass(frozen=True)
class HoistMove:
    """Hoisting segment: from ``start_s`` (s) change L to ``to_m`` (m) at ``speed_mps`` (m/s)."""

    start_s: float
    to_m: float
    speed_mps: float


@dataclass(frozen=True)
class Gust:
    """Horizontal force ``force_n`` (N, +x) on the load from ``start_s`` for ``duration_s`` (s)."""

    start_s: float
    duration_s: float
    force_n: float


@dataclass(frozen=True)
class Dropout:
    """
    The angle sensor delivers nothing from ``start_s`` for ``duration_s`` (s).

    A sample at time t falls into the dropout when ``start_s <= t < start_s +
    duration_s`` (to 1 ns, so that sample times summed from the period do not move a
    sample across an edge); a zero duration drops nothing.
    """

    start_s: float
    duration_s: float

    def covers(self, t: float) -> bool:
        """Return True if the sample at ``t`` (s) falls into the dropout."""
        return self.start_s - _EDGE_S <= t < self.start_s + self.duration_s - _EDGE_S


@dataclass(frozen=True)
class SensorModel:
    """
    Sampling, noise and bias of the sensors.

    Noise terms are standard deviations of white Gaussian noise per sample.
    ``cable_length_scale_error`` is relative: 0.2 makes the sensor read 20 % long.
    """

    rate_hz: float = 100.0
    angle_noise_rad: float = 0.0005
    angle_bias_rad: float = 0.0
    velocity_noise_mps: float = 0.002
    position_noise_m: float = 0.0005
    cable_length_noise_m: float = 0.005
    cable_length_scale_error: float = 0.0

    def __post_init__(self):
        _validate(self, SENSOR_PARAMETERS, 'sensors.')


@dataclass(frozen=True)
class PlantConfig:
    """
    Everything the simulated gantry needs: initial state, drive, sensors, disturbances.

    ``dropouts`` are spans in which the angle sensor delivers nothing (``measure``
    returns NaN for the angle).  Units: m, s, rad, kg, N.
    """

    trolley_position_m: float = 0.0
    cable_length_m: float = 10.0
    sway_angle_rad: float = 0.0
    sway_rate_radps: float = 0.0
    trolley_velocity_mps: float = 0.0
    g_mps2: float = G_STANDARD
    load_mass_kg: float = 1000.0
    drive: DriveModel = field(default_factory=DriveModel)
    sensors: SensorModel = field(default_factory=SensorModel)
    hoist: Tuple[HoistMove, ...] = ()
    gusts: Tuple[Gust, ...] = ()
    dropouts: Tuple[Dropout, ...] = ()
    integration_step_s: float = 0.002

    def __post_init__(self):
        _validate(self, PLANT_PARAMETERS, '')
        for i, d in enumerate(self.dropouts):
            if not (math.isfinite(d.start_s) and math.isfinite(d.duration_s)
                    and d.duration_s >= 0):
                raise ParameterError(f'dropouts[{i}] needs finite start_s (s) and finite '
                                     f'duration_s >= 0 s, got {d!r}')
        if abs(self.trolley_velocity_mps) > self.drive.velocity_limit_mps:
            raise ParameterError(
                f'trolley_velocity_mps = {self.trolley_velocity_mps:g} m/s exceeds the drive '
                f'velocity limit {self.drive.velocity_limit_mps:g} m/s')


class CableProfile:
    """
    Prescribed cable length L(t): piecewise linear through the hoisting moves.

    Moves run one after the other; a move that would start while the previous one is
    still hoisting is an error.
    """

    def __init__(self, initial_m: float, moves: Sequence[HoistMove]):
        if not (math.isfinite(initial_m) and initial_m > 0):
            raise ParameterError(f'cable_length_m must be finite and > 0 m, got {initial_m!r}')
        # Knots (t, L): L is linear between them and constant after the last one.
        self.knots: List[Tuple[float, float]] = [(0.0, initial_m)]
        length, t_free = initial_m, 0.0
        for i, mv in enumerate(moves):
            where = f'hoist[{i}]'
            if not (math.isfinite(mv.to_m) and mv.to_m > 0):
                raise ParameterError(f'{where}.to_m must be finite and > 0 m, got {mv.to_m!r}')
            if not (math.isfinite(mv.speed_mps) and mv.speed_mps > 0):
                raise ParameterError(
                    f'{where}.speed_mps must be finite and > 0 m/s, got {mv.speed_mps!r}')
            if not (math.isfinite(mv.start_s) and mv.start_s >= t_free):
                raise ParameterError(
                    f'{where}.start_s must be >= {t_free:g} s (after the previous move), '
                    f'got {mv.start_s!r}')
            t_end = mv.start_s + abs(mv.to_m - length) / mv.speed_mps
            self.knots += [(mv.start_s, length), (t_end, mv.to_m)]
            length, t_free = mv.to_m, t_end

    def breakpoints(self) -> List[float]:
        """Return the times, s, where dL/dt jumps."""
        return [t for t, _ in self.knots[1:]]

    def at(self, t: float) -> Tuple[float, float]:
        """Return (L m, dL/dt m/s) at time t (right-continuous rate)."""
        k = self.knots
        if t < 0.0:
            return k[0][1], 0.0
        for (t0, l0), (t1, l1) in zip(k, k[1:]):
            if t0 <= t < t1:
                rate = (l1 - l0) / (t1 - t0)
                return l0 + rate * (t - t0), rate
        return k[-1][1], 0.0


@dataclass(frozen=True)
class PlantState:
    """True state of the gantry at time ``t`` (s); units m, m/s, rad, rad/s."""

    t: float
    trolley_position_m: float
    trolley_velocity_mps: float
    sway_angle_rad: float
    sway_rate_radps: float
    cable_length_m: float
    cable_rate_mps: float
    drive_reference_mps: float
    command_mps: float

    @property
    def load_position_m(self) -> float:
        """Horizontal load position, m."""
        return float(load_position(self.trolley_position_m, self.sway_angle_rad,
                                   self.cable_length_m))

    @property
    def load_velocity_mps(self) -> float:
        """Horizontal load velocity, m/s."""
        return float(load_velocity(self.trolley_velocity_mps, self.sway_angle_rad,
                                   self.sway_rate_radps, self.cable_length_m,
                                   self.cable_rate_mps))


class GantryPlant:
    """
    Nonlinear gantry: drive + variable-length pendulum + sensors, stepped by the caller.

    ``advance(command, dt)`` holds a velocity command for dt seconds;
    ``measure()`` draws one noisy sensor sample (angle NaN during a dropout).  A
    non-finite command is ignored (the previous one is held) and counted in
    ``rejected_commands``; commands beyond the drive's velocity limit are clamped.
    """

    def __init__(self, config: PlantConfig, seed: Optional[int] = 0):
        self.config = config
        self.cable = CableProfile(config.cable_length_m, config.hoist)
        for i, g in enumerate(config.gusts):
            if not (math.isfinite(g.start_s) and math.isfinite(g.force_n)
                    and math.isfinite(g.duration_s) and g.duration_s >= 0):
                raise ParameterError(f'gusts[{i}] needs finite start_s, force_n and '
                                     f'duration_s >= 0, got {g!r}')
        self._events = sorted(set(self.cable.breakpoints() + [
            t for g in config.gusts for t in (g.start_s, g.start_s + g.duration_s)]))
        self._rng = np.random.default_rng(seed)
        self._params = {'g': config.g_mps2}
        self.rejected_commands = 0
        v0 = config.trolley_velocity_mps
        self._t = 0.0
        self._y = np.array([config.trolley_position_m, v0, config.sway_angle_rad,
                            config.sway_rate_radps], dtype=float)
        self._ref = v0
        self._command = v0

    # -- state -------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Return the simulation time, s."""
        return self._t

    @property
    def state(self) -> PlantState:
        """Return the true state now."""
        length, rate = self.cable.at(self._t)
        x, v, th, om = self._y
        return PlantState(self._t, float(x), float(v), float(th), float(om), length, rate,
                          self._ref, self._command)

    def angle_available(self) -> bool:
        """Return False while a dropout of the angle sensor covers the current time."""
        return not any(d.covers(self._t) for d in self.config.dropouts)

    def measure(self) -> Measurements:
        """
        Draw one sensor sample of the current state (noise, bias, cable scale error).

        During a dropout (``PlantConfig.dropouts``) the angle reading is NaN: the sensor
        delivered nothing.  The noise of every sensor is drawn all the same, so a
        dropout leaves the other readings and every later sample unchanged.
        """
        s, sen = self.state, self.config.sensors
        n = self._rng.standard_normal(4)
        angle = s.sway_angle_rad + sen.angle_bias_rad + sen.angle_noise_rad * n[0]
        return Measurements(
            sway_angle_rad=angle if self.angle_available() else math.nan,
            trolley_velocity_mps=s.trolley_velocity_mps + sen.velocity_noise_mps * n[1],
            trolley_position_m=s.trolley_position_m + sen.position_noise_m * n[2],
            cable_length_m=(s.cable_length_m * (1.0 + sen.cable_length_scale_error)
                            + sen.cable_length_noise_m * n[3]))

    # -- dynamics ----------------------------------------------------------------------
    def _disturbance(self, t: float) -> float:
        """Horizontal disturbance acceleration of the load at t, m/s^2."""
        f = sum(g.force_n for g in self.config.gusts if g.start_s <= t < g.start_s + g.duration_s)
        return f / self.config.load_mass_kg

    def _rhs(self, t, y, ref0, ramp_rate, t0, length_rate_now, a_dist):
        ref = ref0 + ramp_rate * (t - t0)
        lag = self.config.drive.lag_s
        acc = ramp_rate if lag == 0.0 else (ref - y[1]) / lag
        length, _ = self.cable.at(t)
        ds = sway_dynamics(t, y[2:], (acc, length, length_rate_now, a_dist), self._params)
        return np.array([y[1], acc, ds[0], ds[1]])

    def _integrate_piece(self, duration: float, ramp_rate: float):
        """RK4 over a span in which the ramp rate, dL/dt and the gust are constant."""
        n = max(1, math.ceil(duration / self.config.integration_step_s - 1e-9))
        h = duration / n
        t0, ref0 = self._t, self._ref
        _, lrate = self.cable.at(t0 + 0.5 * duration)
        a_dist = self._disturbance(t0 + 0.5 * duration)
        y, t = self._y, t0
        args = (ref0, ramp_rate, t0, lrate, a_dist)
        if self.config.drive.lag_s == 0.0:
            y = y.copy()
        for _ in range(n):
            k1 = self._rhs(t, y, *args)
            k2 = self._rhs(t + 0.5 * h, y + 0.5 * h * k1, *args)
            k3 = self._rhs(t + 0.5 * h, y + 0.5 * h * k2, *args)
            k4 = self._rhs(t + h, y + h * k3, *args)
            y = y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
            t = t0 + (_ + 1) * h
        self._t = t0 + duration
        self._ref = ref0 + ramp_rate * duration
        if self.config.drive.lag_s == 0.0:
            y[1] = self._ref  # with no lag the speed is the ramp output, exactly
        self._y = y

    def advance(self, command_mps: float, dt: float) -> PlantState:
        """Hold ``command_mps`` (m/s) for ``dt`` (s) and return the new true state."""
        if not (math.isfinite(dt) and dt > 0):
            raise ParameterError(f'dt must be finite and > 0 s, got {dt!r}')
        try:
            c = float(command_mps)
        except (TypeError, ValueError):
            c = math.nan
        if math.isfinite(c):
            limit = self.config.drive.velocity_limit_mps
            self._command = min(max(c, -limit), limit)
        else:
            self.rejected_commands += 1
        drive = self.config.drive
        if math.isinf(drive.accel_limit_mps2):
            if drive.lag_s == 0.0 and self._command != self._y[1]:
                # An ideal drive jumps its speed: the trolley's acceleration is an impulse,
                # which changes the sway rate by -dV cos(theta) / L (the load stays put).
                length, _ = self.cable.at(self._t)
                jump = self._command - self._y[1]
                self._y = self._y.copy()
                self._y[3] -= jump * math.cos(self._y[2]) / length
                self._y[1] = self._command
            self._ref = self._command
        t_end = self._t + dt
        while self._t < t_end - 1e-12:
            nxt = [e for e in self._events if self._t + 1e-12 < e < t_end]
            span = (min(nxt) if nxt else t_end) - self._t
            for piece, rate in ramp_pieces(drive.accel_limit_mps2, self._ref, self._command,
                                           span):
                self._integrate_piece(piece, rate)
            if not math.isinf(drive.accel_limit_mps2) and abs(self._ref - self._command) < 1e-9:
                self._ref = self._command
        self._t = t_end
        return self.state

    def with_config(self, **changes) -> PlantConfig:
        """Return a copy of the configuration with fields replaced (for sweeps)."""
        return replace(self.config, **changes)
