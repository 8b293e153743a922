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
The drive's closed forms against numerical integration and the S-curve's known times.

The ramp generator's plan is checked by its properties (limits, arrival at rest) and
by the textbook minimum times of a rest-to-rest change; the lag, travel, deficit and
pendulum response are integrated numerically along that plan with scipy's DOP853.
"""

import cmath
import math
import random

from antisway_ros.core.drive import Drive, DriveModel
from antisway_ros.core.errors import ParameterError
import numpy as np
import pytest
from scipy.integrate import solve_ivp

INF = math.inf

# accel, jerk, lag, (ref, rate, vel), command, duration
CASES = [
    (3.0, INF, 0.05, (0.0, 0.0, 0.0), 1.0, 0.1),      # linear ramp still running
    (3.0, INF, 0.05, (0.0, 0.0, 0.0), 1.0, 0.6),      # ramp done half way
    (2.0, INF, 0.3, (0.5, 0.0, 0.2), -1.0, 2.0),      # reversal, speed behind the ramp
    (INF, INF, 0.2, (1.0, 0.0, 0.4), -1.0, 0.7),      # no ramp, lag only
    (3.0, 2.0, 0.05, (0.0, 0.0, 0.0), 1.0, 0.4),      # S-curve, triangular acceleration
    (3.0, 20.0, 0.05, (0.0, 0.0, 0.0), 1.0, 0.4),     # S-curve reaching the limit
    (2.0, 5.0, 0.3, (0.5, 1.0, 0.2), -1.0, 2.0),      # S-curve reversal from mid-ramp
    (3.0, 2.0, 0.0, (0.2, -1.5, 0.2), -0.1, 0.3),     # momentum past the command first
    (INF, 4.0, 0.1, (0.3, 2.0, 0.1), 1.0, 0.5),       # jerk limit only
    (1.0, 50.0, 0.1, (0.7, 0.3, 0.9), 0.7, 0.4),      # at the command, still accelerating
    (1.0, INF, 0.2, (1.0 - 5e-10, 0.0, 0.5), 1.0, 0.1),  # a tiny ramp left: the series
    (1.0, 3.0, 0.2, (1.0 - 5e-10, 0.0, 0.5), 1.0, 0.1),  # the same on an S-curve
]


def ramp_at(pieces, t):
    """Return (r, r') of a ramp plan at time t."""
    start = 0.0
    for tau, r0, a0, jerk in pieces:
        if t < start + tau or math.isinf(tau):
            u = t - start
            return r0 + a0 * u + 0.5 * jerk * u * u, a0 + jerk * u
        start += tau
    raise AssertionError('unreachable')


def integrate(drive, state, command, until, omega=1.0):
    """
    Integrate V, x, the pendulum response and the deficit along the plan to ``until``.

    Returns [V, travel, Re I, Im I, integral of (command - V)].
    """
    pieces = drive.pieces(state[0], state[1], command)
    lag = drive.lag

    def rhs(t, y):
        r, rate = ramp_at(pieces, t)
        vdot = rate if lag == 0.0 else (r - y[0]) / lag
        return [vdot, y[0], vdot * math.cos(omega * t), vdot * math.sin(omega * t),
                command - y[0]]

    y = np.array([state[2] if lag > 0.0 else state[0], 0.0, 0.0, 0.0, 0.0])
    if math.isinf(drive.accel) and math.isinf(drive.jerk) and lag == 0.0:
        # No ramp and no lag: the speed jumps, and the jump is an impulse of V', whole.
        y[0] = command
        y[2] += command - state[0]
    knots, start = [0.0], 0.0
    for tau, *_ in pieces[:-1]:
        start += tau
        knots.append(start)
    knots = [k for k in knots if k < until] + [until]
    for a, b in zip(knots, knots[1:]):
        if b > a:
            y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-14).y[:, -1]
    return y


def long_enough(drive, state, command):
    return drive.ramp_time(state[0], state[1], command) + 40.0 * drive.lag + 1e-3


@pytest.mark.parametrize('accel, jerk, lag, state, command, duration', CASES)
def test_advance_and_travel_match_the_integrated_drive(accel, jerk, lag, state, command,
                                                       duration):
    drive = Drive(accel, jerk, lag)
    (r, rate, v), travel = drive.advance_with_travel(state, command, duration)
    y = integrate(drive, state, command, duration)
    assert v == pytest.approx(y[0], abs=1e-10)
    assert travel == pytest.approx(y[1], abs=1e-10)
    assert (r, rate) == pytest.approx(ramp_at(drive.pieces(*state[:2], command), duration),
                                      abs=1e-12)


@pytest.mark.parametrize('accel, jerk, lag, state, command, duration', CASES)
def test_deficit_is_the_travel_still_owed(accel, jerk, lag, state, command, duration):
    drive = Drive(accel, jerk, lag)
    y = integrate(drive, state, command, long_enough(drive, state, command))
    assert drive.deficit(state, command) == pytest.approx(y[4], abs=1e-9)


@pytest.mark.parametrize('omega', [1.0, 0.37, 4.5])
@pytest.mark.parametrize('accel, jerk, lag, state, command, duration', CASES)
def test_response_is_the_integrated_pendulum_response(accel, jerk, lag, state, command,
                                                      duration, omega):
    drive = Drive(accel, jerk, lag)
    y = integrate(drive, state, command, long_enough(drive, state, command), omega)
    assert cmath.isclose(drive.response(state, command, omega), complex(y[2], y[3]),
                         abs_tol=1e-9)


@pytest.mark.parametrize('accel, jerk, lag, state, command, duration', CASES)
def test_the_ramp_plan_honours_the_limits_and_arrives_at_rest(accel, jerk, lag, state,
                                                              command, duration):
    pieces = Drive(accel, jerk, lag).pieces(state[0], state[1], command)
    if math.isinf(accel) and math.isinf(jerk):
        assert pieces == [(math.inf, command, 0.0, 0.0)]  # no ramp: the output jumps
        return
    r, rate = state[0], min(max(state[1], -accel), accel)
    for tau, r0, a0, j in pieces[:-1]:
        if not math.isinf(jerk):
            assert a0 == pytest.approx(rate, abs=1e-12)  # the rate is continuous
            assert abs(j) in (0.0, pytest.approx(jerk))  # bang-zero-bang jerk
        assert r0 == pytest.approx(r, abs=1e-12)
        assert abs(a0) <= accel + 1e-12 and abs(a0 + j * tau) <= accel + 1e-12
        r, rate = r0 + a0 * tau + 0.5 * j * tau * tau, a0 + j * tau
    assert r == pytest.approx(command, abs=1e-12)
    if not math.isinf(jerk):
        assert rate == pytest.approx(0.0, abs=1e-12)  # arrives without acceleration
    assert pieces[-1] == (math.inf, command, 0.0, 0.0)


@pytest.mark.parametrize('accel, jerk, gap, expected', [
    # Rest to rest: a linear ramp takes gap/a; an S-curve gap/a + a/j when it reaches
    # the limit (gap >= a^2/j), else a triangle of 2 sqrt(gap/j).
    (3.0, INF, 1.0, 1.0 / 3.0),
    (3.0, 20.0, 1.0, 1.0 / 3.0 + 3.0 / 20.0),
    (3.0, 2.0, 1.0, 2.0 * math.sqrt(0.5)),
    (0.1, 2.0, 2.0, 2.0 / 0.1 + 0.1 / 2.0),
    (INF, 8.0, 0.5, 2.0 * math.sqrt(0.5 / 8.0)),
])
def test_rest_to_rest_change_takes_the_textbook_time(accel, jerk, gap, expected):
    assert Drive(accel, jerk, 0.0).ramp_time(0.3, 0.0, 0.3 + gap) == pytest.approx(expected)
    assert Drive(accel, jerk, 0.0).ramp_time(0.3, 0.0, 0.3 - gap) == pytest.approx(expected)


def test_a_held_command_is_reached_and_kept():
    drive = Drive(2.0, 5.0, 0.1)
    state = drive.advance((0.0, 0.0, 0.0), 1.0, 30.0)
    assert state == pytest.approx((1.0, 0.0, 1.0), abs=1e-12)
    assert drive.deficit(state, 1.0) == pytest.approx(0.0, abs=1e-12)
    assert abs(drive.response(state, 1.0)) < 1e-12


def test_scaled_units_are_the_same_motion():
    # One model in m, s and in units of 2 m/s and 0.5 s: the same ramp, scaled.
    model = DriveModel(lag_s=0.1, accel_limit_mps2=3.0, jerk_limit_mps3=10.0)
    si, scaled = model.dynamics(), model.scaled(0.5, 2.0)
    t_si = si.ramp_time(0.0, 0.0, 1.0)
    assert scaled.ramp_time(0.0, 0.0, 0.5) == pytest.approx(t_si / 0.5)
    assert scaled.travel((0.0, 0.0, 0.0), 0.5, 2.0) == pytest.approx(
        si.travel((0.0, 0.0, 0.0), 1.0, 1.0) / (2.0 * 0.5))


@pytest.mark.parametrize('kwargs, field', [
    ({'lag_s': -0.1}, 'lag_s'),
    ({'lag_s': math.nan}, 'lag_s'),
    ({'lag_s': math.inf}, 'lag_s'),
    ({'accel_limit_mps2': 0.0}, 'accel_limit_mps2'),
    ({'accel_limit_mps2': math.nan}, 'accel_limit_mps2'),
    ({'jerk_limit_mps3': 0.0}, 'jerk_limit_mps3'),
    ({'jerk_limit_mps3': -5.0}, 'jerk_limit_mps3'),
    ({'jerk_limit_mps3': math.nan}, 'jerk_limit_mps3'),
    ({'velocity_limit_mps': -1.0}, 'velocity_limit_mps'),
    ({'velocity_limit_mps': math.nan}, 'velocity_limit_mps'),
])
def test_drive_model_errors_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        DriveModel(**kwargs)


def test_advance_is_advance_with_travel_without_the_travel_bit_for_bit():
    # advance() has its own loop (the planner's hot path); it must be the same state.
    rng = random.Random(8)
    for drive in (Drive(3.0, math.inf, 0.05), Drive(2.0, 5.0, 0.1), Drive(4.0, 3.0, 0.0),
                  Drive(math.inf, math.inf, 0.2), Drive(1.5, 2.0, 0.3)):
        for _ in range(300):
            accel = drive.accel if math.isfinite(drive.accel) else 1.0
            state = (rng.uniform(-1.5, 1.5), rng.uniform(-accel, accel) if
                     math.isfinite(drive.jerk) else 0.0, rng.uniform(-1.5, 1.5))
            command = rng.choice((-1.0, 0.0, 1.0, rng.uniform(-1.0, 1.0)))
            duration = rng.choice((0.0, -0.1, rng.uniform(0.0, 0.05), rng.uniform(0.0, 3.0)))
            assert drive.advance(state, command, duration) == \
                drive.advance_with_travel(state, command, duration)[0]
