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
The drive-aware terminal plan against an independent integration of the ODEs.

The plan is computed in the planner's closed forms; the check integrates the linear
pendulum and the drive (ramp generator + first-order lag) numerically with scipy, so a
wrong closed form cannot agree with it by construction.
"""

import math

from antisway_ros.core.drive import Drive
from antisway_ros.core.planner import Hoist, PhasePlane
import numpy as np
import pytest
from scipy.integrate import solve_ivp


def integrate(levels, durations, final, accel, lag, state0, settle=12.0):
    """Integrate psi, phi, trolley x, ramp r, speed u through a command sequence."""
    commands = list(zip(levels, durations)) + [(final, settle)]
    y = np.array(state0, dtype=float)   # psi, phi, x, r, u

    def rhs(t, y, c):
        psi, phi, x, r, u = y
        gap = c - r
        dr = 0.0 if abs(gap) < 1e-12 else math.copysign(accel, gap)
        du = (r - u) / lag
        return [phi, u - psi, u, dr, du]

    def reached(t, y, c):
        return y[3] - c
    for c, tau in commands:
        if tau <= 0:
            continue
        reached.terminal = True
        sol = solve_ivp(rhs, (0, tau), y, args=(c,), events=reached, rtol=1e-11, atol=1e-12,
                        max_step=0.01)
        y = sol.y[:, -1]
        if sol.status == 1:  # the ramp reached the command: hold it there
            y[3] = c
            rest = tau - sol.t[-1]
            reached.terminal = False
            y = solve_ivp(lambda t, y: [y[1], y[4] - y[0], y[4], 0.0, (c - y[4]) / lag],
                          (0, rest), y, rtol=1e-11, atol=1e-12, max_step=0.01).y[:, -1]
    return y


@pytest.mark.parametrize('cable_m', [2.0, 10.0, 20.0])
def test_start_plan_ends_at_cruise_without_sway(cable_m):
    tau0 = math.sqrt(cable_m / 9.80665)
    accel, lag = 3.0 * tau0 / 1.0, 0.05 / tau0
    drive = PhasePlane(Drive(accel, math.inf, lag))
    rest = drive.switch(drive.state(0.0, 0.0, (0.0, 0.0, 0.0), 0.0), 1.0)
    plan = drive.two_switch_plan(rest, -1.0, 1.0)
    assert plan is not None
    psi, phi, _, _, u = integrate((1.0, -1.0), plan, 1.0, accel, lag, (0, 0, 0, 0, 0))
    assert u == pytest.approx(1.0, abs=1e-6)
    assert math.hypot(psi - 1.0, phi) < 1e-5      # at (1, 0): cruise, no sway


@pytest.mark.parametrize('cable_m', [2.0, 10.0, 20.0])
def test_braking_plan_stops_without_sway_after_the_predicted_travel(cable_m):
    tau0 = math.sqrt(cable_m / 9.80665)
    accel, lag = 3.0 * tau0, 0.05 / tau0
    drive = PhasePlane(Drive(accel, math.inf, lag))
    cruise = drive.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0)
    plan = drive.two_switch_plan(drive.switch(cruise, -1.0), 1.0, 0.0)
    assert plan is not None
    travel = drive.travel(cruise, (-1.0, 1.0), plan, 0.0)
    psi, phi, x, _, u = integrate((-1.0, 1.0), plan, 0.0, accel, lag, (1, 0, 0, 1, 1))
    assert abs(u) < 1e-6
    assert math.hypot(psi, phi) < 1e-5            # at rest, no sway
    assert x == pytest.approx(travel, abs=1e-5)


def test_ideal_drive_reproduces_the_closed_form_plans():
    ideal = PhasePlane(Drive(math.inf, math.inf, 0.0))
    rest = ideal.switch(ideal.state(0.0, 0.0, (0.0, 0.0, 0.0), 0.0), 1.0)
    assert ideal.two_switch_plan(rest, -1.0, 1.0) == pytest.approx(
        (math.acos(0.25), math.acos(0.875)))
    cruise = ideal.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0)
    braking = ideal.switch(cruise, -1.0)
    plan = ideal.two_switch_plan(braking, 1.0, 0.0)
    assert plan == pytest.approx((math.acos(0.875), math.acos(0.25)))
    assert ideal.travel(cruise, (-1.0, 1.0), plan) == pytest.approx(
        math.acos(0.25) - math.acos(0.875))


def test_best_final_switch_finds_the_instant_on_the_last_arc():
    # On the ideal last arc into (0, 0) at level +1 (circle of radius 1 about (1, 0)),
    # from the point at angle 270 deg the origin is a quarter turn away.
    ideal = PhasePlane(Drive(math.inf, math.inf, 0.0))
    s = ideal.state(1.0, -1.0, (1.0, 0.0, 1.0), 1.0)
    when, residual = ideal.best_final_switch(s, 0.0)
    assert when == pytest.approx(math.pi / 2, abs=1e-6)
    assert residual == pytest.approx(0.0, abs=1e-9)


def drive_corners(drive, state, level, tau):
    """Return 0, the ramp generator's corners within (0, tau) and tau (phase units)."""
    corners, t0 = [0.0], 0.0
    for piece, *_ in drive.pieces(state[0], state[1], level)[:-1]:
        t0 += piece
        if t0 < tau:
            corners.append(t0)
    return corners + [tau]


@pytest.mark.parametrize('drive', [Drive(3.0, math.inf, 0.05), Drive(1.5, math.inf, 1.0),
                                   Drive(3.0, 2.0, 0.3), Drive(2.0, math.inf, 0.5)])
def test_the_nonlinear_check_matches_an_independent_integration(drive):
    # nonlinear_miss integrates the full and the linear pendulum by RK4 (its settling
    # tail in longer steps); here scipy integrates both to 1e-11, the trolley's
    # acceleration from the drive's closed form, and the miss is formed the same way.
    k = 0.15  # sway scale: 0.15 rad per unit of phi (2 m/s on a 10 m cable)
    plane = PhasePlane(drive, 1.0, k)
    s = plane.switch(plane.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0), -1.0)
    plan = plane.two_switch_plan(s, 1.0, 0.0)
    assert plan is not None
    miss = plane.nonlinear_miss(s, (-1.0, 1.0), plan, 0.0)

    segments = [(-1.0, plan[0]), (1.0, plan[1])]
    settle = plane.settle_time(plane.run(s, (-1.0, 1.0), plan, 0.0))
    segments.append((0.0, settle))
    z = s.zc + drive.response(s.drive, s.level) + s.drive[2]
    theta = -k * z.imag
    y = [theta, k * (z.real - s.drive[2]) / math.cos(theta), theta, k * (z.real - s.drive[2])]
    state = s.drive
    for level, tau in segments:
        def accel(t, state=state, level=level):
            r, rate, vel = drive.advance(state, level, t)
            return rate if drive.lag == 0.0 else (r - vel) / drive.lag

        def rhs(t, v):
            a = accel(t)
            return [v[1], -k * a * math.cos(v[0]) - math.sin(v[0]), v[3], -k * a - v[2]]

        # Split at the ramp generator's corners, where the acceleration has kinks.
        corners = drive_corners(drive, state, level, tau)
        for a, b in zip(corners, corners[1:]):
            if b > a:
                y = solve_ivp(rhs, (a, b), y, rtol=1e-11, atol=1e-12).y[:, -1]
        state = drive.advance(state, level, tau)
    expected = complex((y[1] * math.cos(y[0]) - y[3]) / k, (y[2] - y[0]) / k) * \
        complex(math.cos(settle), math.sin(settle))
    assert abs(miss) > 1e-4  # a miss worth correcting at this sway
    assert abs(miss - expected) < 2e-3 * abs(miss)


@pytest.mark.parametrize('rate_mps, low_m', [(-1.0, 0.5), (1.0, 0.5), (-1.0, 8.5)],
                         ids=['hoisting', 'lowering', 'hoisting to the cable limit'])
def test_the_check_of_a_plan_while_hoisting_matches_the_variable_length_pendulum(
        rate_mps, low_m):
    # Issue 8: the braking planned one constant length while the hoist moved the load
    # (34-53 mm off, up to 51 mm sway).  Here scipy integrates, in metres and seconds,
    # L theta'' + 2 L' theta' + g sin(theta) = -a cos(theta) with L(t) = 10.5 m + rate t
    # (held at the cable's limits), against the linear pendulum of the plane's 10 m.
    g, length, v_level = 9.80665, 10.0, 2.0
    tau0 = math.sqrt(length / g)
    k = v_level / math.sqrt(g * length)
    drive = Drive(3.0, math.inf, 0.05)
    hoist = Hoist(10.5 / length, rate_mps * tau0 / length, low_m / length, 50.0 / length)
    plane = PhasePlane(drive, tau0, k, hoist)
    s = plane.switch(plane.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0), -1.0)
    plan = plane.two_switch_plan(s, 1.0, 0.0)
    miss = plane.nonlinear_miss(s, (-1.0, 1.0), plan, 0.0)

    def cable(t):
        value = 10.5 + rate_mps * t
        if rate_mps < 0.0 and value <= low_m:
            return low_m, 0.0
        return value, rate_mps

    settle = plane.settle_time(plane.run(s, (-1.0, 1.0), plan, 0.0))
    z = s.zc + drive.response(s.drive, s.level) + s.drive[2]
    theta = -k * z.imag
    dpsi = z.real - s.drive[2]    # the load's velocity relative to the trolley's, v_level
    y = [theta, v_level * dpsi / (10.5 * math.cos(theta)), theta, v_level * dpsi / length]
    state, start = s.drive, 0.0
    for level, tau in [(-1.0, plan[0]), (1.0, plan[1]), (0.0, settle)]:
        def rhs(t, v, state=state, level=level, start=start):
            r, rate, vel = drive.advance(state, level, t / tau0 - start)
            a = (r - vel) / drive.lag * v_level / tau0      # m/s^2
            big, big_rate = cable(t)
            return [v[1], (-a * math.cos(v[0]) - g * math.sin(v[0]) - 2.0 * big_rate * v[1])
                    / big, v[3], (-a - g * v[2]) / length]

        corners = drive_corners(drive, state, level, tau)
        # Split at the drive's corners and where the cable reaches its limit.
        limit = (low_m - 10.5) / rate_mps / tau0
        times = sorted([start + c for c in corners]
                       + ([limit] if start < limit < start + tau else []))
        for a, b in zip(times, times[1:]):
            y = solve_ivp(rhs, (a * tau0, b * tau0), y, rtol=1e-11, atol=1e-12).y[:, -1]
        state, start = drive.advance(state, level, tau), start + tau
    big, _ = cable(start * tau0)
    expected = complex((big * y[1] * math.cos(y[0]) - length * y[3]) / v_level,
                       (y[2] - y[0]) / k) * complex(math.cos(settle), math.sin(settle))
    still = PhasePlane(drive, tau0, k).nonlinear_miss(s, (-1.0, 1.0), plan, 0.0)
    assert abs(miss - still) > 0.03   # the hoist is worth planning for (6 cm and more)
    assert abs(miss - expected) < 2e-3 * abs(miss)


def test_the_nonlinear_check_of_a_slow_drive_does_not_step_through_its_whole_tail(
        monkeypatch):
    # Eight lags of a 1 s lag are 8 tau0 here: 80 RK4 steps of 0.1 tau0, three drive
    # evaluations each, made the check's cost grow with the drive's settling time.
    drive = Drive(1.5, math.inf, 1.0)
    plane = PhasePlane(drive, 1.0, 0.15)
    s = plane.switch(plane.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0), -1.0)
    plan = plane.two_switch_plan(s, 1.0, 0.0)
    calls = [0]
    original = Drive.advance

    def counted(self, *args):
        calls[0] += 1
        return original(self, *args)

    monkeypatch.setattr(Drive, 'advance', counted)
    plane.nonlinear_miss(s, (-1.0, 1.0), plan, 0.0)
    # Three evaluations per step: the arcs' 0.1 tau0 steps and the tail's 0.35 tau0.
    assert calls[0] <= 3 * (sum(plan) / 0.1 + 8.0 / 0.35 + 12)
    assert calls[0] < 0.6 * 3 * (sum(plan) + 8.0) / 0.1
