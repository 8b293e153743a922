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
"""Run metrics on hand-made time series whose answers are known in closed form."""

import math

from antisway_ros.core.drive import DriveModel
from antisway_ros.core.metrics import compute_metrics, RunSeries, sway_amplitude
from antisway_ros.core.metrics import true_phase_point
from antisway_ros.core.plant import GantryPlant, PlantConfig, Rigging
import numpy as np
import pytest
from scipy.linalg import eigh

G, L = 9.80665, 10.0
OMEGA = math.sqrt(G / L)


def series(*, amplitude_m=0.01, stop_s=12.0, target=10.0, end_x=10.0, command_flip=False):
    """
    Return a run whose answers are known.

    The trolley moves 0 -> end_x at 1 m/s from t = 1 s, then rests; from stop_s the load
    swings freely with the given amplitude (small angle, theta = A sin(w t) / L).
    """
    t = np.arange(0.0, 20.0, 0.01)
    x = np.clip(t - 1.0, 0.0, end_x)
    v = np.where((t >= 1.0) & (t < 1.0 + end_x), 1.0, 0.0)
    command = v.copy()
    if command_flip:
        command[(t > 2.0) & (t < 2.5)] = -1.0
    theta = np.where(t >= stop_s, amplitude_m / L * np.sin(OMEGA * (t - stop_s)), 0.0)
    rate = np.where(t >= stop_s, amplitude_m / L * OMEGA * np.cos(OMEGA * (t - stop_s)), 0.0)
    mode = np.where(t < 1.0, 'idle', np.where(t < 1.0 + end_x, 'cruise', 'settled'))
    target_arr = np.where(t >= 0.5, target, np.nan)
    n = len(t)
    return RunSeries(t=t, trolley_position_m=x, trolley_velocity_mps=v, sway_angle_rad=theta,
                     sway_rate_radps=rate, cable_length_m=np.full(n, L),
                     cable_rate_mps=np.zeros(n), command_mps=command, mode=mode,
                     target_position_m=target_arr, g_mps2=G, v_max_mps=1.0)


def test_transfer_time_residual_and_position_error():
    m = compute_metrics(series(amplitude_m=0.005))
    # At rest at 10 m from t = 11 s; the 5 mm swing that starts at 12 s is within 20 mm.
    assert m.settled
    assert m.transfer_time_s == pytest.approx(11.0 - 0.5, abs=0.011)
    assert m.residual_sway_m == pytest.approx(0.005, rel=1e-3)
    assert m.position_error_m == pytest.approx(0.0, abs=1e-12)
    assert m.distance_m == 10.0
    assert m.three_phase_time_s == pytest.approx(10.0 + 4 * math.acos(7 / 8) * math.sqrt(L / G))
    assert m.cruise_phase_s == pytest.approx(10.0, abs=0.011)


def test_a_swing_over_the_tolerance_is_not_settled():
    m = compute_metrics(series(amplitude_m=0.05))
    assert not m.settled and math.isnan(m.transfer_time_s)
    assert m.residual_sway_m == pytest.approx(0.05, rel=1e-3)


def test_a_position_outside_the_tolerance_is_not_settled():
    m = compute_metrics(series(end_x=9.98))
    assert not m.settled
    assert m.position_error_m == pytest.approx(0.02, abs=1e-9)


def test_switches_count_sign_reversals_only():
    assert compute_metrics(series()).switch_count == 0          # +1 then 0: no reversal
    assert compute_metrics(series(command_flip=True)).switch_count == 2


@pytest.mark.parametrize('target', [10.0, -10.0])
def test_the_true_phase_point_is_theorys_in_the_move_frame(target):
    # Cruise at 1 m/s with the load still: psi = 1 toward the target (THEORY section 1:
    # the cruise centre); a free swing at rest: phi = -theta sqrt(g L) / Vmax and
    # psi = L theta' / Vmax, its circle of radius A omega / Vmax.
    run = series(target=target, end_x=10.0)
    sign = 1.0 if target > 0 else -1.0
    psi, phi = true_phase_point(run)
    assert np.all(np.isnan(psi[run.t < 0.5]))
    cruise = (run.t > 2.0) & (run.t < 10.0)
    assert psi[cruise] == pytest.approx(sign * 1.0) and phi[cruise] == pytest.approx(0.0)
    swing = run.t > 12.5
    radius = np.hypot(psi[swing], phi[swing])
    assert radius == pytest.approx(0.01 * OMEGA, rel=1e-3)
    k = int(np.argmax(swing))
    assert phi[k] == pytest.approx(-sign * run.sway_angle_rad[k] * math.sqrt(G * L))


def test_a_run_without_a_target_is_refused():
    s = series()
    s.target_position_m[:] = np.nan
    with pytest.raises(ValueError, match='no target'):
        compute_metrics(s)


# -- hook + load -----------------------------------------------------------------------
L1, L2, MU = 10.0, 1.5, 5.0


def rigging_modes(l1=L1, l2=L2, mu=MU):
    """
    Return (omegas, shapes) of hook + load, each shape moving the load by 1 m.

    From the Lagrangian's symmetric mass and stiffness matrices (per unit hook mass)
    with scipy's generalised eigensolver; a shape (theta1, theta2) moves the load by
    L1 theta1 + L2 theta2 relative to the trolley.
    """
    mass = np.array([[(1 + mu) * l1 ** 2, mu * l1 * l2], [mu * l1 * l2, mu * l2 ** 2]])
    stiffness = np.diag([(1 + mu) * G * l1, mu * G * l2])
    lam, shapes = eigh(stiffness, mass)
    shapes = shapes / (np.array([l1, l2]) @ shapes)
    return np.sqrt(lam), shapes


def rigging_series(a1, a2, stop_s=12.0):
    """Return the run of :func:`series` with hook + load swinging from stop_s in both modes."""
    base = series(amplitude_m=0.0, stop_s=stop_s)
    (w1, w2), shapes = rigging_modes()
    t = np.where(base.t >= stop_s, base.t - stop_s, 0.0)
    on = base.t >= stop_s
    d1, d1_rate = a1 * np.cos(w1 * t), -a1 * w1 * np.sin(w1 * t)
    d2, d2_rate = a2 * np.sin(w2 * t + 0.4), a2 * w2 * np.cos(w2 * t + 0.4)
    theta = np.where(on, np.outer(shapes[:, 0], d1) + np.outer(shapes[:, 1], d2), 0.0)
    rate = np.where(on, np.outer(shapes[:, 0], d1_rate) + np.outer(shapes[:, 1], d2_rate), 0.0)
    base.cable_length_m = np.full(len(base.t), L1)
    base.sway_angle_rad, base.sway_rate_radps = theta[0], rate[0]
    base.rigging_angle_rad, base.rigging_rate_radps = theta[1], rate[1]
    base.rigging_length_m, base.rigging_mass_ratio = L2, MU
    return base


def test_the_rigging_modes_are_those_of_theory():
    # THEORY section 7's example: 0.932 and 6.65 rad/s.
    assert rigging_modes()[0] == pytest.approx([0.932, 6.65], abs=5e-3)


def test_hook_and_load_sway_is_the_sum_of_the_modal_amplitudes():
    s = rigging_series(0.006, 0.004)
    amplitude = sway_amplitude(s)
    after = s.t >= 12.0
    np.testing.assert_allclose(amplitude[after], 0.010, rtol=1e-9)
    assert np.all(amplitude[~after] == 0.0)
    # An upper bound of the load's displacement from below the trolley, nearly reached
    # within 8 s (the modes' phases drift through each other).
    displacement = np.abs(s.load_displacement_m[after])
    assert np.max(displacement) <= 0.010 * (1 + 1e-4)
    assert np.max(displacement) > 0.0098
    m = compute_metrics(s)
    assert m.settled and m.residual_sway_m == pytest.approx(0.010, rel=1e-9)
    assert m.max_sway_m == pytest.approx(np.max(displacement), rel=1e-12)
    # Either mode alone: its own amplitude.
    assert sway_amplitude(rigging_series(0.0, 0.03))[-1] == pytest.approx(0.03, rel=1e-9)
    assert not compute_metrics(rigging_series(0.03, 0.0)).settled


def test_a_free_swing_of_the_plant_keeps_its_modal_amplitude():
    # The nonlinear plant, small angles: each mode keeps its amplitude, so their sum
    # stays (to the nonlinearity: measured 2e-4 at ten times these amplitudes) and bounds
    # the displacement.
    (w1, w2), shapes = rigging_modes()
    theta = 0.0005 * shapes[:, 0] + 0.0002 * shapes[:, 1]
    plant = GantryPlant(PlantConfig(
        cable_length_m=L1, sway_angle_rad=theta[0],
        rigging=Rigging(L2, MU, angle_rad=theta[1], rate_radps=0.0),
        drive=DriveModel(lag_s=0.0, accel_limit_mps2=math.inf)))
    rows = [plant.state] + [plant.advance(0.0, 0.01) for _ in range(3000)]
    n = len(rows)
    s = RunSeries(
        t=np.array([r.t for r in rows]), trolley_position_m=np.zeros(n),
        trolley_velocity_mps=np.zeros(n),
        sway_angle_rad=np.array([r.sway_angle_rad for r in rows]),
        sway_rate_radps=np.array([r.sway_rate_radps for r in rows]),
        cable_length_m=np.full(n, L1), cable_rate_mps=np.zeros(n), command_mps=np.zeros(n),
        mode=np.full(n, 'idle'), target_position_m=np.zeros(n), g_mps2=G, v_max_mps=1.0,
        rigging_angle_rad=np.array([r.rigging_angle_rad for r in rows]),
        rigging_rate_radps=np.array([r.rigging_rate_radps for r in rows]),
        rigging_length_m=L2, rigging_mass_ratio=MU)
    np.testing.assert_allclose(sway_amplitude(s), 0.0007, rtol=1e-5)
    assert np.max(np.abs(s.load_displacement_m)) <= 0.0007 * (1 + 1e-5)
    assert np.max(np.abs(s.load_displacement_m)) > 0.00069
