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

from antisway_ros.core.metrics import compute_metrics, RunSeries
import numpy as np
import pytest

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
    assert m.bound_s == pytest.approx(10.0 + 4 * math.acos(7 / 8) * math.sqrt(L / G))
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


def test_a_run_without_a_target_is_refused():
    s = series()
    s.target_position_m[:] = np.nan
    with pytest.raises(ValueError, match='no target'):
        compute_metrics(s)
