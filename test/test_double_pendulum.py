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
Hook + load (the plant's double pendulum) against independent expectations.

* THEORY section 7's linear model: its mode frequencies (the quartic, solved here with
  numpy) and mode shapes (an eigenvector problem of its two equations).
* Energy of two point masses, written out here, with the trolley at rest.
* The limit of a hook much lighter than the load: a straight pendulum of L1 + L2, whose
  large-angle period is an elliptic integral.
* A second integrator of a different formulation: the two masses in Cartesian
  coordinates pulled by the cable and rigging tensions, solved from the constraints
  (and, at a hoisting corner or a speed jump, the impulsive tensions), with scipy's
  solve_ivp.
"""

import math

from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.model import G_STANDARD
from antisway_ros.core.plant import (
    GantryPlant, Gust, HoistMove, PlantConfig, Rigging, SensorModel)
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

G = G_STANDARD
IDEAL = DriveModel(lag_s=0.0, accel_limit_mps2=math.inf)
QUIET = SensorModel(angle_noise_rad=0.0, velocity_noise_mps=0.0, position_noise_m=0.0,
                    cable_length_noise_m=0.0)


def theory_modes(l1, l2, mu):
    """Return [(omega rad/s, (theta1, theta2) shape)] of THEORY's linear model, slowest first."""
    # (m1+m2) L1 th1'' + m2 L2 th2'' + (m1+m2) g th1 = 0 and L1 th1'' + L2 th2'' + g th2 = 0,
    # per unit m1: M q'' + K q = 0.
    mass = np.array([[(1 + mu) * l1, mu * l2], [l1, l2]])
    stiffness = np.array([[(1 + mu) * G, 0.0], [0.0, G]])
    lam, vectors = np.linalg.eig(np.linalg.solve(mass, stiffness))
    order = np.argsort(lam)
    return [(math.sqrt(lam[i]), vectors[:, i]) for i in order]


def quartic_omegas(l1, l2, mu, m1=1.0):
    """Return the roots omega of m1 L1 L2 w^4 - (m1+m2) g (L1+L2) w^2 + (m1+m2) g^2 = 0."""
    m2 = mu * m1
    lam = np.roots([m1 * l1 * l2, -(m1 + m2) * G * (l1 + l2), (m1 + m2) * G * G])
    return np.sqrt(np.sort(lam.real))


def zero_crossing_period(t, y):
    """Mean period from the downward zero crossings of y (linear interpolation)."""
    k = np.nonzero((y[:-1] > 0.0) & (y[1:] <= 0.0))[0]
    crossings = t[k] + y[k] / (y[k] - y[k + 1]) * (t[k + 1] - t[k])
    return (crossings[-1] - crossings[0]) / (len(crossings) - 1)


def plant(l1=10.0, l2=1.5, mu=5.0, theta1=0.0, theta2=None, rate1=0.0, rate2=None, **kw):
    return GantryPlant(PlantConfig(cable_length_m=l1, sway_angle_rad=theta1,
                                   sway_rate_radps=rate1,
                                   rigging=Rigging(l2, mu, theta2, rate2),
                                   sensors=QUIET, **{'drive': IDEAL, **kw}))


# -- the linear modes ---------------------------------------------------------------------
def test_theory_example_frequencies():
    # THEORY section 7: L1 = 10 m, L2 = 1.5 m, m2 = 5 m1 -> 0.932 and 6.65 rad/s.
    w = quartic_omegas(10.0, 1.5, 5.0)
    assert w == pytest.approx([0.932, 6.65], abs=5e-3)
    assert [omega for omega, _ in theory_modes(10.0, 1.5, 5.0)] == pytest.approx(w, rel=1e-12)


@pytest.mark.parametrize('l1, l2, mu', [(10.0, 1.5, 5.0), (4.0, 2.0, 1.0), (20.0, 0.5, 20.0)])
@pytest.mark.parametrize('mode', [0, 1])
def test_each_mode_swings_at_its_quartic_frequency(l1, l2, mu, mode):
    omega, shape = theory_modes(l1, l2, mu)[mode]
    # A small amplitude: the nonlinear shift of the frequency goes with its square
    # (measured 1e-6 at 1e-4 rad, 1e-8 at 1e-5 rad).
    shape = 1e-5 * shape / np.max(np.abs(shape))
    p = plant(l1, l2, mu, theta1=shape[0], theta2=shape[1], rate2=0.0)
    period = 2.0 * math.pi / omega
    dt = period / 400
    rows = np.array([(s.t, s.sway_angle_rad, s.rigging_angle_rad)
                     for s in (p.advance(0.0, dt) for _ in range(4000))])
    assert 2.0 * math.pi / zero_crossing_period(rows[:, 0], rows[:, 1]) == pytest.approx(
        quartic_omegas(l1, l2, mu)[mode], rel=1e-7)
    # A pure mode keeps its shape: theta2 / theta1 stays the eigenvector's ratio.
    big = np.abs(rows[:, 1]) > 0.5 * np.max(np.abs(rows[:, 1]))
    np.testing.assert_allclose(rows[big, 2] / rows[big, 1], shape[1] / shape[0], rtol=1e-4)


# -- energy and the light-hook limit ------------------------------------------------------
def energy(l1, l2, mu, th1, om1, th2, om2, m1=1.0):
    """Kinetic + potential energy of hook and load, J, trolley at rest (written out here)."""
    v1 = l1 * om1 * np.array([math.cos(th1), math.sin(th1)])
    v2 = v1 + l2 * om2 * np.array([math.cos(th2), math.sin(th2)])
    y1 = -l1 * math.cos(th1)
    y2 = y1 - l2 * math.cos(th2)
    m2 = mu * m1
    return 0.5 * m1 * v1 @ v1 + 0.5 * m2 * v2 @ v2 + G * (m1 * y1 + m2 * y2)


def energy_drift(step_s):
    """Largest |E(t) - E(0)|, J, of a large free swing over 60 s (trolley at rest)."""
    l1, l2, mu = 6.0, 2.0, 3.0
    p = plant(l1, l2, mu, theta1=0.6, theta2=-0.4, rate1=0.1, rate2=-0.5,
              integration_step_s=step_s)
    s = p.state
    e0 = energy(l1, l2, mu, s.sway_angle_rad, s.sway_rate_radps, s.rigging_angle_rad,
                s.rigging_rate_radps)
    drift = []
    for _ in range(600):
        s = p.advance(0.0, 0.1)
        drift.append(energy(l1, l2, mu, s.sway_angle_rad, s.sway_rate_radps,
                            s.rigging_angle_rad, s.rigging_rate_radps) - e0)
    assert s.trolley_position_m == 0.0
    return np.max(np.abs(drift)), (1 + mu) * G * l1 * (1 - math.cos(0.6))


def test_energy_is_conserved_with_the_trolley_at_rest():
    # Chaotic at these angles (the rigging whirls at up to 4.6 rad/s), yet the energy
    # stays, to the integrator's error: measured 3e-9 of the swing's energy scale, and
    # RK4's order shows when the step is halved (measured x30).
    drift, scale = energy_drift(0.002)
    assert drift < 1e-8 * scale
    assert energy_drift(0.001)[0] < drift / 16.0


def test_a_light_hook_makes_a_straight_pendulum_of_l1_plus_l2():
    # m1 = m2 / 1000: the hook cannot kink the line, the load swings on L1 + L2.
    l1, l2, theta0 = 8.0, 2.0, 0.5
    p = plant(l1, l2, 1000.0, theta1=theta0, theta2=theta0)
    rows = np.array([(s.t, s.sway_angle_rad, s.rigging_angle_rad)
                     for s in (p.advance(0.0, 0.01) for _ in range(3000))])
    exact = 4.0 * math.sqrt((l1 + l2) / G) * ellipk(math.sin(theta0 / 2.0) ** 2)
    assert zero_crossing_period(rows[:, 0], rows[:, 1]) == pytest.approx(exact, rel=3e-4)
    assert np.max(np.abs(rows[:, 1] - rows[:, 2])) < 2e-3 * theta0


# -- a second integrator: Cartesian masses and tensions -----------------------------------
def cartesian_reference(commands, hold_s, accel, l1_0, l2, mu, theta1, theta2, hoist, gust,
                        mass):
    """
    Integrate hook and load as two point masses on inextensible lines (solve_ivp).

    The trolley follows a linear ramp (``accel`` m/s^2, no lag) toward each command held
    for ``hold_s``; ``hoist`` = (start s, end s, rate m/s) of L1; ``gust`` = (start s,
    end s, force N) on the load of mass ``mass``.  Tensions T1 (cable), T2 (rigging)
    follow from the constraints' second derivatives; at a corner of L1(t) the impulsive
    tensions restore the velocity constraints.  Returns (x, theta1, theta1', theta2,
    theta2') at the end of each hold.
    """
    m2, m1 = mass, mass / mu
    h_start, h_end, h_rate = hoist
    g_start, g_end, force = gust
    gravity = np.array([0.0, -G])

    def l1_at(t):
        return l1_0 + h_rate * min(max(t - h_start, 0.0), h_end - h_start)

    def rhs(t, y, trolley_acc, l1_rate, f):
        xt, vt = y[0], y[1]
        p1, p2, v1, v2 = y[2:4], y[4:6], y[6:8], y[8:10]
        r1, r2 = p1 - np.array([xt, 0.0]), p2 - p1
        u1, u2 = r1 / np.linalg.norm(r1), r2 / np.linalg.norm(r2)
        w1 = v1 - np.array([vt, 0.0])
        a_t = np.array([trolley_acc, 0.0])
        fx = np.array([f, 0.0])
        # r1 . (a1 - a_t) = L1'^2 - |w1|^2 and r2 . (a2 - a1) = -|v2 - v1|^2, with
        # m1 a1 = -T1 u1 + T2 u2 + m1 g and m2 a2 = -T2 u2 + F + m2 g.
        matrix = np.array([[-r1 @ u1 / m1, r1 @ u2 / m1],
                           [r2 @ u1 / m1, -r2 @ u2 / m2 - r2 @ u2 / m1]])
        rhs_ = np.array([r1 @ a_t + l1_rate ** 2 - w1 @ w1 - r1 @ gravity,
                         -(v2 - v1) @ (v2 - v1) - r2 @ fx / m2])
        t1, t2 = np.linalg.solve(matrix, rhs_)
        a1 = (-t1 * u1 + t2 * u2) / m1 + gravity
        a2 = (-t2 * u2 + fx) / m2 + gravity
        return np.concatenate([[vt, trolley_acc], v1, v2, a1, a2])

    def impulse(y, l1_rate_after):
        """Velocities after a jump of dL1/dt: impulsive tensions J1, J2 on the lines."""
        xt, vt = y[0], y[1]
        p1, p2, v1, v2 = y[2:4], y[4:6], y[6:8], y[8:10]
        r1, r2 = p1 - np.array([xt, 0.0]), p2 - p1
        u1, u2 = r1 / np.linalg.norm(r1), r2 / np.linalg.norm(r2)
        # r1 . (v1' - vt) = L1 L1', r2 . (v2' - v1') = 0 with
        # v1' = v1 + (-J1 u1 + J2 u2) / m1, v2' = v2 - J2 u2 / m2.
        matrix = np.array([[-r1 @ u1 / m1, r1 @ u2 / m1],
                           [r2 @ u1 / m1, -r2 @ u2 / m2 - r2 @ u2 / m1]])
        rhs_ = np.array([np.linalg.norm(r1) * l1_rate_after - r1 @ (v1 - np.array([vt, 0.0])),
                         -r2 @ (v2 - v1)])
        j1, j2 = np.linalg.solve(matrix, rhs_)
        out = y.copy()
        out[6:8] = v1 + (-j1 * u1 + j2 * u2) / m1
        out[8:10] = v2 - j2 * u2 / m2
        return out

    def angles(y):
        xt, vt = y[0], y[1]
        r1, r2 = y[2:4] - np.array([xt, 0.0]), y[4:6] - y[2:4]
        w1, w2 = y[6:8] - np.array([vt, 0.0]), y[8:10] - y[6:8]
        return (xt, math.atan2(r1[0], -r1[1]), (r1[0] * w1[1] - r1[1] * w1[0]) / (r1 @ r1),
                math.atan2(r2[0], -r2[1]), (r2[0] * w2[1] - r2[1] * w2[0]) / (r2 @ r2))

    p1 = np.array([l1_0 * math.sin(theta1), -l1_0 * math.cos(theta1)])
    p2 = p1 + l2 * np.array([math.sin(theta2), -math.cos(theta2)])
    y = np.concatenate([[0.0, 0.0], p1, p2, np.zeros(4)])
    t, out = 0.0, []
    corners = {h_start: h_rate, h_end: 0.0}
    for c in commands:
        t_end = t + hold_s
        vt = y[1]
        t_reach = t + abs(c - vt) / accel
        cuts = sorted({t, t_end} | {e for e in (t_reach, h_start, h_end, g_start, g_end)
                                    if t < e < t_end})
        for a, b in zip(cuts, cuts[1:]):
            if a in corners:
                y = impulse(y, corners[a])
            mid = 0.5 * (a + b)
            acc = 0.0 if mid >= t_reach else math.copysign(accel, c - vt)
            l1_rate = h_rate if h_start <= mid < h_end else 0.0
            f = force if g_start <= mid < g_end else 0.0
            y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13,
                          args=(acc, l1_rate, f)).y[:, -1]
            if b >= t_reach:
                y[1] = c   # the ramp ends on the command, not a rounding off it
        assert abs(np.linalg.norm(y[2:4] - [y[0], 0.0]) - l1_at(t_end)) < 1e-8
        out.append(angles(y))
        t = t_end
    return np.array(out)


def test_plant_matches_the_cartesian_masses_with_hoisting_gust_and_drive():
    rng = np.random.default_rng(3)
    commands = rng.choice([-1.2, -0.3, 0.0, 0.6, 1.2], size=60)
    hold_s, accel, mass, mu, l2 = 0.1, 1.5, 900.0, 4.0, 1.2
    p = GantryPlant(PlantConfig(
        cable_length_m=7.0, sway_angle_rad=0.25, load_mass_kg=mass,
        rigging=Rigging(l2, mu, angle_rad=-0.15, rate_radps=0.0),
        drive=DriveModel(lag_s=0.0, accel_limit_mps2=accel),
        hoist=(HoistMove(start_s=1.05, to_m=5.0, speed_mps=0.7),),
        gusts=(Gust(start_s=2.5, duration_s=0.75, force_n=700.0),), sensors=QUIET))
    got = np.array([[s.trolley_position_m, s.sway_angle_rad, s.sway_rate_radps,
                     s.rigging_angle_rad, s.rigging_rate_radps]
                    for s in (p.advance(c, hold_s) for c in commands)])
    expected = cartesian_reference(commands, hold_s, accel, 7.0, l2, mu, 0.25, -0.15,
                                   hoist=(1.05, 1.05 + 2.0 / 0.7, -0.7),
                                   gust=(2.5, 3.25, 700.0), mass=mass)
    np.testing.assert_allclose(got, expected, atol=2e-8)   # measured 5e-9


def test_an_ideal_speed_jump_kicks_both_angles_as_impulsive_tensions_do():
    l1, l2, mu = 5.0, 1.0, 2.0
    theta1, theta2, jump = 0.3, -0.2, 0.8
    p = plant(l1, l2, mu, theta1=theta1, theta2=theta2)
    p.advance(jump, 1e-9)        # the jump, and no time to speak of
    s = p.state
    # The Cartesian view: the trolley's speed jumps, the lines' impulses keep them taut.
    m1, m2 = 1.0, mu
    u1 = np.array([math.sin(theta1), -math.cos(theta1)])
    u2 = np.array([math.sin(theta2), -math.cos(theta2)])
    # Relative to the moved trolley the masses now move at -jump: the impulses J1, J2
    # make r1 . (v1 - vt) = 0 and r2 . (v2 - v1) = 0 again.
    matrix = np.array([[-1.0 / m1, u1 @ u2 / m1], [u2 @ u1 / m1, -1.0 / m2 - 1.0 / m1]])
    j1, j2 = np.linalg.solve(matrix, [-(u1 @ [-jump, 0.0]) * 1.0, 0.0])
    w1 = np.array([-jump, 0.0]) + (-j1 * u1 + j2 * u2) / m1
    w2 = np.array([-jump, 0.0]) - j2 * u2 / m2 - w1
    e1 = np.array([math.cos(theta1), math.sin(theta1)])
    e2 = np.array([math.cos(theta2), math.sin(theta2)])
    assert s.sway_rate_radps == pytest.approx(w1 @ e1 / l1, rel=1e-6)
    assert s.rigging_rate_radps == pytest.approx(w2 @ e2 / l2, rel=1e-6)
    # The load and the hook stayed put.
    assert s.trolley_velocity_mps == jump


def test_load_position_and_velocity_include_the_rigging():
    p = GantryPlant(PlantConfig(cable_length_m=6.0, sway_angle_rad=0.3, load_mass_kg=500.0,
                                rigging=Rigging(2.0, 3.0, angle_rad=-0.2, rate_radps=0.4),
                                hoist=(HoistMove(0.0, 3.0, 1.0),),
                                drive=DriveModel(lag_s=0.1, accel_limit_mps2=2.0,
                                                 jerk_limit_mps3=6.0),
                                sensors=QUIET))
    h = 1e-3
    states = [p.advance(1.0, h) for _ in range(1500)]
    for k in range(100, 1400, 200):
        s = states[k]
        derivative = (states[k + 1].load_position_m - states[k - 1].load_position_m) / (2 * h)
        assert s.load_velocity_mps == pytest.approx(derivative, abs=1e-5)
        assert s.load_position_m == pytest.approx(
            s.trolley_position_m + s.cable_length_m * math.sin(s.sway_angle_rad)
            + 2.0 * math.sin(s.rigging_angle_rad), abs=1e-14)
        assert s.rigging_length_m == 2.0


def test_without_rigging_the_state_has_no_rigging_angle():
    s = GantryPlant(PlantConfig(sway_angle_rad=0.1, sensors=QUIET)).advance(0.0, 0.1)
    assert s.rigging_length_m == 0.0
    assert math.isnan(s.rigging_angle_rad) and math.isnan(s.rigging_rate_radps)


def test_the_rigging_starts_in_line_with_the_cable_unless_told():
    s = plant(theta1=0.2, rate1=-0.1).state
    assert (s.rigging_angle_rad, s.rigging_rate_radps) == (0.2, -0.1)


@pytest.mark.parametrize('kwargs, field', [
    ({'length_m': 0.0}, 'rigging.length_m'),
    ({'length_m': math.nan}, 'rigging.length_m'),
    ({'mass_ratio': -1.0}, 'rigging.mass_ratio'),
    ({'mass_ratio': math.inf}, 'rigging.mass_ratio'),
    ({'angle_rad': 2.0}, 'rigging.angle_rad'),
    ({'rate_radps': 'fast'}, 'rigging.rate_radps'),
])
def test_bad_rigging_values_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        Rigging(**kwargs)


def test_rigging_must_be_a_rigging():
    with pytest.raises(ParameterError, match='rigging must be a Rigging'):
        PlantConfig(rigging={'length_m': 1.0})
