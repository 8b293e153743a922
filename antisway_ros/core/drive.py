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
The trolley drive: a ramp generator (acceleration and jerk limits) and a speed-loop lag.

A real drive cannot jump its speed.  The velocity command ``c`` passes through the
drive's ramp-function generator, whose output ``r`` moves toward ``c`` in the least
time its limits allow — acceleration ``|r'| <= a`` and, on an S-curve drive, jerk
``|r''| <= j`` (``j = inf``: the classic linear ramp; ``a = inf`` too: no ramp) — and
arrives with ``r' = 0``.  A new command re-plans from the present ``(r, r')``.  The
speed loop follows with a first-order lag ``T``::

    T dV/dt = r - V          (V = r if T = 0)

Between two commands ``r`` is piecewise quadratic in time (constant jerk per piece),
so every quantity the simulator and the law need has a closed form: the state after
holding a command (:meth:`Drive.advance`), the travel (:meth:`Drive.travel`), the
travel still owed to the command (:meth:`Drive.deficit`) and the drive's whole future
effect on a pendulum of frequency ``omega`` (:meth:`Drive.response`).

:class:`Drive` is unit-agnostic (velocity, time, acceleration and jerk in one
consistent set): the simulator uses m and s (:meth:`DriveModel.dynamics`), the control
law the phase-plane units of :mod:`antisway_ros.core.model` (:meth:`DriveModel.scaled`).
"""

from dataclasses import dataclass
import math
from typing import List, Tuple

import numpy as np

from .params import check_value, ParamSpec

__all__ = ['DRIVE_PARAMETERS', 'DriveModel', 'Drive', 'DriveState', 'Piece', 'ramp_pieces', 'hold',
           'hold_deficit', 'hold_response']


DRIVE_PARAMETERS = (
    ParamSpec('lag_s', 0.05, 'Speed-loop time constant', 's', 0.0, 2.0),
    ParamSpec('accel_limit_mps2', 3.0, 'Ramp-generator acceleration limit (.inf = ideal)',
              'm/s^2', 0.0, 1.0e6, low_open=True, allow_inf=True),
    ParamSpec('jerk_limit_mps3', math.inf, 'Ramp-generator jerk limit of an S-curve drive '
              '(.inf = linear ramp)', 'm/s^3', 0.0, 1.0e6, low_open=True, allow_inf=True),
    ParamSpec('velocity_limit_mps', 5.0, 'Largest speed the drive accepts', 'm/s', 0.0, 100.0,
              low_open=True, allow_inf=True),
)

#: State of the drive: (ramp-generator output r, its rate r', trolley velocity V).
DriveState = Tuple[float, float, float]
#: One piece of the ramp generator's motion: (duration, r at its start, r' at its start,
#: jerk r'').  The last piece of a plan lasts for ever at the command.
Piece = Tuple[float, float, float, float]

#: Below this phase (rad) the response integrals use their series: the closed forms
#: cancel there.
_SMALL_PHASE = 1e-4


@dataclass(frozen=True)
class DriveModel:
    """
    Drive parameters, in m and s.

    Attributes
    ----------
    lag_s : float
        Time constant of the speed loop, s (>= 0; 0 = follows the ramp exactly).
    accel_limit_mps2 : float
        Acceleration limit of the ramp generator, m/s^2 (> 0; ``math.inf`` = no ramp).
    velocity_limit_mps : float
        Largest speed the drive accepts, m/s (> 0); commands beyond it are clamped.
    jerk_limit_mps3 : float
        Jerk limit of the ramp generator, m/s^3 (> 0; ``math.inf`` = a linear ramp).

    """

    lag_s: float = 0.05
    accel_limit_mps2: float = 3.0
    velocity_limit_mps: float = 5.0
    jerk_limit_mps3: float = math.inf

    def __post_init__(self):
        for spec in DRIVE_PARAMETERS:
            object.__setattr__(self, spec.name, check_value(spec, getattr(self, spec.name),
                                                            where='drive.'))

    @property
    def ideal(self) -> bool:
        """Return True for a drive that follows the command instantly."""
        return self.lag_s == 0.0 and math.isinf(self.accel_limit_mps2)

    def dynamics(self) -> 'Drive':
        """Return the drive's dynamics in m and s."""
        return Drive(self.accel_limit_mps2, self.jerk_limit_mps3, self.lag_s)

    def scaled(self, time_unit: float, velocity_unit: float) -> 'Drive':
        """Return the dynamics in units of ``velocity_unit`` and ``time_unit``."""
        return Drive(self.accel_limit_mps2 * time_unit / velocity_unit,
                     self.jerk_limit_mps3 * time_unit ** 2 / velocity_unit,
                     self.lag_s / time_unit)


def _segment_integrals(omega: float, tau: float) -> Tuple[complex, complex]:
    """
    Return (E1, E2) = (int_0^tau e^{j omega u} du, int_0^tau u e^{j omega u} du).

    Written with sin and sin^2 (e^{j theta} - 1 has no cancellation in that form), and
    by its series where the phase is too small for the quotient.
    """
    theta = omega * tau
    if abs(theta) < _SMALL_PHASE:
        e1 = tau * complex(1.0 - theta * theta / 6.0, theta / 2.0)
        e2 = tau * tau * complex(0.5 - theta * theta / 8.0, theta / 3.0 - theta ** 3 / 30.0)
        return e1, e2
    s, h = math.sin(theta), math.sin(0.5 * theta)
    e1 = complex(s, 2.0 * h * h) / omega
    e2 = (tau * complex(math.cos(theta), s) - e1) / complex(0.0, omega)
    return e1, e2


class Drive:
    """
    The drive's closed-form dynamics in one consistent unit set.

    Parameters
    ----------
    accel : float
        Acceleration limit of the ramp generator (> 0, ``inf`` = none).
    jerk : float
        Jerk limit of the ramp generator (> 0, ``inf`` = none).
    lag : float
        Speed-loop time constant (>= 0).

    A state is a :data:`DriveState` ``(r, r', V)``.  Every method takes the command
    held from now on.

    """

    __slots__ = ('accel', 'jerk', 'lag')

    def __init__(self, accel: float, jerk: float, lag: float):
        self.accel = accel
        self.jerk = jerk
        self.lag = lag

    def __repr__(self) -> str:
        return f'Drive(accel={self.accel!r}, jerk={self.jerk!r}, lag={self.lag!r})'

    # -- the ramp generator ------------------------------------------------------------
    def pieces(self, ref: float, rate: float, command: float) -> List[Piece]:
        """
        Return the ramp generator's plan from (ref, rate) toward ``command``.

        The time-optimal motion under the limits, as pieces of constant jerk (with an
        infinite jerk limit the rate jumps between pieces; with an infinite acceleration
        limit as well the output jumps to the command at once).  The last piece holds
        the command for ever (duration ``inf``).
        """
        a, j = self.accel, self.jerk
        hold = (math.inf, command, 0.0, 0.0)
        if math.isinf(j):
            gap = command - ref
            if gap == 0.0 or math.isinf(a):
                return [hold]
            return [(abs(gap) / a, ref, math.copysign(a, gap), 0.0), hold]
        q = min(max(rate, -a), a)
        stop_at = ref + q * abs(q) / (2.0 * j)
        if stop_at == command:
            if q == 0.0:
                return [hold]
            return [(abs(q) / j, ref, q, -math.copysign(j, q)), hold]
        sign = 1.0 if command > stop_at else -1.0
        qf, gain = sign * q, sign * (command - ref)
        full = (2.0 * a * a - qf * qf) / (2.0 * j)
        if gain >= full:
            peak, cruise = a, (gain - full) / a
        else:
            # (max: rounding where the command sits just past the stopping point)
            peak, cruise = math.sqrt(max(0.0, 0.5 * (2.0 * j * gain + qf * qf))), 0.0
        t1, t3 = max(0.0, peak - qf) / j, peak / j
        r1 = ref + q * t1 + 0.5 * sign * j * t1 * t1
        r2 = r1 + sign * peak * cruise
        out = [(t1, ref, q, sign * j)]
        if cruise > 0.0:
            out.append((cruise, r1, sign * peak, 0.0))
        out += [(t3, r2, sign * peak, -sign * j), hold]
        return out

    def ramp_time(self, ref: float, rate: float, command: float) -> float:
        """Return the time until the ramp generator output reaches ``command``."""
        return sum(piece[0] for piece in self.pieces(ref, rate, command)[:-1])

    def settle_time(self, state: DriveState, command: float, margin: float = 8.0) -> float:
        """Time until the drive has practically settled: the ramp plus ``margin`` lags."""
        return self.ramp_time(state[0], state[1], command) + margin * self.lag

    # -- closed forms ------------------------------------------------------------------
    def _lag_piece(self, tau: float, r0: float, a0: float, jerk: float,
                   v0: float) -> Tuple[float, float]:
        """Return (V at the end, travel) of the lagged speed over one piece of ``tau``."""
        lag = self.lag
        r_end = r0 + (a0 + 0.5 * jerk * tau) * tau
        ramp_travel = (r0 + (0.5 * a0 + jerk * tau / 6.0) * tau) * tau
        if lag == 0.0:
            return r_end, ramp_travel
        # V = P + (V0 - P(0)) e^{-t/T} with P = r - T r' + T^2 r'' solves T V' = r - V.
        p0 = r0 - lag * a0 + lag * lag * jerk
        p_end = r_end - lag * (a0 + jerk * tau) + lag * lag * jerk
        decay = math.exp(-tau / lag)
        p_travel = ramp_travel - lag * (r_end - r0) + lag * lag * jerk * tau
        return (p_end + (v0 - p0) * decay,
                p_travel + (v0 - p0) * lag * -math.expm1(-tau / lag))

    def advance(self, state: DriveState, command: float, duration: float) -> DriveState:
        """
        Return the state after holding ``command`` for ``duration`` (exact).

        :meth:`advance_with_travel` without the travel: the planner's searches advance
        the drive thousands of times a step and never ask how far it went.  The same
        expressions give the same state, bit for bit.
        """
        ref, rate, vel = state
        if duration <= 0.0:
            return state
        left, lag = duration, self.lag
        for tau, r0, a0, jerk in self.pieces(ref, rate, command):
            span = min(tau, left)
            r_end = r0 + (a0 + 0.5 * jerk * span) * span
            if lag == 0.0:
                vel = r_end
            else:
                p0 = r0 - lag * a0 + lag * lag * jerk
                p_end = r_end - lag * (a0 + jerk * span) + lag * lag * jerk
                vel = p_end + (vel - p0) * math.exp(-span / lag)
            if tau >= left:
                return (r_end, a0 + jerk * left, vel)
            left -= tau
        raise AssertionError('the last piece of a ramp plan lasts for ever')  # pragma: no cover

    def travel(self, state: DriveState, command: float, duration: float) -> float:
        """Return the trolley travel while holding ``command`` for ``duration`` (exact)."""
        return self.advance_with_travel(state, command, duration)[1]

    def advance_with_travel(self, state: DriveState, command: float,
                            duration: float) -> Tuple[DriveState, float]:
        """Return (state after ``duration`` holding ``command``, travel meanwhile)."""
        ref, rate, vel = state
        if duration <= 0.0:
            return state, 0.0
        left, dist = duration, 0.0
        for tau, r0, a0, jerk in self.pieces(ref, rate, command):
            if tau >= left:
                vel, d = self._lag_piece(left, r0, a0, jerk, vel)
                return (r0 + (a0 + 0.5 * jerk * left) * left, a0 + jerk * left, vel), dist + d
            vel, d = self._lag_piece(tau, r0, a0, jerk, vel)
            dist += d
            left -= tau
        raise AssertionError('the last piece of a ramp plan lasts for ever')  # pragma: no cover

    def velocity_at(self, state: DriveState, command: float, times: np.ndarray) -> np.ndarray:
        """
        Return the trolley velocity at each of ``times`` (sorted, >= 0), holding ``command``.

        The same closed form as :meth:`advance`, evaluated for many instants at once (the
        drive identification compares it with every measured speed of a window).
        """
        times = np.asarray(times, dtype=float)
        out = np.empty_like(times)
        start, vel, lag = 0.0, state[2], self.lag
        lo = 0
        for tau, r0, a0, jerk in self.pieces(state[0], state[1], command):
            end = start + tau
            hi = len(times) if math.isinf(end) else int(np.searchsorted(times, end, 'left'))
            if hi > lo:
                u = times[lo:hi] - start
                r = r0 + (a0 + 0.5 * jerk * u) * u
                if lag == 0.0:
                    out[lo:hi] = r
                else:
                    p = r - lag * (a0 + jerk * u) + lag * lag * jerk
                    p0 = r0 - lag * a0 + lag * lag * jerk
                    out[lo:hi] = p + (vel - p0) * np.exp(-u / lag)
            lo = hi
            if math.isinf(end) or lo >= len(times):
                break
            vel, _ = self._lag_piece(tau, r0, a0, jerk, vel)
            start = end
        return out

    def deficit(self, state: DriveState, command: float) -> float:
        """
        Return the integral of (command - V) from now on, holding ``command`` for ever.

        The travel the trolley still owes the command (velocity x time): the ramp's
        share plus the lag's ``T (command - V)``.
        """
        ref, rate, vel = state
        owed = 0.0
        for tau, r0, a0, jerk in self.pieces(ref, rate, command)[:-1]:
            owed += (command - r0 - (0.5 * a0 + jerk * tau / 6.0) * tau) * tau
        return owed + self.lag * (command - vel)

    def response(self, state: DriveState, command: float, omega: float = 1.0) -> complex:
        """
        Return I = integral of dV/dt e^{j omega s} ds over the future, holding ``command``.

        In the phase plane (``omega`` = 1, time in tau0) the state relative to the circle
        centre, ``Z = (psi - u) + j phi``, rotates as ``Z(t) = e^{-jt} (Z(0) - I(t))``:
        once the drive has settled at ``command`` the phase point is the one an ideal
        drive would give from the *equivalent state* ``command + Z(0) - I``.  With the
        lag (the Laplace transform of dV/dt at s = -j omega)::

            I = (R + r - V) / (1 - j omega T),   R = integral of r'(s) e^{j omega s} ds

        and R in closed form over the ramp generator's pieces (a jump of r counts whole).
        """
        ref, rate, vel = state
        pieces = self.pieces(ref, rate, command)
        if math.isinf(self.accel) and math.isinf(self.jerk):
            ramp = complex(command - ref)
        else:
            ramp, start = 0j, 0.0
            for tau, _, a0, jerk in pieces[:-1]:
                e1, e2 = _segment_integrals(omega, tau)
                ramp += complex(math.cos(omega * start), math.sin(omega * start)) * (
                    a0 * e1 + jerk * e2)
                start += tau
        return (ramp + (ref - vel)) / complex(1.0, -omega * self.lag)


# -- the linear-ramp forms the current law and plant call (to go with their rewrite) ------
def ramp_pieces(accel: float, ref: float, command: float,
                duration: float) -> List[Tuple[float, float]]:
    """Return [(piece duration, dr/dt), ...] of a linear ramp over ``duration``."""
    out, left = [], duration
    for tau, _, rate, _ in Drive(accel, math.inf, 0.0).pieces(ref, 0.0, command):
        span = min(tau, left)
        out.append((span, rate))
        left -= span
        if left <= 0.0:
            break
    return out


def hold(accel: float, lag: float, ref: float, vel: float, command: float,
         duration: float) -> Tuple[float, float]:
    """Return (ref, vel) after holding ``command`` for ``duration`` on a linear ramp."""
    r, _, v = Drive(accel, math.inf, lag).advance((ref, 0.0, vel), command, duration)
    return r, v


def hold_deficit(accel: float, lag: float, ref: float, vel: float, command: float) -> float:
    """Return :meth:`Drive.deficit` of a linear ramp."""
    return Drive(accel, math.inf, lag).deficit((ref, 0.0, vel), command)


def hold_response(accel: float, lag: float, ref: float, vel: float, command: float) -> complex:
    """Return :meth:`Drive.response` of a linear ramp (omega = 1)."""
    return Drive(accel, math.inf, lag).response((ref, 0.0, vel), command)
