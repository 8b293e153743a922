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
The crane model, the drive and the nonlinear plant against independent expectations.

Expectations are closed forms (energy, elliptic-integral period, THEORY's definitions)
or integrations written here from the equations of THEORY section 1 with scipy's
solve_ivp, never numbers taken from the code under test.
"""

import math

from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.model import (
    G_STANDARD, load_position, load_velocity, natural_time, pendulum_energy,
    phase_from_physical, physical_from_phase)
from antisway_ros.core.plant import (
    CableProfile, GantryPlant, Gust, HoistMove, PlantConfig, SensorModel)
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

G = G_STANDARD
IDEAL = DriveModel(lag_s=0.0, accel_limit_mps2=math.inf)
QUIET = SensorModel(angle_noise_rad=0.0, velocity_noise_mps=0.0, position_noise_m=0.0,
                    cable_length_noise_m=0.0)


def energy(theta, rate, length):
    """Pendulum energy per unit mass in the trolley frame, J/kg (written out here)."""
    return 0.5 * (length * rate) ** 2 + G * length * (1.0 - math.cos(theta))


def free_swing(length, theta0, duration, sample=0.01):
    """Sample (t, theta, rate) of the plant swinging freely under a stopped ideal drive."""
    plant = GantryPlant(PlantConfig(cable_length_m=length, sway_angle_rad=theta0,
                                    drive=IDEAL, sensors=QUIET))
    rows = [(0.0, theta0, 0.0)]
    for k in range(int(round(duration / sample))):
        s = plant.advance(0.0, sample)
        rows.append(((k + 1) * sample, s.sway_angle_rad, s.sway_rate_radps))
    return np.array(rows)


def measured_period(rows):
    """Mean period from the downward zero crossings of theta (linear interpolation)."""
    t, th = rows[:, 0], rows[:, 1]
    k = np.nonzero((th[:-1] > 0.0) & (th[1:] <= 0.0))[0]
    crossings = t[k] + th[k] / (th[k] - th[k + 1]) * (t[k + 1] - t[k])
    return (crossings[-1] - crossings[0]) / (len(crossings) - 1)


# -- the pendulum --------------------------------------------------------------------
def test_free_swing_conserves_energy():
    length, theta0 = 3.0, 0.4
    rows = free_swing(length, theta0, 100.0, sample=0.05)
    e0 = energy(theta0, 0.0, length)
    e = np.array([energy(th, om, length) for _, th, om in rows])
    assert np.max(np.abs(e - e0)) / e0 < 1e-9
    # The model's own energy function is the same quantity.
    th, om = rows[-1, 1], rows[-1, 2]
    assert pendulum_energy(th, om, length) == pytest.approx(energy(th, om, length), rel=1e-14)


def test_small_angle_period_is_two_pi_sqrt_l_over_g():
    length = 1.5
    period = measured_period(free_swing(length, 1e-3, 25.0))
    # Amplitude correction at 1e-3 rad: theta0^2 / 16 = 6e-8, below the tolerance.
    assert period == pytest.approx(2.0 * math.pi * math.sqrt(length / G), rel=1e-6)


def test_large_angle_period_follows_the_elliptic_integral():
    length, theta0 = 1.5, math.radians(30.0)
    period = measured_period(free_swing(length, theta0, 25.0))
    exact = 4.0 * math.sqrt(length / G) * ellipk(math.sin(theta0 / 2.0) ** 2)
    assert period == pytest.approx(exact, rel=1e-6)
    assert period > 1.015 * 2.0 * math.pi * math.sqrt(length / G)   # 1.74 % longer


def test_constant_speed_hoist_without_sway_stays_without_sway():
    hoist = (HoistMove(start_s=1.0, to_m=5.0, speed_mps=0.5),
             HoistMove(start_s=12.0, to_m=8.0, speed_mps=1.0))
    plant = GantryPlant(PlantConfig(cable_length_m=10.0, hoist=hoist, drive=IDEAL,
                                    sensors=QUIET))
    for k in range(160):
        s = plant.advance(0.0, 0.1)
        t = (k + 1) * 0.1
        expected_length = (10.0 if t <= 1.0 else max(5.0, 10.0 - 0.5 * (t - 1.0))
                           if t <= 12.0 else min(8.0, 5.0 + (t - 12.0)))
        assert s.cable_length_m == pytest.approx(expected_length, abs=1e-9)
        assert s.sway_angle_rad == 0.0 and s.sway_rate_radps == 0.0


def test_natural_time_and_phase_plane_follow_theory():
    length, v_level = 4.0, 1.5
    assert natural_time(length) == pytest.approx(math.sqrt(length / G), rel=1e-15)
    # THEORY section 2: psi = v_l / Vmax, phi = -theta sqrt(g L) / Vmax.
    psi, phi = phase_from_physical(0.9, 0.12, length, v_level)
    assert psi == pytest.approx(0.9 / v_level, rel=1e-15)
    assert phi == pytest.approx(-0.12 * math.sqrt(G * length) / v_level, rel=1e-15)
    # The load trailing a +x move (theta < 0) is phi > 0.
    assert phase_from_physical(0.0, -0.1, length, v_level)[1] > 0.0


@pytest.mark.parametrize('v_load, theta', [(0.9, 0.12), (-2.0, -0.4), (0.0, 0.0)])
def test_phase_transform_round_trips(v_load, theta):
    back = physical_from_phase(*phase_from_physical(v_load, theta, 7.0, 2.0), 7.0, 2.0)
    assert back == pytest.approx((v_load, theta), rel=1e-14, abs=1e-15)


def test_load_velocity_is_the_derivative_of_load_position():
    # Sway, trolley motion and hoisting together, so every term of v_l matters.
    plant = GantryPlant(PlantConfig(cable_length_m=6.0, sway_angle_rad=0.3,
                                    hoist=(HoistMove(0.0, 3.0, 1.0),),
                                    drive=DriveModel(lag_s=0.1, accel_limit_mps2=2.0),
                                    sensors=QUIET))
    h = 1e-3
    states = []
    for _ in range(1500):
        states.append(plant.advance(1.0, h))
    for k in range(100, 1400, 200):
        derivative = (states[k + 1].load_position_m - states[k - 1].load_position_m) / (2 * h)
        s = states[k]
        assert s.load_velocity_mps == pytest.approx(derivative, abs=1e-5)
        assert s.load_position_m == pytest.approx(
            s.trolley_position_m + s.cable_length_m * math.sin(s.sway_angle_rad), abs=1e-15)
    assert load_position(1.0, math.pi / 6, 2.0) == pytest.approx(2.0, rel=1e-15)
    # v_l = V + L' sin(theta) + L theta' cos(theta), each term in turn.
    assert load_velocity(0.5, 0.0, 0.0, 4.0, 1.0) == pytest.approx(0.5, rel=1e-15)
    assert load_velocity(0.0, math.pi / 6, 0.0, 4.0, 1.0) == pytest.approx(0.5, rel=1e-15)
    assert load_velocity(0.0, math.pi / 3, 0.25, 4.0, 0.0) == pytest.approx(0.5, rel=1e-15)


# -- the whole plant against an integration written here -----------------------------
def reference_run(commands, hold_s, length0, theta0, rate0, drive, hoist, gust, mass):
    """
    Integrate THEORY's nonlinear model with the drive, hoist and gust (solve_ivp).

    The drive's ramp generator is the input: its plan (``Drive.pieces``, one per held
    command) gives r(t) piece by piece as polynomials; the speed loop ``T V' = r - V``
    (``V = r`` without lag), the trolley position and the pendulum are integrated here.
    An ideal drive's speed jump kicks theta' by ``-dV cos(theta) / L``.  ``hoist`` =
    (start s, end s, rate m/s); ``gust`` = (start s, end s, force N).  Returns the states
    (x, V, theta, theta') at the end of each hold.
    """
    h_start, h_end, h_rate = hoist
    g_start, g_end, force = gust
    lag, ramp = drive.lag_s, drive.dynamics()

    def length_at(t):
        return length0 + h_rate * min(max(t - h_start, 0.0), h_end - h_start)

    def rhs(t, y, piece, length_rate, a_dist):
        x, v, th, om = y
        s0, r0, a0, jerk = piece
        u = t - s0
        r, r_rate = r0 + (a0 + 0.5 * jerk * u) * u, a0 + jerk * u
        acc = r_rate if lag == 0.0 else (r - v) / lag
        alpha = (-acc * math.cos(th) - G * math.sin(th) - 2.0 * length_rate * om
                 + a_dist * math.cos(th)) / length_at(t)
        return [v, acc, om, alpha]

    y = np.array([0.0, 0.0, theta0, rate0])
    ref, ref_rate, out, t = 0.0, 0.0, [], 0.0
    for c in commands:
        t_end = t + hold_s
        if drive.ideal and c != y[1]:
            y[3] -= (c - y[1]) * math.cos(y[2]) / length_at(t)
            y[1] = c
        plan, start = [], t
        for tau, r0, a0, jerk in ramp.pieces(ref, ref_rate, c):
            plan.append((start, r0, a0, jerk))
            start += tau
        knots = [p[0] for p in plan[1:]]
        cuts = sorted({t, t_end} | {e for e in knots + [h_start, h_end, g_start, g_end]
                                    if t < e < t_end})
        for a, b in zip(cuts, cuts[1:]):
            mid = 0.5 * (a + b)
            piece = [p for p in plan if p[0] <= mid][-1]
            length_rate = h_rate if h_start <= mid < h_end else 0.0
            a_dist = force / mass if g_start <= mid < g_end else 0.0
            y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13,
                          args=(piece, length_rate, a_dist)).y[:, -1]
        s0, r0, a0, jerk = piece
        u = t_end - s0
        ref, ref_rate = r0 + (a0 + 0.5 * jerk * u) * u, a0 + jerk * u
        out.append(y.copy())
        t = t_end
    return np.array(out)


@pytest.mark.parametrize('accel, jerk, lag', [
    (2.0, 6.0, 0.08),            # S-curve drive with the speed loop's lag
    (2.0, 6.0, 0.0),             # S-curve, no lag
    (2.0, math.inf, 0.08),       # linear ramp, lag
    (2.0, math.inf, 0.0),        # linear ramp, no lag
    (math.inf, math.inf, 0.08),  # no ramp: the lag alone
    (math.inf, math.inf, 0.0),   # ideal: the speed jumps
    (math.inf, 6.0, 0.05),       # a jerk limit alone
])
def test_plant_matches_an_independent_integration(accel, jerk, lag):
    rng = np.random.default_rng(7)
    commands = rng.choice([-1.5, -0.4, 0.0, 0.8, 1.5], size=80)
    hold_s, mass = 0.1, 800.0
    drive = DriveModel(lag_s=lag, accel_limit_mps2=accel, jerk_limit_mps3=jerk)
    plant = GantryPlant(PlantConfig(
        cable_length_m=6.0, sway_angle_rad=0.2, sway_rate_radps=-0.1, load_mass_kg=mass,
        drive=drive, hoist=(HoistMove(start_s=1.0, to_m=4.0, speed_mps=0.8),),
        gusts=(Gust(start_s=2.05, duration_s=0.5, force_n=400.0),), sensors=QUIET))
    got = np.array([[s.trolley_position_m, s.trolley_velocity_mps, s.sway_angle_rad,
                     s.sway_rate_radps]
                    for s in (plant.advance(c, hold_s) for c in commands)])
    expected = reference_run(commands, hold_s, 6.0, 0.2, -0.1, drive,
                             hoist=(1.0, 3.5, -0.8), gust=(2.05, 2.55, 400.0), mass=mass)
    # Measured: x and V to 1e-13 (closed forms), theta and theta' to 1e-10 (the RK4 error).
    np.testing.assert_allclose(got, expected, atol=1e-9)


@pytest.mark.parametrize('accel', [0.05, 3.0, 20.0])
@pytest.mark.parametrize('lag', [0.0, 0.05, 1.0])
@pytest.mark.parametrize('jerk', [2.0, 50.0, math.inf])
def test_every_drive_in_range_runs_and_travels_what_it_was_told(accel, lag, jerk):
    # Command +1 m/s from rest for t1, then 0: a symmetric ramp generator and a linear
    # speed loop give back at the stop exactly the travel they owed at the start, so the
    # trolley ends at rest, 1 m/s x t1 further.
    drive = DriveModel(lag_s=lag, accel_limit_mps2=accel, jerk_limit_mps3=jerk)
    ramp_s = 1.0 / accel + accel / jerk
    t1 = 2.0 * ramp_s + 1.0
    hold_s = 0.05
    plant = GantryPlant(PlantConfig(cable_length_m=5.0, drive=drive, sensors=QUIET))
    n_on = round(t1 / hold_s)
    n_off = round((ramp_s + 30.0 * lag + 1.0) / hold_s)
    v = [plant.advance(1.0 if k < n_on else 0.0, hold_s).trolley_velocity_mps
         for k in range(n_on + n_off)]
    s = plant.state
    assert s.trolley_velocity_mps == pytest.approx(0.0, abs=1e-9)
    assert s.trolley_position_m == pytest.approx(n_on * hold_s, rel=1e-9)
    assert np.all(np.isfinite([s.sway_angle_rad, s.sway_rate_radps]))
    # Without the lag the trolley's speed is the ramp generator's: its acceleration and
    # jerk stay within their limits (a second difference of a piecewise quadratic is at
    # most jerk x step^2).
    if lag == 0.0:
        assert np.max(np.abs(np.diff(v))) <= accel * hold_s * (1 + 1e-9)
        if math.isfinite(jerk):
            assert np.max(np.abs(np.diff(v, 2))) <= jerk * hold_s ** 2 * (1 + 1e-9) + 1e-12


def test_ideal_drive_step_kicks_the_pendulum():
    # An instant velocity step V leaves the load where it was: linear sway amplitude
    # V / w, so theta(t) = -(V / (w L)) sin(w t) for a small V.
    length, v = G, 0.01
    plant = GantryPlant(PlantConfig(cable_length_m=length, drive=IDEAL, sensors=QUIET))
    for _ in range(100):
        s = plant.advance(v, 0.01)
    w = math.sqrt(G / length)
    assert s.trolley_position_m == pytest.approx(v * 1.0, rel=1e-12)
    assert s.sway_angle_rad == pytest.approx(-v / (w * length) * math.sin(w * 1.0), rel=1e-4)


# -- the drive -------------------------------------------------------------------------
@pytest.mark.parametrize('initial, moves, field', [
    (-1.0, (), 'cable_length_m'),
    (math.nan, (), 'cable_length_m'),
    (10.0, (HoistMove(0.0, 0.0, 1.0),), r'hoist\[0\]\.to_m'),
    (10.0, (HoistMove(0.0, 5.0, 0.0),), r'hoist\[0\]\.speed_mps'),
    (10.0, (HoistMove(math.nan, 5.0, 1.0),), r'hoist\[0\]\.start_s'),
    (10.0, (HoistMove(0.0, 5.0, 1.0), HoistMove(2.0, 6.0, 1.0)), r'hoist\[1\]\.start_s'),
])
def test_cable_profile_errors_name_the_field(initial, moves, field):
    with pytest.raises(ParameterError, match=field):
        CableProfile(initial, moves)


@pytest.mark.parametrize('kwargs, field', [
    ({'load_mass_kg': 0.0}, 'load_mass_kg'),
    ({'load_mass_kg': math.inf}, 'load_mass_kg'),
    ({'integration_step_s': 0.0}, 'integration_step_s'),
    ({'integration_step_s': 0.1}, 'integration_step_s'),
    ({'gusts': (Gust(1.0, -1.0, 10.0),)}, r'gusts\[0\]'),
    ({'gusts': (Gust(1.0, 1.0, math.nan),)}, r'gusts\[0\]'),
    ({'cable_length_m': 0.0}, 'cable_length_m'),
])
def test_plant_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        GantryPlant(PlantConfig(**kwargs))


def test_advance_rejects_a_bad_period_and_ignores_a_bad_command():
    plant = GantryPlant(PlantConfig(sensors=QUIET))
    with pytest.raises(ParameterError, match='dt'):
        plant.advance(0.0, 0.0)
    plant.advance(1.0, 0.1)
    plant.advance(math.nan, 0.1)
    assert plant.rejected_commands == 1
    assert plant.state.command_mps == 1.0


@pytest.mark.parametrize('build, field', [
    (lambda: PlantConfig(g_mps2=-9.8), 'g_mps2'),
    (lambda: PlantConfig(g_mps2=math.nan), 'g_mps2'),
    (lambda: PlantConfig(sway_angle_rad=math.nan), 'sway_angle_rad'),
    (lambda: PlantConfig(trolley_position_m=math.inf), 'trolley_position_m'),
    (lambda: PlantConfig(load_mass_kg='a'), 'load_mass_kg'),
    (lambda: PlantConfig(trolley_velocity_mps=5.0, drive=DriveModel(velocity_limit_mps=1.0)),
     'velocity limit'),
    (lambda: SensorModel(rate_hz=0.0), 'rate_hz'),
    (lambda: SensorModel(angle_noise_rad=-1.0), 'angle_noise_rad'),
    (lambda: DriveModel(lag_s='a'), 'lag_s'),
])
def test_plant_sensor_and_drive_values_are_validated(build, field):
    with pytest.raises(ParameterError, match=field):
        build()


def test_cable_profile_before_time_zero_is_the_initial_length():
    profile = CableProfile(10.0, (HoistMove(1.0, 5.0, 1.0),))
    assert profile.at(-1.0) == (10.0, 0.0)
