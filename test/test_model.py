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
def reference_run(commands, hold_s, length0, theta0, rate0, accel, lag, hoist, gust, mass):
    """
    Integrate THEORY's nonlinear model with ramp + lag drive, hoist and gust (solve_ivp).

    ``hoist`` = (start s, end s, rate m/s); ``gust`` = (start s, end s, force N).
    Returns the states (x, V, theta, theta') at the end of each hold.
    """
    h_start, h_end, h_rate = hoist
    g_start, g_end, force = gust

    def length_at(t):
        return length0 + h_rate * min(max(t - h_start, 0.0), h_end - h_start)

    def rhs(t, y, ref0, ramp, t0, length_rate, a_dist):
        x, v, th, om = y
        acc = (ref0 + ramp * (t - t0) - v) / lag
        length = length_at(t)
        alpha = (-acc * math.cos(th) - G * math.sin(th) - 2.0 * length_rate * om
                 + a_dist * math.cos(th)) / length
        return [v, acc, om, alpha]

    y = np.array([0.0, 0.0, theta0, rate0])
    ref, out, t = 0.0, [], 0.0
    for c in commands:
        t_end = t + hold_s
        t_reach = t + abs(c - ref) / accel
        cuts = sorted({t, t_end} | {e for e in (t_reach, h_start, h_end, g_start, g_end)
                                    if t < e < t_end})
        for a, b in zip(cuts, cuts[1:]):
            mid = 0.5 * (a + b)
            ramp = 0.0 if mid >= t_reach else math.copysign(accel, c - ref)
            length_rate = h_rate if h_start <= mid < h_end else 0.0
            a_dist = force / mass if g_start <= mid < g_end else 0.0
            sol = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13,
                            args=(ref, ramp, a, length_rate, a_dist))
            y = sol.y[:, -1]
            ref = c if b >= t_reach else ref + ramp * (b - a)
        out.append(y.copy())
        t = t_end
    return np.array(out)


def test_plant_matches_an_independent_integration():
    rng = np.random.default_rng(7)
    commands = rng.choice([-1.5, -0.4, 0.0, 0.8, 1.5], size=80)
    hold_s = 0.1
    accel, lag, mass = 2.0, 0.08, 800.0
    plant = GantryPlant(PlantConfig(
        cable_length_m=6.0, sway_angle_rad=0.2, sway_rate_radps=-0.1, load_mass_kg=mass,
        drive=DriveModel(lag_s=lag, accel_limit_mps2=accel),
        hoist=(HoistMove(start_s=1.0, to_m=4.0, speed_mps=0.8),),
        gusts=(Gust(start_s=2.05, duration_s=0.5, force_n=400.0),), sensors=QUIET))
    got = np.array([[s.trolley_position_m, s.trolley_velocity_mps, s.sway_angle_rad,
                     s.sway_rate_radps]
                    for s in (plant.advance(c, hold_s) for c in commands)])
    expected = reference_run(commands, hold_s, 6.0, 0.2, -0.1, accel, lag,
                             hoist=(1.0, 3.5, -0.8), gust=(2.05, 2.55, 400.0), mass=mass)
    np.testing.assert_allclose(got, expected, atol=1e-8)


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
