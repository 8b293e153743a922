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
Drive-aware terminal planning in the phase plane ("lines computed for the drive").

The ideal relay assumes the trolley speed jumps.  A real drive ramps (acceleration
limit) and lags, so a reversal commanded on the ideal switch line lands the phase point
off the last arc, and the relay limit-cycles around the line.  This module keeps the
relay's geometry but predicts the drive exactly.

Equivalent state
----------------
Let ``z = psi + j phi`` and ``u`` the actual (lagging) trolley velocity, both in units
of the velocity level.  From the linear model ``z' = -j z + j u``, the vector from the
circle centre ``Z = z - u`` obeys ``Z(t) = e^{-jt} (Z(0) - int_0^t u'(s) e^{js} ds)``.
If the command ``c`` is held, the drive's whole future response is known in closed
form (:func:`antisway_ros.core.drive.hold_response`, ``I(c)``), so

    Zc = Z - I(c)          (the equivalent state for command c)

is the state an ideal drive would have to give the same motion once the real drive has
settled: it rotates rigidly, ``Zc(t + tau) = e^{-j tau} Zc(t)``, and a change of
command from c to c' moves it by ``I(c) - I(c')`` evaluated at the drive's state at
that instant (mid-ramp included).  Propagation is therefore exact for the linear model
with this drive, for any sequence of commands, at the cost of a few complex numbers.

Terminal plan
-------------
The last two arcs of a time-optimal manoeuvre are solved for directly: hold the current
level for tau1, the other level for tau2, then switch to the final level (cruise +1 at
the end of the start, 0 at the end of braking) with the equivalent state exactly zero
(no residual sway).  Two real equations, two unknowns, Newton from the ideal geometry.
The last switch itself is taken at the sample nearest the closest approach.
"""

import cmath
from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

from .drive import hold, hold_deficit, hold_response

__all__ = ['DrivePhase', 'PhaseState', 'clockwise_angle']

TWO_PI = 2.0 * math.pi


def clockwise_angle(point: complex, to: complex, centre: complex) -> float:
    """Return the time (rad, in [0, 2 pi)) to rotate clockwise about centre from point to to."""
    a = cmath.phase(point - centre) - cmath.phase(to - centre)
    return a % TWO_PI


@dataclass(frozen=True)
class PhaseState:
    """
    Equivalent state for the current command, plus the drive's state.

    All in phase-plane units: velocities / v_level, time / tau0.

    Attributes
    ----------
    zc : complex
        Equivalent state for the command ``level`` (see module docstring).
    level : float
        The command now held.
    ref : float
        Drive ramp-generator output.
    vel : float
        Actual trolley velocity.

    """

    zc: complex
    level: float
    ref: float
    vel: float

    @property
    def point(self) -> complex:
        """Return the ideal-equivalent phase point ``level + zc`` (psi + j phi)."""
        return self.level + self.zc


class DrivePhase:
    """
    The drive in phase-plane units for one velocity level and cable length.

    Parameters
    ----------
    accel : float
        Acceleration limit / (v_level / tau0); ``math.inf`` for an ideal ramp.
    lag : float
        Speed-loop time constant / tau0.

    """

    def __init__(self, accel: float, lag: float):
        self.accel = accel
        self.lag = lag

    # -- exact propagation -------------------------------------------------------------
    def state(self, psi: float, phi: float, vel: float, ref: float, level: float) -> PhaseState:
        """Build the equivalent state from a phase point and the drive's state."""
        z = complex(psi - vel, phi)
        return PhaseState(z - hold_response(self.accel, self.lag, ref, vel, level),
                          level, ref, vel)

    def hold(self, s: PhaseState, tau: float) -> PhaseState:
        """Hold the current command for tau (exact)."""
        if tau <= 0.0:
            return s
        ref, vel = hold(self.accel, self.lag, s.ref, s.vel, s.level, tau)
        return PhaseState(s.zc * cmath.exp(-1j * tau), s.level, ref, vel)

    def switch(self, s: PhaseState, level: float) -> PhaseState:
        """Change the command to ``level`` now (exact, also mid-ramp)."""
        if level == s.level:
            return s
        jump = (hold_response(self.accel, self.lag, s.ref, s.vel, s.level)
                - hold_response(self.accel, self.lag, s.ref, s.vel, level))
        return PhaseState(s.zc + jump, level, s.ref, s.vel)

    def run(self, s: PhaseState, levels: Sequence[float], durations: Sequence[float],
            final: float) -> PhaseState:
        """Apply a plan: each level for its duration, then switch to ``final``."""
        for level, tau in zip(levels, durations):
            s = self.hold(self.switch(s, level), tau)
        return self.switch(s, final)

    def travel(self, s: PhaseState, levels: Sequence[float], durations: Sequence[float],
               final: float = 0.0) -> float:
        """
        Return the trolley travel of a plan that ends at rest, in units v_level tau0.

        Exact for the drive: over a held segment the travel is ``c tau`` minus the change
        of the deficit :func:`antisway_ros.core.drive.hold_deficit`.
        """
        dist = 0.0
        for level, tau in zip(levels, durations):
            s = self.switch(s, level)
            before = hold_deficit(self.accel, self.lag, s.ref, s.vel, level)
            s = self.hold(s, tau)
            after = hold_deficit(self.accel, self.lag, s.ref, s.vel, level)
            dist += level * tau - before + after
        s = self.switch(s, final)
        return dist - hold_deficit(self.accel, self.lag, s.ref, s.vel, final)

    def longest_arc(self) -> float:
        """
        Return the longest arc a plan may hold, tau0.

        Half a period for an ideal drive (Pontryagin); a drive still ramping through a
        reversal stretches the arc by the reversal's duration.
        """
        reversal = 0.0 if math.isinf(self.accel) else 2.0 / self.accel
        return math.pi + 0.5 + reversal + 8.0 * self.lag

    def settle_time(self, s: PhaseState) -> float:
        """Time until the drive has (practically) settled at the held command."""
        ramp = 0.0 if math.isinf(self.accel) else abs(s.level - s.ref) / self.accel
        return ramp + 8.0 * self.lag

    # -- the terminal plan -------------------------------------------------------------
    def residual_after(self, s: PhaseState, tau: float, final: float) -> complex:
        """Equivalent state after holding for tau, then switching to ``final``."""
        return self.switch(self.hold(s, tau), final).zc

    def two_switch_plan(self, s: PhaseState, second: float, final: float,
                        guess: Optional[Tuple[float, float]] = None,
                        max_first: float = TWO_PI) -> Optional[Tuple[float, float]]:
        """
        Solve hold(current, tau1), hold(second, tau2), switch to final -> zero residual.

        Returns (tau1, tau2) with tau1 >= -0.05 and 0 <= tau2 <= the longest last arc
        (:meth:`longest_arc`), or None when no such plan exists from this state (the
        relay then decides).  Newton starts
        from ``guess`` (the previous sample's plan), else from the ideal geometry, else
        from the best point of a coarse grid: a slow drive moves the solution far from
        the ideal one.
        """
        seeds = [guess] if guess is not None else []
        seeds.append(self._ideal_guess(s, second, final))
        for seed in seeds:
            if seed is not None:
                plan = self._newton(s, second, final, seed, max_first)
                if plan is not None:
                    return plan
        return self._newton(s, second, final, self._grid_guess(s, second, final), max_first)

    def _newton(self, s: PhaseState, second: float, final: float, seed: Tuple[float, float],
                max_first: float) -> Optional[Tuple[float, float]]:
        x = [seed[0], seed[1]]
        levels = (s.level, second)
        for _ in range(12):
            f = self.run(s, levels, x, final).zc
            if abs(f) < 1e-11:
                break
            eps = 1e-6
            f1 = self.run(s, levels, (x[0] + eps, x[1]), final).zc
            f2 = self.run(s, levels, (x[0], x[1] + eps), final).zc
            a, c = (f1.real - f.real) / eps, (f1.imag - f.imag) / eps
            b, d = (f2.real - f.real) / eps, (f2.imag - f.imag) / eps
            det = a * d - b * c
            if abs(det) < 1e-12:
                return None
            dx0 = (d * f.real - b * f.imag) / det
            dx1 = (-c * f.real + a * f.imag) / det
            # Damped step: a Newton step longer than a quarter period leaves the branch.
            scale = min(1.0, 0.8 / max(abs(dx0), abs(dx1), 1e-300))
            x = [x[0] - scale * dx0, x[1] - scale * dx1]
        else:
            return None
        f = self.run(s, levels, x, final).zc
        if abs(f) > 1e-8 or not (-0.05 <= x[0] <= max_first) or not (
                0.0 <= x[1] <= self.longest_arc()):
            return None
        return x[0], x[1]

    def _grid_guess(self, s: PhaseState, second: float, final: float) -> Tuple[float, float]:
        """Return the best point of a coarse grid over tau1 in [0, 2 pi), tau2 in [0, pi]."""
        best = None
        for i in range(12):
            t1 = TWO_PI * i / 12
            for k in range(1, 7):
                t2 = math.pi * k / 6
                r = abs(self.run(s, (s.level, second), (t1, t2), final).zc)
                if best is None or r < best[0]:
                    best = (r, t1, t2)
        return best[1], best[2]

    def _ideal_guess(self, s: PhaseState, second: float,
                     final: float) -> Optional[Tuple[float, float]]:
        """Start Newton from the ideal geometry: two circles, the shorter plan."""
        p = s.point
        c1, c2 = s.level, second
        r1 = abs(p - c1)
        r2 = abs(final - c2)
        d = c2 - c1
        if d == 0.0 or r1 == 0.0:
            return None
        # Circles about (c1, 0) radius r1 and (c2, 0) radius r2.
        x = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
        h2 = r1 * r1 - x * x
        if h2 < 0.0:
            return None
        best = None
        for sign in (1.0, -1.0):
            q = complex(c1 + x, sign * math.sqrt(h2))
            t1 = clockwise_angle(p, q, c1)
            t2 = clockwise_angle(q, final, c2) if abs(q - final) > 1e-12 else 0.0
            if t2 <= self.longest_arc() and (best is None or t1 + t2 < best[0] + best[1]):
                best = (t1, t2)
        return best

    def best_final_switch(self, s: PhaseState, final: float,
                          accept: float = math.inf) -> Tuple[float, float]:
        """
        Return (time, residual magnitude) of the next good moment for the last switch.

        That is the first local minimum of the residual over the future no larger than
        ``accept`` (a minimum at time 0 means now, or just passed).  While the drive
        still ramps the residual is scanned and refined by golden section; once the
        drive has settled the equivalent state only rotates, so the minimum is the gap
        between two circle radii, reached after a known angle.
        """
        t_settle = self.settle_time(s)

        def resid(tau):
            return abs(self.residual_after(s, tau, final))

        first = None
        if t_settle > 1e-3:  # else the drive has as good as settled: rotation only
            n = max(2, int(math.ceil(t_settle / 0.02)))
            grid = [t_settle * k / n for k in range(n + 1)]
            values = [resid(tau) for tau in grid]
            first = next((k for k in range(n) if values[k] <= values[k + 1]
                          and values[k] <= accept), None)
        if first is None:
            settled = self.hold(s, t_settle)
            jump = self.switch(settled, final).zc - settled.zc
            # The rotating zc lines up with -jump after this angle.
            angle = (cmath.phase(settled.zc) - cmath.phase(-jump)) % TWO_PI
            return t_settle + angle, abs(abs(settled.zc) - abs(jump))
        lo, hi = grid[max(first - 1, 0)], grid[first + 1]
        golden = 0.5 * (math.sqrt(5.0) - 1.0)
        for _ in range(20):
            m1, m2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
            if resid(m1) <= resid(m2):
                hi = m2
            else:
                lo = m1
        best = 0.5 * (lo + hi)
        return (0.0, values[0]) if values[0] <= resid(best) else (best, resid(best))
