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
The simulated gantry: nonlinear pendulum (or hook + load), drive, hoisting, gusts, sensors.

This is the plant both the closed-loop simulator and the simulated-gantry node run.

* **Drive**: :class:`antisway_ros.core.drive.Drive` (ramp generator with acceleration and
  jerk limits, then the speed loop's lag), the same model the law predicts with.  Its
  state (r, r', V) and the trolley position advance by its closed forms; within each of
  its constant-jerk pieces the trolley acceleration is known in closed form too, so
  the integrator only integrates the pendulum.
* **Pendulum**: the full nonlinear equations, fixed-step RK4, every step split at the
  drive's knots, the hoisting profile's corners and the gusts' edges so the integrator
  never steps across a jump.  Without rigging: the load on the cable
  (:func:`antisway_ros.core.model.sway_dynamics`).  With :class:`Rigging`: hook on the
  cable and load below it (:func:`rigging_dynamics`, THEORY section 7).
* **Sensors**: :mod:`antisway_ros.core.sensors`.  :meth:`GantryPlant.measure` reads the
  four sensors of the paper at once, now (the first version's interface);
  :meth:`GantryPlant.run_to` holds a command and returns the timed readings every
  sensor takes on its own clock.

Deterministic for a given seed.
"""

from dataclasses import dataclass, field, replace
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .drive import DriveModel
from .errors import ParameterError
from .model import G_STANDARD, load_position, load_velocity, sway_dynamics
from .params import check_value, ParamSpec
from .sample import Reading, REQUIRED_MEASUREMENTS
from .sensors import (Dropout, EDGE_S, Glitch, Sensor, SENSOR_PARAMETERS, SensorChannel,
                      SensorModel, SensorReading)

__all__ = ['PLANT_PARAMETERS', 'SENSOR_PARAMETERS', 'RIGGING_PARAMETERS', 'HoistMove', 'Gust',
           'Dropout', 'Glitch', 'Rigging', 'SensorModel', 'SensorChannel', 'PlantConfig',
           'PlantState', 'Measurements', 'CableProfile', 'GantryPlant', 'rigging_dynamics']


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
RIGGING_PARAMETERS = (
    ParamSpec('length_m', 1.5, 'Rigging length L2, hook to the load centre of mass', 'm',
              0.0, 100.0, low_open=True),
    ParamSpec('mass_ratio', 5.0, 'Load mass over hook mass m2 / m1', '', 0.0, 1.0e4,
              low_open=True),
    ParamSpec('angle_rad', 0.0, 'Initial rigging angle theta2 (+ = load toward +x; '
              'default: the sway angle, in line with the cable)', 'rad', -1.5, 1.5),
    ParamSpec('rate_radps', 0.0, 'Initial rigging rate (default: the sway rate)', 'rad/s',
              -10.0, 10.0),
)

#: Spans shorter than this, s, are not integrated: they are rounding, not time.
_TINY_S = 1e-12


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
class Rigging:
    """
    Hook + load: the cable (length L1) ends at the hook, the load hangs ``length_m`` below.

    Attributes
    ----------
    length_m : float
        L2, hook to the load's centre of mass, m (> 0).
    mass_ratio : float
        m2 / m1, load over hook (> 0); the load's mass is the plant's ``load_mass_kg``.
    angle_rad, rate_radps : float or None
        Initial rigging angle theta2 (rad, + = load toward +x of the hook) and its rate
        (rad/s); None = those of the cable (the load in line with it).

    """

    length_m: float = 1.5
    mass_ratio: float = 5.0
    angle_rad: Optional[float] = None
    rate_radps: Optional[float] = None

    def __post_init__(self):
        for spec in RIGGING_PARAMETERS:
            value = getattr(self, spec.name)
            if value is not None or spec.name in ('length_m', 'mass_ratio'):
                object.__setattr__(self, spec.name, check_value(spec, value, where='rigging.'))


@dataclass(frozen=True)
class PlantConfig:
    """
    Everything the simulated gantry needs: initial state, drive, sensors, disturbances.

    ``rigging`` None is the load on the cable (a single pendulum); a :class:`Rigging`
    makes it hook + load.  ``dropouts`` are spans in which one sensor delivers nothing
    (``measure`` returns NaN for it); ``glitches`` replace single readings.  Units: m, s,
    rad, kg, N.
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
    rigging: Optional[Rigging] = None
    glitches: Tuple[Glitch, ...] = ()

    def __post_init__(self):
        _validate(self, PLANT_PARAMETERS, '')
        for what, items in (('dropouts', self.dropouts), ('glitches', self.glitches)):
            for i, item in enumerate(items):
                item.check(f'{what}[{i}]')
                if not self.sensors.has(item.measurement):
                    raise ParameterError(
                        f'{what}[{i}].measurement = {item.measurement!r}: the crane has no '
                        f'such sensor (give it a sensors.{item.measurement} section)')
        if self.rigging is not None and not isinstance(self.rigging, Rigging):
            raise ParameterError(f'rigging must be a Rigging or None, got {self.rigging!r}')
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

    def rate_jumps(self) -> List[Tuple[float, float]]:
        """Return (time s, jump of dL/dt m/s) at every corner where the rate changes."""
        out = []
        for t in sorted(set(self.breakpoints())):
            jump = self.at(t)[1] - self.at(t - _TINY_S)[1] if t > 0.0 else self.at(t)[1]
            if jump != 0.0:
                out.append((t, jump))
        return out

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
    """
    True state of the gantry at time ``t`` (s); units m, m/s, rad, rad/s.

    ``sway_angle_rad`` is the cable's angle at the trolley (theta1 with rigging).  With
    rigging, ``rigging_angle_rad`` / ``rigging_rate_radps`` are theta2 and its rate and
    ``rigging_length_m`` is L2; without, they are NaN, NaN and 0.
    """

    t: float
    trolley_position_m: float
    trolley_velocity_mps: float
    sway_angle_rad: float
    sway_rate_radps: float
    cable_length_m: float
    cable_rate_mps: float
    drive_reference_mps: float
    command_mps: float
    rigging_angle_rad: float = math.nan
    rigging_rate_radps: float = math.nan
    rigging_length_m: float = 0.0

    @property
    def load_position_m(self) -> float:
        """Horizontal load position, m."""
        x = float(load_position(self.trolley_position_m, self.sway_angle_rad,
                                self.cable_length_m))
        if self.rigging_length_m == 0.0:
            return x
        return x + self.rigging_length_m * math.sin(self.rigging_angle_rad)

    @property
    def load_velocity_mps(self) -> float:
        """Horizontal load velocity, m/s."""
        v = float(load_velocity(self.trolley_velocity_mps, self.sway_angle_rad,
                                self.sway_rate_radps, self.cable_length_m,
                                self.cable_rate_mps))
        if self.rigging_length_m == 0.0:
            return v
        return v + self.rigging_length_m * self.rigging_rate_radps * math.cos(
            self.rigging_angle_rad)


def rigging_dynamics(t, state, inputs, params):
    """
    Right-hand side of hook + load (a double pendulum) on a moving trolley, hoisting.

    Lagrangian of two point masses: the hook m1 at the end of the cable (length L1(t),
    angle theta1), the load m2 at L2 below it (angle theta2), both angles positive
    toward +x; the trolley's motion and L1(t) are prescribed, the gust acts on the
    load.  With ``d = theta1 - theta2``, ``mu = m2 / m1``::

        (1+mu) L1 theta1'' + mu L2 cos(d) theta2''
            = -(1+mu) (x'' cos theta1 + 2 L1' theta1' + g sin theta1)
              - mu L2 theta2'^2 sin(d) + mu a_d cos theta1
        L1 cos(d) theta1'' + L2 theta2''
            = -x'' cos theta2 - L1'' sin(d) - 2 L1' theta1' cos(d) + L1 theta1'^2 sin(d)
              - g sin theta2 + a_d cos theta2

    (the first: hook and load together, about the trolley; the second: the load about
    the hook).  L1'' is 0 between the hoisting profile's corners; at a corner the plant
    applies its impulse.  Linearised at constant L1 these are THEORY section 7's.

    Parameters
    ----------
    t : float
        Time, s (kept for the f(t, x, u, p) form).
    state : array_like, shape (4,)
        ``(theta1 rad, theta1' rad/s, theta2 rad, theta2' rad/s)``.
    inputs : array_like, shape (4,)
        ``(trolley acceleration m/s^2, L1 m, L1' m/s, a_d = gust force / load mass
        m/s^2)``.
    params : mapping
        ``{'g': m/s^2, 'rigging_length_m': L2 m, 'mass_ratio': m2 / m1}``.

    Returns
    -------
    ndarray, shape (4,)
        ``(theta1', theta1'', theta2', theta2'')``.

    """
    th1, om1, th2, om2 = state[0], state[1], state[2], state[3]
    acc, l1, l1_rate, a_dist = inputs[0], inputs[1], inputs[2], inputs[3]
    g, l2, mu = params['g'], params['rigging_length_m'], params['mass_ratio']
    s1, c1, s2, c2 = math.sin(th1), math.cos(th1), math.sin(th2), math.cos(th2)
    sd, cd = math.sin(th1 - th2), math.cos(th1 - th2)
    b1 = (-(1.0 + mu) * (acc * c1 + 2.0 * l1_rate * om1 + g * s1)
          - mu * l2 * om2 * om2 * sd + mu * a_dist * c1)
    b2 = (-acc * c2 - 2.0 * l1_rate * om1 * cd + l1 * om1 * om1 * sd - g * s2
          + a_dist * c2)
    a11, a12, a21 = (1.0 + mu) * l1, mu * l2 * cd, l1 * cd
    det = a11 * l2 - a12 * a21      # = L1 L2 (1 + mu sin^2 d) > 0
    return np.array([om1, (b1 * l2 - a12 * b2) / det, om2, (a11 * b2 - a21 * b1) / det])


class GantryPlant:
    """
    Nonlinear gantry: drive + pendulum (or hook + load) + sensors, stepped by the caller.

    ``advance(command, dt)`` holds a velocity command for dt seconds; ``measure()``
    draws one noisy sample of the four sensors now (NaN for a sensor in a dropout).
    ``run_to(command, t)`` holds a command until time t and returns the readings the
    sensors take meanwhile, each on its own clock.  A non-finite command is ignored (the
    previous one is held) and counted in ``rejected_commands``; commands beyond the
    drive's velocity limit are clamped.

    ``measure`` and ``run_to`` draw their noise from two generators seeded alike, so
    either gives the same noise whether the other is used or not; in-step sensors give
    the same values through both.  Readings are taken only by ``run_to``: the sensor
    instants ``advance`` steps over are not read.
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
        self._drive = config.drive.dynamics()
        rigging = config.rigging
        self._params = {'g': config.g_mps2}
        if rigging is None:
            self._rhs = sway_dynamics
            self._pendulum = np.array([config.sway_angle_rad, config.sway_rate_radps],
                                      dtype=float)
            # A jump of dL/dt is radial: it kicks a single pendulum not at all.
            self._corners: List[Tuple[float, float]] = []
        else:
            self._rhs = rigging_dynamics
            self._params.update(rigging_length_m=rigging.length_m,
                                mass_ratio=rigging.mass_ratio)
            th2 = config.sway_angle_rad if rigging.angle_rad is None else rigging.angle_rad
            om2 = config.sway_rate_radps if rigging.rate_radps is None else rigging.rate_radps
            self._pendulum = np.array([config.sway_angle_rad, config.sway_rate_radps, th2, om2],
                                      dtype=float)
            self._corners = self.cable.rate_jumps()
        self._next_corner = 0
        self.rejected_commands = 0
        v0 = config.trolley_velocity_mps
        self._t = 0.0
        self._x = config.trolley_position_m
        self._drive_state = (v0, 0.0, v0)   # (ramp output r, its rate r', velocity V)
        self._command = v0
        # The sensors: measure()'s noise, run_to()'s clocks and noise, and the glitches
        # each of the two has still to deliver.
        self._rng = np.random.default_rng(seed)
        self._sensor_rng = np.random.default_rng(seed)
        self._sensors: Tuple[Sensor, ...] = config.sensors.sensors()
        self._next_reading = [0] * len(self._sensors)
        self._glitches_measure = list(config.glitches)
        self._glitches_timed = list(config.glitches)

    # -- state -------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Return the simulation time, s."""
        return self._t

    @property
    def state(self) -> PlantState:
        """Return the true state now."""
        length, rate = self.cable.at(self._t)
        q = self._pendulum
        ref, _, vel = self._drive_state
        extra = ()
        if self.config.rigging is not None:
            extra = (float(q[2]), float(q[3]), self.config.rigging.length_m)
        return PlantState(self._t, float(self._x), float(vel), float(q[0]), float(q[1]),
                          length, rate, ref, self._command, *extra)

    def _true_values(self) -> Dict[str, float]:
        """Return what each sensor measures, now (the cable's angle and length: theta1, L1)."""
        s = self.state
        return {'sway_angle_rad': s.sway_angle_rad,
                'trolley_velocity_mps': s.trolley_velocity_mps,
                'trolley_position_m': s.trolley_position_m,
                'cable_length_m': s.cable_length_m, 'sway_rate_radps': s.sway_rate_radps}

    # -- sensors -----------------------------------------------------------------------
    def available(self, measurement: str, t: Optional[float] = None) -> bool:
        """Return False while a dropout of ``measurement`` covers ``t`` (default: now)."""
        t = self._t if t is None else t
        return not any(d.measurement == measurement and d.covers(t)
                       for d in self.config.dropouts)

    def angle_available(self) -> bool:
        """Return False while a dropout of the angle sensor covers the current time."""
        return self.available('sway_angle_rad')

    @staticmethod
    def _glitch(pending: List[Glitch], measurement: str, t: float, value: float) -> float:
        """Return the value a due glitch puts in place of ``value`` (and spend it)."""
        for i, glitch in enumerate(pending):
            if glitch.measurement == measurement and glitch.time_s - EDGE_S <= t:
                del pending[i]
                return float(glitch.value)
        return value

    def measure(self) -> Measurements:
        """
        Draw one sample of the four sensors now (noise, bias, scale error; no timing).

        A sensor in a dropout (``PlantConfig.dropouts``) reads NaN: it delivered
        nothing.  The noise of every sensor is drawn all the same, so a dropout leaves
        the other readings and every later sample unchanged.  A glitch replaces the
        first reading of its measurement sampled at or after its time.
        """
        true = self._true_values()
        n = self._rng.standard_normal(4)
        values = []
        for i, name in enumerate(REQUIRED_MEASUREMENTS):
            sensor = self._sensors[i]
            value = sensor.read(true[name], n[i])
            if not self.available(name):
                value = math.nan
            else:
                value = self._glitch(self._glitches_measure, name, self._t, value)
            values.append(value)
        return Measurements(*values)

    def next_reading_s(self) -> float:
        """Return the instant, s, of the next reading a sensor will take (now or later)."""
        return min(s.instant(max(k, s.first_index_from(self._t)))
                   for s, k in zip(self._sensors, self._next_reading))

    def _take_readings(self, until_s: float) -> List[SensorReading]:
        """Take the readings due at or before ``until_s`` (s), with the state now."""
        true = None
        out = []
        for i, sensor in enumerate(self._sensors):
            k = self._next_reading[i]
            taken = sensor.instant(k)
            if taken > until_s + EDGE_S:
                continue
            true = true or self._true_values()
            name = sensor.measurement
            value = sensor.read(true[name], self._sensor_rng.standard_normal())
            self._next_reading[i] = k + 1
            if not self.available(name, taken):
                continue
            value = self._glitch(self._glitches_timed, name, taken, value)
            delivered = taken + sensor.latency_s
            out.append(SensorReading(name, Reading(value, taken if sensor.stamped else delivered),
                                     taken, delivered))
        return out

    def run_to(self, command_mps: float, t_s: float) -> List[SensorReading]:
        """
        Hold ``command_mps`` (m/s) until time ``t_s`` (s); return the readings taken.

        Every sensor takes its readings at its own instants in [now, t_s] (each with the
        true state at that instant); a reading reaches the caller here, with
        ``delivered_s`` saying when the sensor delivers it.  ``t_s`` may equal the
        present time: then only the readings due now are taken.
        """
        try:
            t_end = float(t_s)
        except (TypeError, ValueError):
            t_end = math.nan
        if not (math.isfinite(t_end) and t_end >= self._t - EDGE_S):
            raise ParameterError(f't_s must be finite and not before the plant time '
                                 f'{self._t:g} s, got {t_s!r}')
        self._set_command(command_mps)
        for i, sensor in enumerate(self._sensors):
            # Instants advance() has stepped over are not read.
            self._next_reading[i] = max(self._next_reading[i],
                                        sensor.first_index_from(self._t))
        out = []
        while True:
            due = min(s.instant(k) for s, k in zip(self._sensors, self._next_reading))
            if due > t_end + EDGE_S:
                break
            target = min(due, t_end)
            if target > self._t:
                self._hold(target)
            out += self._take_readings(due)
        if t_end > self._t:
            self._hold(t_end)
        return out

    # -- dynamics ----------------------------------------------------------------------
    def _disturbance(self, t: float) -> float:
        """Horizontal disturbance acceleration of the load at t, m/s^2."""
        f = sum(g.force_n for g in self.config.gusts if g.start_s <= t < g.start_s + g.duration_s)
        return f / self.config.load_mass_kg

    def _kick(self, velocity_jump: float, cable_rate_jump: float) -> None:
        """
        Apply an impulsive change of the trolley speed and/or of dL/dt (m/s).

        Integrating the equations of motion over the impulse: the generalised mass
        matrix times the jump of the angular rates equals minus the coefficients of x''
        and L'' times their jumps.  Without rigging: theta' jumps by -dV cos(theta) / L
        (the load stays put) and a jump of dL/dt does nothing.
        """
        q = self._pendulum.copy()
        length, _ = self.cable.at(self._t)
        if self.config.rigging is None:
            q[1] -= velocity_jump * math.cos(q[0]) / length
        else:
            l2, mu = self._params['rigging_length_m'], self._params['mass_ratio']
            d = q[0] - q[2]
            a11, a12 = (1.0 + mu) * length, mu * l2 * math.cos(d)
            a21, a22 = length * math.cos(d), l2
            b1 = -velocity_jump * (1.0 + mu) * math.cos(q[0])
            b2 = -velocity_jump * math.cos(q[2]) - cable_rate_jump * math.sin(d)
            det = a11 * a22 - a12 * a21
            q[1] += (b1 * a22 - a12 * b2) / det
            q[3] += (a11 * b2 - a21 * b1) / det
        self._pendulum = q

    def _pass_corners(self) -> None:
        """Apply the kicks of the hoisting corners the plant has reached."""
        while (self._next_corner < len(self._corners)
               and self._corners[self._next_corner][0] <= self._t + _TINY_S):
            self._kick(0.0, self._corners[self._next_corner][1])
            self._next_corner += 1

    def _integrate(self, t0: float, span: float, drive_state, jerk: float) -> None:
        """
        RK4 of the pendulum over [t0, t0 + span]: one drive piece, dL/dt and gust constant.

        The trolley acceleration in closed form: ``r' + jerk u`` without lag; with the
        lag T it obeys ``T a' = r' - a`` (the derivative of the speed loop), so
        ``a(u) = r'(u) - T jerk + (a(0) - r'(0) + T jerk) e^{-u/T}``.
        """
        ref, rate, vel = drive_state
        lag = self.config.drive.lag_s
        if lag == 0.0:
            base, decay = rate, 0.0
        else:
            base = rate - lag * jerk
            decay = (ref - vel) / lag - base

        def acceleration(u):
            if lag == 0.0:
                return base + jerk * u
            return base + jerk * u + decay * math.exp(-u / lag)

        n = max(1, math.ceil(span / self.config.integration_step_s - 1e-9))
        h = span / n
        length0, _ = self.cable.at(t0)
        _, lrate = self.cable.at(t0 + 0.5 * span)
        a_dist = self._disturbance(t0 + 0.5 * span)
        rhs, params = self._rhs, self._params

        def f(u, y):
            return rhs(t0 + u, y, (acceleration(u), length0 + lrate * u, lrate, a_dist), params)

        y = self._pendulum
        for i in range(n):
            u = i * h
            k1 = f(u, y)
            k2 = f(u + 0.5 * h, y + 0.5 * h * k1)
            k3 = f(u + 0.5 * h, y + 0.5 * h * k2)
            k4 = f(u + h, y + h * k3)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self._pendulum = y

    def _hold(self, t_end: float) -> None:
        """Hold the present command from now until ``t_end`` (s)."""
        drive, command = self._drive, self._command
        if self.config.drive.ideal and command != self._drive_state[2]:
            # An ideal drive jumps its speed: the trolley's acceleration is an impulse.
            self._kick(command - self._drive_state[2], 0.0)
            self._drive_state = (command, 0.0, command)
        self._pass_corners()
        t0, duration = self._t, t_end - self._t
        plan = drive.pieces(self._drive_state[0], self._drive_state[1], command)
        # The state the plan starts from (a rate beyond the limit is clipped, a ramp
        # without limits has jumped to the command).
        start = (plan[0][1], plan[0][2], self._drive_state[2])
        knots, s = [], 0.0
        for tau, _, _, _ in plan:
            s += tau
            knots.append(s)
        cuts = sorted({s for s in knots if _TINY_S < s < duration - _TINY_S}
                      | {e - t0 for e in self._events if t0 + _TINY_S < e < t_end - _TINY_S}
                      | {duration})
        s_from, state, travel = 0.0, start, 0.0
        for s_to in cuts:
            middle = 0.5 * (s_from + s_to)
            i = next(i for i, k in enumerate(knots) if middle < k)
            _, _, rate, jerk = plan[i]
            # The ramp's rate from its piece: on a linear ramp it jumps at the knots, and
            # the state at a knot holds the rate of the piece before.
            rate += jerk * (s_from - (knots[i - 1] if i else 0.0))
            self._integrate(t0 + s_from, s_to - s_from, (state[0], rate, state[2]), jerk)
            state, travel = drive.advance_with_travel(start, command, s_to)
            s_from = s_to
            self._t = t_end if s_to == duration else t0 + s_to
            self._pass_corners()
        self._x += travel
        self._drive_state = state

    def _set_command(self, command_mps: float) -> None:
        try:
            c = float(command_mps)
        except (TypeError, ValueError):
            c = math.nan
        if math.isfinite(c):
            limit = self.config.drive.velocity_limit_mps
            self._command = min(max(c, -limit), limit)
        else:
            self.rejected_commands += 1

    def advance(self, command_mps: float, dt: float) -> PlantState:
        """Hold ``command_mps`` (m/s) for ``dt`` (s) and return the new true state."""
        if not (math.isfinite(dt) and dt > 0):
            raise ParameterError(f'dt must be finite and > 0 s, got {dt!r}')
        self._set_command(command_mps)
        self._hold(self._t + dt)
        return self.state

    def with_config(self, **changes) -> PlantConfig:
        """Return a copy of the configuration with fields replaced (for sweeps)."""
        return replace(self.config, **changes)
