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
The rest-to-rest minimum time on the real drive, against independent expectations.

Expected values come from closed forms (THEORY section 7's inequality, the ideal
drive's whole-period and braking moves), from the phase-plane LP of
:mod:`antisway_ros.core.minimum_time`, and from integrating the planned ramp output
through the lag and the pendulum here with scipy's DOP853, written from the
equations of THEORY sections 1 and 7 and nothing of the planner's matrices.
"""

import math

from antisway_ros.core.errors import ParameterError
from antisway_ros.core.minimum_time import minimum_time
from antisway_ros.core.model import G_STANDARD, natural_time
from antisway_ros.core.rest_to_rest import (
    hook_and_load, InitialState, minimum_time_move, PendulumBlock, rest_to_rest_lower_bound,
    single_pendulum, velocity_bound_lower_time)
import numpy as np
import pytest
from scipy.integrate import solve_ivp

IDEAL = {'accel_limit_mps2': math.inf, 'lag_s': 0.0}


def inequality_gap(horizon, distance, v_max, cable_length):
    """THEORY section 7: T - |D| / Vmax - 2 |sin(omega0 T / 2)| / omega0 (>= 0 if possible)."""
    omega = math.sqrt(G_STANDARD / cable_length)
    return horizon - abs(distance) / v_max - 2.0 * abs(math.sin(0.5 * omega * horizon)) / omega


def single_pendulum_rhs(cable_length):
    """L theta'' + g theta = -x'' (THEORY section 1)."""
    def rhs(angles, rates, accel):
        return np.array([-(G_STANDARD * angles[0] + accel) / cable_length])
    return rhs


def hook_and_load_rhs(l1, l2, mu):
    """THEORY section 7's two equations, solved for the angular accelerations."""
    mass = np.array([[(1.0 + mu) * l1, mu * l2], [l1, l2]])

    def rhs(angles, rates, accel):
        force = np.array([-(1.0 + mu) * (G_STANDARD * angles[0] + accel),
                          -(G_STANDARD * angles[1] + accel)])
        return np.linalg.solve(mass, force)
    return rhs


def ramp_piece(plan, k):
    """Return (r(tau), dr/dtau(tau)) on step k from the knot values alone."""
    t, r, ar = plan.knot_times_s, plan.ramp_output_mps, plan.ramp_rate_mps2
    h = t[k + 1] - t[k]
    if plan.input_kind == 'jerk_mps3':
        jerk = (ar[k + 1] - ar[k]) / h
        return (lambda s: r[k] + ar[k] * s + 0.5 * jerk * s * s, lambda s: ar[k] + jerk * s)
    if plan.input_kind == 'accel_mps2':
        slope = (r[k + 1] - r[k]) / h
        return (lambda s: r[k] + slope * s, lambda s: slope)
    return (lambda s: r[k], lambda s: 0.0)


def simulate(plan, rhs, lag, v0=0.0, x0=0.0, angles0=(0.0,), rates0=(0.0,)):
    """
    Integrate trolley and pendulum under the plan's ramp output, step by step.

    State (V, x, angles, rates); ``T V' = r - V`` (V = r without a lag, its jumps
    kicking the angular rates by the pendulum's response to an impulse of x'').
    Returns the knot states just after each knot, shape (K + 1, 2 + 2 m).
    """
    m = len(angles0)
    y = np.concatenate([[v0, x0], angles0, rates0]).astype(float)
    # An impulse dV in x'' changes the rates by rhs's response to it (rhs is linear).
    kick = rhs(np.zeros(m), np.zeros(m), 1.0) - rhs(np.zeros(m), np.zeros(m), 0.0)

    def jump_to(z, velocity):
        if lag == 0.0:
            z[2 + m:] += kick * (velocity - z[0])
            z[0] = velocity
        return z

    t = plan.knot_times_s
    out = []
    for k in range(len(t) - 1):
        r_of, dr_of = ramp_piece(plan, k)
        y = jump_to(y, r_of(0.0))
        out.append(y.copy())

        def f(s, z):
            accel = (r_of(s) - z[0]) / lag if lag > 0.0 else dr_of(s)
            return np.concatenate([[accel, z[0]], z[2 + m:], rhs(z[2:2 + m], z[2 + m:], accel)])
        sol = solve_ivp(f, (0.0, t[k + 1] - t[k]), y, method='DOP853', rtol=1e-11, atol=1e-13)
        y = sol.y[:, -1]
    out.append(jump_to(y, 0.0))  # at rest after T
    return np.array(out)


def amplitude(states, cable_length):
    omega = math.sqrt(G_STANDARD / cable_length)
    return np.hypot(cable_length * states[:, 2], cable_length * states[:, 3] / omega)


def assert_drive_limits(plan, v_max, accel, jerk):
    """Check the ramp output's limits on the knot values and between them."""
    r, ar, t = plan.ramp_output_mps, plan.ramp_rate_mps2, plan.knot_times_s
    assert np.max(np.abs(r)) <= v_max * (1.0 + 1e-6)
    samples = np.linspace(0.0, plan.time_s, 501)
    assert np.max(np.abs(plan.ramp_output_at(samples))) <= v_max * (1.0 + 1e-6) + \
        (jerk * plan.step_s ** 2 / 8.0 if math.isfinite(jerk) else 0.0)
    if plan.input_kind == 'jerk_mps3':
        assert np.max(np.abs(ar)) <= accel * (1.0 + 1e-6)
        assert np.max(np.abs(np.diff(ar) / np.diff(t))) <= jerk * (1.0 + 1e-6)
    elif plan.input_kind == 'accel_mps2':
        assert np.max(np.abs(np.diff(r) / np.diff(t))) <= accel * (1.0 + 1e-6)


# --------------------------------------------------------------------------------------
# THEORY section 7's inequality


@pytest.mark.parametrize('distance, cable_length', [(1.0, 2.0), (3.0, 10.0), (8.0, 5.0),
                                                    (-20.0, 20.0), (50.0, 10.0)])
def test_velocity_bound_lower_time_is_the_least_root_of_the_inequality(distance, cable_length):
    bound = velocity_bound_lower_time(distance, 1.0, cable_length)
    assert abs(inequality_gap(bound, distance, 1.0, cable_length)) < 1e-8
    below = np.linspace(abs(distance), bound - 1e-6, 2000)
    assert all(inequality_gap(t, distance, 1.0, cable_length) < 0.0 for t in below)


def test_the_drive_bound_adds_the_ramps_travel_to_the_inequality():
    # A long move on a ramp drive gives up Vmax^2 / a of travel to its two ramps.
    distance, cable = 50.0, 10.0
    ideal = velocity_bound_lower_time(distance, 1.0, cable)
    ramp = rest_to_rest_lower_bound(distance, 1.0, single_pendulum(cable),
                                    accel_limit_mps2=3.0, lag_s=0.05)
    assert ramp >= distance / 1.0 + 1.0 / 3.0
    assert ideal + 0.25 / 3.0 <= ramp <= ideal + 1.0 / 3.0 + 1e-9


# --------------------------------------------------------------------------------------
# Ideal drive (no ramp, no lag): closed forms


@pytest.mark.parametrize('periods, cable_length', [(1, 10.0), (3, 2.0)])
def test_a_move_of_whole_periods_takes_distance_over_vmax(periods, cable_length):
    # A velocity step D / Vmax long leaves no sway when it lasts whole periods, and no
    # motion with |V| <= Vmax covers D sooner: T* = D / Vmax exactly.
    v_max = 1.0
    distance = periods * 2.0 * math.pi * natural_time(cable_length) * v_max
    plan = minimum_time_move(distance, v_max, single_pendulum(cable_length), **IDEAL)
    assert plan.time_s == pytest.approx(distance / v_max, rel=1e-12)
    assert plan.bracket == pytest.approx((distance / v_max, distance / v_max), rel=1e-12)
    np.testing.assert_allclose(plan.trolley_velocity_mps[:-1], v_max, rtol=1e-9)


@pytest.mark.parametrize('distance, cable_length', [(1.0, 5.0), (3.0, 10.0), (8.0, 2.0)])
def test_ideal_drive_rest_to_rest_satisfies_the_inequality(distance, cable_length):
    plan = minimum_time_move(distance, 1.0, single_pendulum(cable_length), **IDEAL)
    assert inequality_gap(plan.time_s, distance, 1.0, cable_length) >= -1e-9
    lower, upper = plan.bracket
    assert lower == pytest.approx(velocity_bound_lower_time(distance, 1.0, cable_length))
    assert lower <= upper


def test_ideal_drive_braking_matches_the_phase_plane_lp():
    # From cruise at Vmax without sway, braking to rest is the phase-plane problem
    # (1, 0) -> (0, 0) (THEORY section 4, the start problem mirrored in time): arcs
    # u = -1, +1 of acos(7/8) and acos(1/4), travel (acos(1/4) - acos(7/8)) Vmax tau0.
    # Fixing exactly that travel keeps the same minimum time.
    cable, v_max = 10.0, 1.0
    tau0 = natural_time(cable)
    exact = (math.acos(0.25) + math.acos(7.0 / 8.0)) * tau0
    assert minimum_time(1.0, 0.0, 'braking') * tau0 == pytest.approx(exact, rel=1e-4)
    travel = (math.acos(0.25) - math.acos(7.0 / 8.0)) * v_max * tau0
    step = 0.01
    plan = minimum_time_move(travel, v_max, single_pendulum(cable), **IDEAL,
                             initial=InitialState(trolley_velocity_mps=v_max), step_s=step,
                             time_tol_s=1e-3)
    # The grid has two switch times (T and the arc's end) for three end conditions:
    # a switch inside a step costs up to about a step (measured: 1.3 steps).
    assert plan.lower_bound_s <= exact <= plan.time_s <= exact + 2.0 * step


def test_ideal_drive_plan_is_feasible():
    cable = 5.0
    plan = minimum_time_move(3.0, 1.0, single_pendulum(cable), **IDEAL)
    states = simulate(plan, single_pendulum_rhs(cable), lag=0.0)
    assert states[-1, 1] == pytest.approx(3.0, abs=1e-6)
    assert amplitude(states[-1:], cable)[0] < 1e-6
    assert np.max(np.abs(plan.ramp_output_mps)) <= 1.0 + 1e-9


# --------------------------------------------------------------------------------------
# Ramp drive


def test_ramp_drive_is_slower_and_converges_to_the_ideal_drive():
    cable, distance = 5.0, 8.0
    ideal = minimum_time_move(distance, 1.0, single_pendulum(cable), **IDEAL).time_s
    times = [minimum_time_move(distance, 1.0, single_pendulum(cable), accel_limit_mps2=a,
                               lag_s=0.0).time_s for a in (3.0, 30.0, 300.0)]
    tol = 0.01  # the bisection's width
    assert times[0] >= times[1] - tol >= times[2] - 2.0 * tol >= ideal - 3.0 * tol
    assert times[2] == pytest.approx(ideal, abs=0.05)


def test_long_move_costs_about_ramp_and_lag_over_the_inequality():
    # THEORY section 7: about Vmax / a + lag above the inequality.  The ramps give up
    # Vmax^2 / a of travel (a lower bound of the excess, less what they do for the
    # sway); the lag and the grid add at most a lag and two steps.
    distance, cable, v_max, accel, lag = 50.0, 10.0, 1.0, 3.0, 0.05
    plan = minimum_time_move(distance, v_max, single_pendulum(cable), accel_limit_mps2=accel,
                             lag_s=lag)
    excess = plan.time_s - velocity_bound_lower_time(distance, v_max, cable)
    assert 0.75 * v_max / accel <= excess <= v_max / accel + lag + 2.0 * plan.step_s


DRIVES = [
    pytest.param({}, 8.0, 10.0, InitialState(), id='default-drive'),
    pytest.param({'jerk_limit_mps3': 10.0}, 3.0, 5.0, InitialState(), id='jerk-limited'),
    pytest.param({'lag_s': 0.0}, -5.0, 2.0, InitialState(), id='ramp-no-lag-backwards'),
    pytest.param({'accel_limit_mps2': math.inf, 'lag_s': 0.2}, 4.0, 10.0, InitialState(),
                 id='lag-only'),
    pytest.param({'lag_s': 0.1}, 25.0, 5.0, InitialState(), id='long-with-cruise'),
    pytest.param({}, 6.0, 10.0,
                 InitialState(trolley_position_m=2.0, trolley_velocity_mps=0.6,
                              ramp_output_mps=0.7, pendulum_state=(0.03, -0.02)),
                 id='replan-mid-move'),
    pytest.param({'jerk_limit_mps3': 8.0}, 2.0, 5.0,
                 InitialState(trolley_velocity_mps=-0.3, ramp_output_mps=-0.2,
                              ramp_rate_mps2=1.5, pendulum_state=(-0.02, 0.01)),
                 id='jerk-replan'),
]


@pytest.mark.parametrize('drive, distance, cable, initial', DRIVES)
def test_plan_is_feasible_in_an_independent_simulation(drive, distance, cable, initial):
    v_max = 1.0
    accel = drive.get('accel_limit_mps2', 3.0)
    jerk = drive.get('jerk_limit_mps3', math.inf)
    lag = drive.get('lag_s', 0.05)
    plan = minimum_time_move(distance, v_max, single_pendulum(cable), initial=initial,
                             **drive)
    v0 = initial.trolley_velocity_mps
    angles0 = initial.pendulum_state[:1] or (0.0,)
    rates0 = initial.pendulum_state[1:] or (0.0,)
    states = simulate(plan, single_pendulum_rhs(cable), lag, v0, initial.trolley_position_m,
                      angles0, rates0)
    target = initial.trolley_position_m + distance
    # Rest at the target: position and velocity to 1e-6, sway to 1e-6 m.
    assert states[-1, 1] == pytest.approx(target, abs=1e-6)
    assert abs(states[-1, 0]) < 1e-6
    assert amplitude(states[-1:], cable)[0] < 1e-6
    # The plan's own profile is the simulated one.
    np.testing.assert_allclose(plan.trolley_position_m, states[:, 1], atol=1e-6)
    np.testing.assert_allclose(plan.trolley_velocity_mps, states[:, 0], atol=1e-6)
    np.testing.assert_allclose(plan.sway_m, cable * states[:, 2], atol=1e-6)
    assert_drive_limits(plan, v_max, accel, jerk)
    lower, upper = plan.bracket
    assert lower <= upper == plan.time_s


def test_plan_evaluates_the_profile_between_knots():
    plan = minimum_time_move(3.0, 1.0, single_pendulum(5.0), jerk_limit_mps3=10.0)
    t = plan.knot_times_s
    mid = 0.5 * (t[:-1] + t[1:])
    expected = np.array([ramp_piece(plan, k)[0](mid[k] - t[k]) for k in range(len(mid))])
    np.testing.assert_allclose(plan.ramp_output_at(mid), expected, atol=1e-9)
    np.testing.assert_allclose(plan.ramp_output_at(t), plan.ramp_output_mps, atol=1e-9)
    np.testing.assert_allclose(plan.velocity_at(t), plan.trolley_velocity_mps, atol=1e-9)
    np.testing.assert_allclose(plan.position_at(t), plan.trolley_position_m, atol=1e-9)
    assert plan.ramp_output_at(plan.time_s + 1.0) == 0.0
    assert plan.velocity_at(-1.0) == 0.0
    assert plan.position_at(plan.time_s + 5.0) == pytest.approx(3.0, abs=1e-6)


def test_a_move_at_its_target_takes_no_time():
    plan = minimum_time_move(0.0, 1.0, single_pendulum(5.0))
    assert plan.time_s == 0.0 and plan.bracket == (0.0, 0.0)
    assert plan.ramp_output_at(0.3) == 0.0


def test_cruise_loses_nothing_against_a_uniform_grid():
    # The cruise restricts the plan (steady drive in the middle); a uniform grid over
    # the whole horizon does not.  Both are bisected to 0.01 s.
    kwargs = {'distance_m': 20.0, 'v_max_mps': 1.0, 'pendulum': single_pendulum(5.0)}
    with_cruise = minimum_time_move(**kwargs)
    uniform = minimum_time_move(**kwargs, cruise=False)
    assert with_cruise.cruise_s > 5.0 and uniform.cruise_s == 0.0
    assert with_cruise.time_s == pytest.approx(uniform.time_s, abs=0.02)


def test_warm_start_finds_the_same_time_with_fewer_lps():
    kwargs = {'distance_m': 12.0, 'v_max_mps': 1.0, 'pendulum': single_pendulum(8.0)}
    cold = minimum_time_move(**kwargs)
    warm = minimum_time_move(**kwargs, horizon_hint_s=cold.time_s)
    assert warm.time_s == pytest.approx(cold.time_s, abs=0.01)
    assert warm.lp_solves < cold.lp_solves


# --------------------------------------------------------------------------------------
# Sway and rail limits


def test_sway_limit_is_honoured_and_costs_time():
    cable, distance, limit = 5.0, 2.0, 0.2
    free = minimum_time_move(distance, 1.0, single_pendulum(cable))
    assert np.max(free.sway_amplitude_m) > 2.0 * limit
    limited = minimum_time_move(distance, 1.0, single_pendulum(cable), max_sway_m=limit)
    assert limited.time_s >= free.time_s
    states = simulate(limited, single_pendulum_rhs(cable), 0.05)
    assert np.max(amplitude(states, cable)) <= limit * (1.0 + 1e-5)
    assert states[-1, 1] == pytest.approx(distance, abs=1e-6)
    # Between the knots the amplitude is not constrained; it moves little in a step.
    fine = np.linspace(0.0, limited.time_s, 1001)
    assert np.max(np.abs(limited.sway_at(fine))) <= 1.02 * limit


def test_sway_limit_on_an_ideal_drive_holds_on_both_sides_of_each_jump():
    cable, limit = 5.0, 0.3
    plan = minimum_time_move(2.0, 1.0, single_pendulum(cable), max_sway_m=limit, **IDEAL)
    # On an ideal drive the amplitude is constant on each step (a pure rotation).
    states = simulate(plan, single_pendulum_rhs(cable), 0.0)
    assert np.max(amplitude(states, cable)) <= limit * (1.0 + 1e-5)
    assert np.max(plan.sway_amplitude_m) <= limit * (1.0 + 1e-6)


def test_too_small_a_sway_limit_is_refused():
    with pytest.raises(ParameterError, match='max_sway_m'):
        minimum_time_move(5.0, 1.0, single_pendulum(10.0), max_sway_m=1e-3)
    swaying = InitialState(pendulum_state=(0.02, 0.0))  # amplitude 0.1 m at L = 5 m
    with pytest.raises(ParameterError, match='max_sway_m .* initial sway amplitude'):
        minimum_time_move(5.0, 1.0, single_pendulum(5.0), max_sway_m=0.1, initial=swaying)


def test_rail_limits_are_honoured():
    # Braking from cruise on an ideal drive: the fastest way reverses at once (THEORY
    # section 4's braking arcs), 0.5 tau0 behind the start; a rail end 0.2 m behind
    # forbids that.
    cable = 10.0
    tau0 = natural_time(cable)
    travel = (math.acos(0.25) - math.acos(7.0 / 8.0)) * tau0
    cruising = InitialState(trolley_velocity_mps=1.0)
    free = minimum_time_move(travel, 1.0, single_pendulum(cable), initial=cruising, **IDEAL)
    assert np.min(free.trolley_position_m) < -0.4
    plan = minimum_time_move(travel, 1.0, single_pendulum(cable), initial=cruising,
                             rail_min_m=-0.2, rail_max_m=2.0, **IDEAL)
    states = simulate(plan, single_pendulum_rhs(cable), 0.0, v0=1.0)
    # V is constant on each step, so x between knots lies between its knot values.
    assert np.min(states[:, 1]) >= -0.2 - 1e-6 and np.max(states[:, 1]) <= 2.0
    assert states[-1, 1] == pytest.approx(travel, abs=1e-6)
    assert amplitude(states[-1:], cable)[0] < 1e-6
    assert plan.time_s > free.time_s


def test_an_unreachable_rest_is_reported():
    # Running into the rail's end at Vmax, the ramp needs Vmax^2 / (2 a) more rail.
    initial = InitialState(trolley_velocity_mps=-1.0, ramp_output_mps=-1.0)
    with pytest.raises(ParameterError, match='rail'):
        minimum_time_move(1.0, 1.0, single_pendulum(5.0), initial=initial, rail_min_m=0.0,
                          rail_max_m=10.0)


# --------------------------------------------------------------------------------------
# Hook and load


def test_hook_and_load_modes_solve_the_frequency_equation():
    l1, l2, mu = 10.0, 1.5, 5.0
    block = hook_and_load(l1, l2, mu)
    omega = block.mode_frequencies_radps
    # m1 L1 L2 w^4 - (m1 + m2) g (L1 + L2) w^2 + (m1 + m2) g^2 = 0, per unit m1.
    for w in omega:
        residual = l1 * l2 * w ** 4 - (1 + mu) * G_STANDARD * (l1 + l2) * w ** 2 \
            + (1 + mu) * G_STANDARD ** 2
        assert abs(residual) < 1e-9 * (1 + mu) * G_STANDARD ** 2
    np.testing.assert_allclose(omega, [0.932, 6.65], atol=5e-3)


def test_hook_and_load_plan_is_feasible():
    l1, l2, mu = 10.0, 1.5, 5.0
    plan = minimum_time_move(4.0, 1.0, hook_and_load(l1, l2, mu))
    states = simulate(plan, hook_and_load_rhs(l1, l2, mu), 0.05, angles0=(0.0, 0.0),
                      rates0=(0.0, 0.0))
    assert states[-1, 1] == pytest.approx(4.0, abs=1e-6)
    assert np.max(np.abs(states[-1, 2:])) < 1e-6
    np.testing.assert_allclose(plan.sway_m, l1 * states[:, 2] + l2 * states[:, 3], atol=1e-6)
    assert plan.lower_bound_s <= plan.time_s


def test_one_instant_of_a_hook_and_load_plan_costs_one_matrix_exponential(monkeypatch):
    # A control step asks the position and every row of the pendulum state at one
    # instant; each used to be its own exponential (25 ms a step under load).
    plan = minimum_time_move(4.0, 1.0, hook_and_load(10.0, 1.5, 5.0))
    chain = type(plan._chain)
    calls = []
    original = chain.step_maps
    monkeypatch.setattr(chain, 'step_maps',
                        lambda self, d: calls.append(len(d)) or original(self, d))
    u = 0.37 * plan.time_s
    z = plan.pendulum_state_at(u)
    x = plan.position_at(u)
    assert calls == [1]
    plan.ramp_output_at(u + 0.01)
    assert calls == [1, 1]
    # Nothing stale: the same instants asked as an array (another key, computed anew).
    u2 = 0.81 * plan.time_s
    both = plan.position_at(np.array([u, u2]))
    assert both.tolist() == pytest.approx([x, plan.position_at(u2)], rel=1e-12, abs=1e-12)
    assert plan.position_at(u) == x
    rows = plan.pendulum_state_at(u)
    assert rows.tolist() == z.tolist()


# --------------------------------------------------------------------------------------
# Bad input


BASE = {'distance_m': 3.0, 'v_max_mps': 1.0}


@pytest.mark.parametrize('kwargs, field', [
    ({'distance_m': math.nan}, 'distance_m'),
    ({'distance_m': math.inf}, 'distance_m'),
    ({'distance_m': 'far'}, 'distance_m'),
    ({'distance_m': 2e4}, 'distance_m'),
    ({'v_max_mps': 0.0}, 'v_max_mps'),
    ({'v_max_mps': -1.0}, 'v_max_mps'),
    ({'v_max_mps': math.inf}, 'v_max_mps'),
    ({'accel_limit_mps2': 0.0}, 'accel_limit_mps2'),
    ({'accel_limit_mps2': math.nan}, 'accel_limit_mps2'),
    ({'jerk_limit_mps3': -5.0}, 'jerk_limit_mps3'),
    ({'lag_s': -0.1}, 'lag_s'),
    ({'lag_s': math.inf}, 'lag_s'),
    ({'max_sway_m': 0.0}, 'max_sway_m'),
    ({'max_sway_m': math.nan}, 'max_sway_m'),
    ({'rail_min_m': 5.0, 'rail_max_m': 5.0}, 'rail_min_m'),
    ({'rail_min_m': math.nan}, 'rail_min_m'),
    ({'rail_min_m': 0.0, 'rail_max_m': 2.0}, 'distance_m'),
    ({'rail_min_m': 1.0}, 'initial.trolley_position_m'),
    ({'step_s': 0.0}, 'step_s'),
    ({'step_s': 2.0}, 'step_s'),
    ({'time_tol_s': 0.0}, 'time_tol_s'),
    ({'horizon_hint_s': -1.0}, 'horizon_hint_s'),
    ({'horizon_hint_s': math.nan}, 'horizon_hint_s'),
    ({'cruise': 'yes'}, 'cruise'),
    ({'pendulum': 10.0}, 'pendulum'),
    ({'initial': (0.0, 0.0)}, 'initial'),
    ({'initial': InitialState(trolley_velocity_mps=1.5), 'lag_s': 0.0},
     'initial.trolley_velocity_mps'),
    ({'initial': InitialState(trolley_velocity_mps=math.nan)}, 'initial.trolley_velocity_mps'),
    ({'initial': InitialState(ramp_output_mps=-1.2)}, 'initial.ramp_output_mps'),
    ({'initial': InitialState(ramp_rate_mps2=4.0), 'jerk_limit_mps3': 10.0},
     'initial.ramp_rate_mps2'),
    ({'initial': InitialState(ramp_output_mps=0.9, ramp_rate_mps2=2.0),
      'jerk_limit_mps3': 5.0}, 'initial.ramp_rate_mps2 .* beyond v_max_mps'),
    ({'initial': InitialState(pendulum_state=(0.1,))}, 'initial.pendulum_state'),
    ({'initial': InitialState(pendulum_state=(0.1, math.inf))}, 'initial.pendulum_state'),
])
def test_bad_input_names_the_argument(kwargs, field):
    args = {**BASE, 'pendulum': single_pendulum(5.0), **kwargs}
    with pytest.raises(ParameterError, match=field):
        minimum_time_move(**args)


@pytest.mark.parametrize('call, field', [
    (lambda: single_pendulum(0.0), 'cable_length_m'),
    (lambda: single_pendulum(5.0, g_mps2=-1.0), 'g_mps2'),
    (lambda: hook_and_load(10.0, -1.0, 5.0), 'rigging_length_m'),
    (lambda: hook_and_load(10.0, 1.5, 0.0), 'mass_ratio'),
    (lambda: PendulumBlock(np.array([[-1.0, 1.0], [-1.0, 0.0]]), np.zeros(2), np.ones(2),
                           np.ones(2), 1.0, ('a', 'b')), 'pendulum.a_matrix'),
    (lambda: PendulumBlock(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.zeros(3), np.ones(2),
                           np.ones(2), 1.0, ('a', 'b')), 'pendulum.b_vector'),
    (lambda: velocity_bound_lower_time(3.0, 0.0, 5.0), 'v_max_mps'),
    (lambda: velocity_bound_lower_time(3.0, 1.0, -5.0), 'cable_length_m'),
    (lambda: rest_to_rest_lower_bound(3.0, 1.0, single_pendulum(5.0), lag_s=math.nan),
     'lag_s'),
])
def test_bad_model_input_names_the_argument(call, field):
    with pytest.raises(ParameterError, match=field.replace('.', r'\.')):
        call()
