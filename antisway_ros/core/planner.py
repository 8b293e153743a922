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
The terminal planner: the last switches of a phase, solved for the drive in the phase plane.

The ideal relay assumes the trolley speed jumps.  A real drive ramps (acceleration and
jerk limits) and lags, so a reversal commanded on the ideal switch line lands the phase
point off the last arc and the relay limit-cycles around the line.  This module keeps
the relay's geometry but predicts the drive exactly (:class:`~antisway_ros.core.drive.
Drive`, here in phase-plane units: velocities / v_level, time / tau0).

Equivalent state
----------------
Let ``z = psi + j phi`` and ``u`` the actual (lagging) trolley velocity.  From the
linear model ``z' = -j (z - u)``, the vector from the circle centre ``Z = z - u`` obeys
``Z(t) = e^{-jt} (Z(0) - int_0^t u'(s) e^{js} ds)``.  Holding the command ``c``, the
drive's whole future response ``I(c)`` is known in closed form (:meth:`Drive.response`),
so

    Zc = Z - I(c)          (the equivalent state for command c)

is the state an ideal drive would have to give the same motion once the real drive has
settled: it rotates rigidly, ``Zc(t + tau) = e^{-j tau} Zc(t)``, and a change of
command from c to c' moves it by ``I(c) - I(c')`` evaluated at the drive's state at that
instant (mid-ramp included).  Propagation is therefore exact for the linear pendulum
with this drive, for any sequence of commands, at the cost of a few complex numbers.

Terminal plan
-------------
The last two arcs of a time-optimal manoeuvre are solved for directly: hold the current
level for tau1, the other level for tau2, then switch to the final level (cruise +1 at
the end of the start, 0 at the end of braking) with the equivalent state exactly zero
(no residual sway): two real equations, two unknowns, Newton.  It starts from the
previous sample's plan, else from the closed-form geometry of a drive that has settled
before each switch (each switch then moves ``Zc`` by a fixed complex step, and the plan
is the intersection of two circles), else from a coarse grid.  Every search here has a
bounded number of evaluations, whatever the drive's settle time.
"""

import cmath
import math
from typing import NamedTuple, Optional, Sequence, Tuple

from .drive import Drive, DriveState

__all__ = ['Hoist', 'PhasePlane', 'PhaseState', 'clockwise_angle', 'finish']

TWO_PI = 2.0 * math.pi
#: Samples of the residual while the drive still settles (the search for a last switch).
_SCAN_POINTS = 24
#: Golden-section refinements of that search.
_GOLDEN_STEPS = 14
#: RK4 step of the non-linear check of a plan, tau0.
_NONLINEAR_STEP = 0.1
#: RK4 steps of a held piece after the ramp generator has settled: at most 8, or
#: steps of up to 0.35 tau0 where a longer piece needs more (a 1 s lag's tail).
_NONLINEAR_TAIL_STEPS = 8
_NONLINEAR_TAIL_STEP = 0.35
#: Most evaluations of one Newton solve of a two-switch plan.
_NEWTON_EVALUATIONS = 40
#: A staged Newton solve yields after this many evaluations (a stage's cost bound).
NEWTON_STAGE = 12
#: Most halvings of one Newton step: a direction that lowers the residual only in
#: steps 256 times shorter leads nowhere (over the 70 benchmark cases, every solve
#: that converged halved a step at most 7 times; those that failed mostly more, and
#: ran on to the 40 evaluations: 2.5 ms of a braking step while hoisting).
_NEWTON_HALVINGS = 7


def finish(stages):
    """Run a staged computation (a generator, see two_switch_stages) to its value."""
    while True:
        try:
            next(stages)
        except StopIteration as done:
            return done.value


def clockwise_angle(point: complex, to: complex, centre: complex) -> float:
    """Return the time (rad, in [0, 2 pi)) to rotate clockwise about centre from point to to."""
    a = cmath.phase(point - centre) - cmath.phase(to - centre)
    return a % TWO_PI


class PhaseState(NamedTuple):
    """
    Equivalent state for the held command, with the drive's state (phase-plane units).

    A named tuple, not a dataclass: a braking decision builds thousands of them, and a
    frozen dataclass's constructor costs twice as much.

    Attributes
    ----------
    zc : complex
        Equivalent state for the command ``level`` (see the module docstring).
    level : float
        The command now held, in units of the velocity level.
    drive : tuple
        The drive's state (r, r', V) in phase-plane units.

    """

    zc: complex
    level: float
    drive: DriveState

    @property
    def point(self) -> complex:
        """Return the ideal-equivalent phase point ``level + zc`` (psi + j phi)."""
        return self.level + self.zc

    @property
    def velocity(self) -> float:
        """Return the trolley velocity, in units of the velocity level."""
        return self.drive[2]


class Hoist(NamedTuple):
    """
    The pendulum's length over a plan, relative to the plane's: ``ratio + rate tau``.

    ``ratio`` is the length now over the length the plane is scaled for (1 when it is
    planned for the length now), ``rate`` its change per tau0 (the hoist's m/s times
    tau0 over that length), held within ``[low, high]`` (the cable's limits): the hoist
    is assumed to go on as it goes now.
    """

    ratio: float
    rate: float
    low: float
    high: float

    def held_at(self, tau: float) -> Optional[Tuple[float, float]]:
        """
        Return the pendulum's coefficients (1 / lambda, 0) if its length is constant at tau.

        Constant: no hoisting, or held at a limit; else None (it changes linearly).
        """
        lam = self.ratio + self.rate * tau
        if self.rate == 0.0 or not self.low < lam < self.high:
            return 1.0 / min(max(lam, self.low), self.high), 0.0
        return None

    def ratio_at(self, tau: float) -> float:
        """Return the length ratio lambda at tau."""
        return min(max(self.ratio + self.rate * tau, self.low), self.high)

    def stops_at(self) -> float:
        """Return the tau at which the length reaches its limit (inf if it never does)."""
        if self.rate == 0.0:
            return math.inf
        return ((self.low if self.rate < 0.0 else self.high) - self.ratio) / self.rate


#: A pendulum of the plane's length throughout.
NO_HOIST = Hoist(1.0, 0.0, 1.0, 1.0)


class PhasePlane:
    """
    The drive in phase-plane units for one velocity level and cable length.

    ``drive`` is the :class:`~antisway_ros.core.drive.Drive` scaled to those units
    (tau0 ``tau0_s`` seconds and the level).  ``sway_scale`` is the sway angle (rad) of
    a unit of phi, ``v_level / sqrt(g L)``: the size of the pendulum's non-linearity
    (:meth:`nonlinear_miss`); ``hoist`` the pendulum's length over a plan, which the
    linear model holds at the plane's.
    """

    def __init__(self, drive: Drive, tau0_s: float = math.nan, sway_scale: float = 0.0,
                 hoist: Hoist = NO_HOIST):
        self.drive = drive
        self.tau0_s = tau0_s
        self.sway_scale = sway_scale
        self.hoist = hoist
        self._step_gain = {}

    # -- exact propagation -------------------------------------------------------------
    def state(self, psi: float, phi: float, drive: DriveState, level: float) -> PhaseState:
        """Build the equivalent state from a phase point and the drive's state."""
        z = complex(psi - drive[2], phi)
        return PhaseState(z - self.drive.response(drive, level), level, drive)

    def hold(self, s: PhaseState, tau: float) -> PhaseState:
        """
        Hold the current command for tau (exact).

        A small negative tau (a switch just overdue) turns the equivalent state back and
        keeps the drive: that keeps a plan's residual smooth through tau = 0, so Newton
        can find the plan whose first switch is now.
        """
        if tau == 0.0:
            return s
        if tau < 0.0:
            return PhaseState(s.zc * cmath.exp(-1j * tau), s.level, s.drive)
        return PhaseState(s.zc * cmath.exp(-1j * tau), s.level,
                          self.drive.advance(s.drive, s.level, tau))

    def switch(self, s: PhaseState, level: float) -> PhaseState:
        """Change the command to ``level`` now (exact, also mid-ramp)."""
        if level == s.level:
            return s
        jump = self.drive.response(s.drive, s.level) - self.drive.response(s.drive, level)
        return PhaseState(s.zc + jump, level, s.drive)

    def run(self, s: PhaseState, levels: Sequence[float], durations: Sequence[float],
            final: float) -> PhaseState:
        """Apply a plan: each level for its duration, then switch to ``final``."""
        for level, tau in zip(levels, durations):
            s = self.hold(self.switch(s, level), tau)
        return self.switch(s, final)

    def travel(self, s: PhaseState, levels: Sequence[float], durations: Sequence[float],
               final: float = 0.0) -> float:
        """
        Return the trolley travel of a plan that ends at rest (``final`` 0), v_level tau0.

        Exact for the drive: over a held segment the travel is ``c tau`` minus the change
        of the travel owed (:meth:`Drive.deficit`); after the final stop the trolley
        still rolls ``-deficit(0)``.
        """
        dist, drive, d = 0.0, s.drive, self.drive
        for level, tau in zip(levels, durations):
            before = d.deficit(drive, level)
            drive = d.advance(drive, level, tau)
            dist += level * tau - before + d.deficit(drive, level)
        return dist - d.deficit(drive, final)

    def step_gain(self, size: float) -> complex:
        """
        Return G with response = size G of a settled drive to a step of ``size`` levels.

        The ramp makes the drive non-linear: a larger step takes longer, so G depends on
        the step's size (a reversal is a step of 2, the final stop one of 1).
        """
        key = abs(size)
        gain = self._step_gain.get(key)
        if gain is None:
            gain = self.drive.response((0.0, 0.0, 0.0), key) / key
            self._step_gain[key] = gain
        return gain

    def settle_time(self, s: PhaseState) -> float:
        """Return the time until the drive has practically settled at the held command."""
        return self.drive.settle_time(s.drive, s.level)

    def longest_arc(self) -> float:
        """
        Return the longest arc a plan may hold, tau0.

        Half a period for an ideal drive (Pontryagin); a drive still ramping through a
        reversal stretches the arc by the reversal's duration and lag.
        """
        reversal = self.drive.ramp_time(1.0, 0.0, -1.0)
        return math.pi + 0.5 + reversal + 8.0 * self.drive.lag

    def nonlinear_miss(self, s: PhaseState, levels: Sequence[float],
                       durations: Sequence[float], final: float) -> complex:
        """
        Return how far the real pendulum ends from the linear model, phase units.

        The plan (each level for its duration, then ``final`` until the drive settles)
        is integrated on the full pendulum of length ``lambda L`` (:attr:`hoist`), which
        in these units reads ``lambda theta'' + 2 lambda' theta' = -k u' cos(theta) -
        sin(theta)`` with ``k`` the sway scale and ``theta = -k phi``, and on the linear
        one of the plane's length (``theta'' = -k u' - theta``) by the same RK4 steps, so
        that their difference is free of the steps' error; it is returned as an
        equivalent state at the final switch.  A plan that aims its linear end at minus
        this lands the real load at rest: at 2 m/s on a 10 m cable the sway reaches 0.15
        rad, where the linear model's stop is 2-3 cm long; hoisting 10 -> 7 m during a
        braking changes the pendulum's frequency by a fifth, and the Coriolis term
        ``2 lambda' theta'`` pumps or damps the sway.  In both, psi is the load's
        velocity (``lambda theta' cos(theta) / k`` from the trolley's).
        """
        k = self.sway_scale
        if k == 0.0:
            return 0j
        drive = self.drive
        u0 = s.drive[2]
        z = s.zc + drive.response(s.drive, s.level) + u0
        theta = -k * z.imag
        ratio = self.hoist.ratio
        y = [theta, k * (z.real - u0) / (ratio * math.cos(theta)), theta, k * (z.real - u0)]
        state = s.drive
        settle = self.settle_time(self.run(s, levels, durations, final))
        elapsed = 0.0
        for level, tau in list(zip(levels, durations)) + [(final, settle)]:
            state = self._integrate(y, state, level, tau, elapsed)
            elapsed += max(tau, 0.0)
        ratio = self.hoist.ratio_at(elapsed)
        miss = complex((ratio * y[1] * math.cos(y[0]) - y[3]) / k, (y[2] - y[0]) / k)
        return miss * cmath.exp(1j * settle)

    def _integrate(self, y, state, level: float, tau: float, elapsed: float = 0.0):
        """
        Advance y = [theta, theta', linear theta, linear theta'] by RK4 over tau.

        Holding ``level`` from the drive ``state``, ``elapsed`` tau0 into the plan (the
        hoist's clock); returns the drive's state after.
        After the ramp generator's last piece the acceleration is the lag's smooth
        decay: there the steps are longer (:data:`_NONLINEAR_TAIL_STEPS`), or a long
        arc or a slow drive's eight lags (25-90 steps) would make the check's cost grow
        with them.
        """
        drive, k, lag = self.drive, self.sway_scale, self.drive.lag
        hoist = self.hoist
        if tau <= 0.0:
            return state
        knots, t = [0.0], 0.0
        for piece, *_ in drive.pieces(state[0], state[1], level)[:-1]:
            t += piece
            if t < tau:
                knots.append(t)
        # The hoist stopping at the cable's limit is a corner too (lambda' jumps to 0).
        stop = hoist.stops_at() - elapsed
        if 0.0 < stop < tau:
            knots = sorted(knots + [stop])
        knots.append(tau)

        def accel(u_time):
            r, rate, vel = drive.advance(state, level, u_time)
            return rate if lag == 0.0 else (r - vel) / lag

        cos, sin = math.cos, math.sin
        # The RK4 stages written out on scalars (the step's hot loop); the linear
        # pendulum's rates are -k acc - theta, the full one's (-k acc cos - sin) / lambda
        # - 2 lambda' / lambda theta'.
        y0, y1, y2, y3 = y
        for a, b in zip(knots, knots[1:]):
            # The length is linear in a piece, or held at a limit (a corner between):
            # constant coefficients then, as without hoisting.
            steady = hoist.held_at(elapsed + 0.5 * (a + b))
            base, rate2 = hoist.ratio + hoist.rate * elapsed, 2.0 * hoist.rate
            n = max(1, math.ceil((b - a) / _NONLINEAR_STEP))
            if b == knots[-1]:
                n = min(n, max(_NONLINEAR_TAIL_STEPS, math.ceil((b - a) / _NONLINEAR_TAIL_STEP)))
            h = (b - a) / n
            half, sixth = 0.5 * h, h / 6.0
            for i in range(n):
                t0 = a + i * h
                # Inside a piece: the one-sided acceleration at its edges.
                a0, am, a1 = accel(t0 + 1e-9), accel(t0 + 0.5 * h), accel(t0 + h - 1e-9)
                if steady is None:
                    # 1 / lambda and 2 lambda' / lambda at the stage times.
                    lam = base + hoist.rate * t0
                    i0, im, i1 = 1.0 / lam, 1.0 / (lam + hoist.rate * half), 1.0 / (
                        lam + hoist.rate * h)
                    c0, cm, c1 = rate2 * i0, rate2 * im, rate2 * i1
                else:
                    (i0, c0), (im, cm), (i1, c1) = steady, steady, steady
                p1, q1 = y1, (-k * a0 * cos(y0) - sin(y0)) * i0 - c0 * y1
                r1, s1 = y3, -k * a0 - y2
                u0, u1, u2, u3 = y0 + half * p1, y1 + half * q1, y2 + half * r1, y3 + half * s1
                p2, q2 = u1, (-k * am * cos(u0) - sin(u0)) * im - cm * u1
                r2, s2 = u3, -k * am - u2
                u0, u1, u2, u3 = y0 + half * p2, y1 + half * q2, y2 + half * r2, y3 + half * s2
                p3, q3 = u1, (-k * am * cos(u0) - sin(u0)) * im - cm * u1
                r3, s3 = u3, -k * am - u2
                u0, u1, u2, u3 = y0 + h * p3, y1 + h * q3, y2 + h * r3, y3 + h * s3
                p4, q4 = u1, (-k * a1 * cos(u0) - sin(u0)) * i1 - c1 * u1
                r4, s4 = u3, -k * a1 - u2
                y0 += sixth * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
                y1 += sixth * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
                y2 += sixth * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
                y3 += sixth * (s1 + 2.0 * s2 + 2.0 * s3 + s4)
        y[:] = [y0, y1, y2, y3]
        return drive.advance(state, level, tau)

    # -- the terminal plan -------------------------------------------------------------
    def residual_after(self, s: PhaseState, tau: float, final: float,
                       target: complex = 0j) -> complex:
        """Equivalent state after holding for tau, then switching to ``final``, less target."""
        return self.switch(self.hold(s, tau), final).zc - target

    def two_switch_plan(self, s: PhaseState, second: float, final: float,
                        guess: Optional[Tuple[float, float]] = None,
                        max_first: float = TWO_PI,
                        target: complex = 0j) -> Optional[Tuple[float, float]]:
        """
        Solve hold(current, tau1), hold(second, tau2), switch to final -> residual target.

        ``target`` is the equivalent state to end at: 0, no residual sway, unless a
        correction for the pendulum's non-linearity asks for an offset
        (:meth:`nonlinear_miss`).  Returns (tau1, tau2) with -0.05 <= tau1 <=
        ``max_first`` and 0 <= tau2 <= the longest arc (:meth:`longest_arc`), or None
        when Newton finds no such plan from ``guess``, the settled-drive geometry or the
        best point of a coarse grid.
        """
        return finish(self.two_switch_stages(s, second, final, guess, max_first, target))

    def two_switch_stages(self, s: PhaseState, second: float, final: float,
                          guess: Optional[Tuple[float, float]] = None,
                          max_first: float = TWO_PI, target: complex = 0j):
        """
        Solve :meth:`two_switch_plan` in stages: a generator that returns the plan.

        It yields between its costly parts (every :data:`NEWTON_STAGE` evaluations of a
        Newton solve or of the grid, after each failed solve), so that a caller with
        time to spare in several samples can spread one solve over them (:func:`finish`
        runs it at once).
        """
        tried = []
        for seed in (guess, self._settled_guess(s, second, final, target)):
            if seed is not None:
                tried.append(seed)
                plan = yield from self._newton(s, second, final, seed, max_first, target)
                if plan is not None:
                    return plan
                yield
        seed = yield from self._grid_guess(s, second, final, max_first, target)
        if any(abs(seed[0] - t[0]) + abs(seed[1] - t[1]) < 1e-6 for t in tried):
            return None
        yield
        return (yield from self._newton(s, second, final, seed, max_first, target))

    def _newton(self, s: PhaseState, second: float, final: float, seed: Tuple[float, float],
                max_first: float, target: complex = 0j):
        """Solve for the two switch times from ``seed`` (a generator, see above)."""
        x0, x1 = seed
        levels = (s.level, second)
        f = self.run(s, levels, (x0, x1), final).zc - target
        evaluations, stage_end = 1, NEWTON_STAGE
        while abs(f) >= 1e-11 and evaluations < _NEWTON_EVALUATIONS:
            if evaluations >= stage_end:
                stage_end += NEWTON_STAGE
                yield
            eps = 1e-6
            f1 = self.run(s, levels, (x0 + eps, x1), final).zc - target
            f2 = self.run(s, levels, (x0, x1 + eps), final).zc - target
            evaluations += 2
            a, c = (f1.real - f.real) / eps, (f1.imag - f.imag) / eps
            b, d = (f2.real - f.real) / eps, (f2.imag - f.imag) / eps
            det = a * d - b * c
            if abs(det) < 1e-12:
                return None
            dx0 = (d * f.real - b * f.imag) / det
            dx1 = (-c * f.real + a * f.imag) / det
            # Damped: no step longer than a quarter period, and halved until the residual
            # falls (a full step can jump to another branch of the plan, a longer one).
            scale = min(1.0, 0.8 / max(abs(dx0), abs(dx1), 1e-300))
            halvings = 0
            while evaluations < _NEWTON_EVALUATIONS and halvings <= _NEWTON_HALVINGS:
                y0, y1 = x0 - scale * dx0, x1 - scale * dx1
                g = self.run(s, levels, (y0, y1), final).zc - target
                evaluations += 1
                if abs(g) < abs(f):
                    x0, x1, f = y0, y1, g
                    break
                scale *= 0.5
                halvings += 1
            else:
                break
        if abs(f) > 1e-8 or not (-0.05 <= x0 <= max_first) or not (
                0.0 <= x1 <= self.longest_arc()):
            return None
        return x0, x1

    def _settled_guess(self, s: PhaseState, second: float, final: float,
                       target: complex = 0j) -> Optional[Tuple[float, float]]:
        """
        Return the plan for a drive settled before each switch (closed form), or None.

        Then each switch moves Zc by ``-(new - old) G(|new - old|)``: with w the rotated
        state at the first switch, ``|w + J1| = |J2|`` on the circle ``|w| = |Zc|``.
        """
        j1 = -(second - s.level) * self.step_gain(second - s.level)
        j2 = -(final - second) * self.step_gain(final - second) - target
        r0, r2 = abs(s.zc), abs(j2)
        d = abs(j1)
        if r0 == 0.0 or d == 0.0:
            return None
        # Intersections of |w| = r0 with |w - centre| = r2, centre = -j1.
        centre = -j1
        x = (r0 * r0 - r2 * r2 + d * d) / (2.0 * d)
        h2 = r0 * r0 - x * x
        if h2 < 0.0:
            return None
        unit = centre / d
        best = None
        for sign in (1.0, -1.0):
            w = unit * complex(x, sign * math.sqrt(h2))
            t1 = (cmath.phase(s.zc) - cmath.phase(w)) % TWO_PI
            after = w + j1
            t2 = ((cmath.phase(after) - cmath.phase(-j2)) % TWO_PI if abs(after) > 1e-12
                  else 0.0)
            if t2 <= self.longest_arc() and (best is None or t1 + t2 < best[0] + best[1]):
                best = (t1, t2)
        return best

    def _grid_guess(self, s: PhaseState, second: float, final: float,
                    max_first: float, target: complex = 0j):
        """Return the best point of a coarse grid over tau1 and tau2 (a generator)."""
        best = None
        span1 = min(max_first, TWO_PI + self.settle_time(s))
        span2 = self.longest_arc()
        for i in range(8):
            if i and i % 3 == 0:
                yield   # a stage: 12 of the grid's 32 evaluations
            t1 = span1 * i / 8
            for k in range(1, 5):
                t2 = span2 * k / 5
                r = abs(self.run(s, (s.level, second), (t1, t2), final).zc - target)
                if best is None or r < best[0]:
                    best = (r, t1, t2)
        return best[1], best[2]

    def best_final_switch(self, s: PhaseState, final: float, accept: float = math.inf,
                          target: complex = 0j,
                          horizon: float = math.inf) -> Tuple[float, float]:
        """
        Return (time, residual magnitude) of the best moment for the last switch.

        The earliest local minimum of the residual that lands (no larger than
        ``accept``; the caller's tolerance), else the smallest minimum in sight: while
        the drive still settles the residual is sampled at :data:`_SCAN_POINTS` instants
        and the minimum refined by golden section; once it has settled ``Zc`` only
        rotates and a switch adds a fixed step, so the minimum is the gap between two
        circle radii, reached after a known angle.  (A slow S-curve drive has shallow
        early minima that do not land: taking the first one below a loose bound would
        stop it with much of the sway left.)  No moment beyond ``horizon`` is returned:
        an arc that would have to run longer to land switches at its horizon's best.
        (Refining a moment found a sample ago without the scan was tried: on a drive
        whose fit moves the minimum on, the refinement chased it and never switched.)
        """
        t_settle = self.settle_time(s)
        if horizon < t_settle:
            t_settle = max(horizon, 0.0)

        def resid(tau):
            return abs(self.residual_after(s, tau, final, target))

        settled = self.hold(s, t_settle)
        jump = self.switch(settled, final).zc - settled.zc - target
        # The rotating zc lines up with -jump after this angle.
        angle = (cmath.phase(settled.zc) - cmath.phase(-jump)) % TWO_PI
        after = (t_settle + angle, abs(abs(settled.zc) - abs(jump)))
        if after[0] > horizon:
            after = (t_settle, abs(settled.zc + jump))  # the horizon's own moment
        if t_settle <= 1e-3:
            return after
        n = _SCAN_POINTS
        grid = [t_settle * k / n for k in range(n + 1)]
        values = [resid(tau) for tau in grid]
        minima = [k for k in range(n) if values[k] <= values[k + 1]
                  and (k == 0 or values[k] <= values[k - 1])]
        landing = [k for k in minima if values[k] <= accept]
        if landing:
            first = landing[0]
        else:
            first = min(minima, key=lambda k: values[k]) if minima else None
            if first is None or values[first] >= after[1]:
                return after
        best, r_best = self._golden(resid, grid[max(first - 1, 0)], grid[first + 1])
        return (0.0, values[0]) if first == 0 and values[0] <= r_best else (best, r_best)

    @staticmethod
    def _golden(resid, lo: float, hi: float) -> Tuple[float, float]:
        """Return (tau, resid(tau)) at the minimum of resid in [lo, hi] (golden section)."""
        golden = 0.5 * (math.sqrt(5.0) - 1.0)
        m1, m2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
        r1, r2 = resid(m1), resid(m2)
        for _ in range(_GOLDEN_STEPS):
            if r1 <= r2:
                hi, m2, r2 = m2, m1, r1
                m1 = hi - golden * (hi - lo)
                r1 = resid(m1)
            else:
                lo, m1, r1 = m1, m2, r2
                m2 = lo + golden * (hi - lo)
                r2 = resid(m2)
        return (m1, r1) if r1 <= r2 else (m2, r2)
