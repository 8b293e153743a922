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
The benchmark shapers on an exact linear pendulum simulated here (not the project plant).

The load's displacement from below the trolley, ``q = L theta``, obeys
``q'' + w^2 q = -x''``.  The trolley speed is held constant between samples (an ideal
drive), so each change of speed dV at a sample kicks ``q'`` by ``-dV`` and in between
``q`` rotates freely: the simulation below is exact.  The expected numbers are closed
forms: a step of Vmax leaves a sway of amplitude ``Vmax / w``, so a plain move of
length D leaves ``2 (Vmax / w) |sin(w D / (2 Vmax))|``; a shaper whose impulses
``A_i`` at ``t_i`` are tuned to ``w'`` scales that by ``|sum A_i exp(-j w t_i)|``.
"""

import cmath
import math

from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.law import Mode
from antisway_ros.core.plant import Measurements
from antisway_ros.core.sample import Reading, Sample
from antisway_ros.core.shapers import VelocityStep, ZVDShaper, ZVShaper
import pytest

G = 9.80665
V_MAX = 1.0
PERIOD = 0.01
#: Cable length whose half period pi sqrt(L/g) is exactly 2 s: every shaper edge of a
#: move starting on a sample with D / Vmax a whole number of samples falls on a sample.
L_ALIGNED = G * (2.0 / math.pi) ** 2
#: The textbook shapers: raw velocity steps (no ramp for the drive).
CONFIG = ControllerConfig(v_max_mps=V_MAX, g_mps2=G, drive_compensation=False)


def run(shaper, target_m, start_m, length_m, true_length_m=None, duration_s=20.0,
        retarget=None):
    """
    Drive ``shaper`` sample by sample and simulate the exact linear pendulum.

    Returns (trolley position m, residual sway amplitude m, outputs).  The sensors
    report the true position and velocity and ``length_m`` as the cable length; the
    pendulum has ``true_length_m`` (default: the same).  ``retarget`` = (t s, target m).
    """
    w = math.sqrt(G / (true_length_m or length_m))
    x, v, q, q_rate = start_m, 0.0, 0.0, 0.0
    outputs = []
    # A step before the target, as in a running loop: the shaper learns the period.
    shaper.step(Measurements(0.0, 0.0, x, length_m), -PERIOD)
    shaper.set_target(target_m, 0.0)
    for k in range(int(round(duration_s / PERIOD))):
        t = k * PERIOD
        if retarget is not None and abs(t - retarget[0]) < 1e-9:
            shaper.set_target(retarget[1], t)
        out = shaper.step(Measurements(q / length_m, v, x, length_m), t)
        outputs.append((t, out))
        q_rate -= out.velocity_command_mps - v
        v = out.velocity_command_mps
        c, s = math.cos(w * PERIOD), math.sin(w * PERIOD)
        q, q_rate = q * c + q_rate / w * s, -q * w * s + q_rate * c
        x += v * PERIOD
    return x, math.hypot(q, q_rate / w), outputs


def run_through_drive(shaper, target_m, length_m, accel, lag, duration_s=16.0, substeps=20):
    """
    Like :func:`run` from 0 m, with a drive between command and trolley (written here).

    The ramp generator moves r toward the held command at ``accel`` (m/s^2) and the
    speed follows r with the lag ``lag`` (s): V' = (r - V) / lag.  The pendulum
    ``q'' = -w^2 q - V'`` is integrated with RK4, ``substeps`` per sample.
    Returns (trolley position m, residual sway amplitude m, outputs).
    """
    w2 = G / length_m
    y = [0.0, 0.0, 0.0, 0.0]   # x, V, q, q'
    ref = 0.0
    outputs = []
    shaper.step(Measurements(0.0, 0.0, 0.0, length_m), -PERIOD)
    shaper.set_target(target_m, 0.0)
    h = PERIOD / substeps
    for k in range(int(round(duration_s / PERIOD))):
        out = shaper.step(Measurements(y[2] / length_m, y[1], y[0], length_m), k * PERIOD)
        outputs.append((k * PERIOD, out))
        c = out.velocity_command_mps

        def ramp(s, r0=ref, c=c):
            return r0 + math.copysign(min(accel * s, abs(c - r0)), c - r0)

        def rhs(s, y):
            acc = (ramp(s) - y[1]) / lag
            return [y[1], acc, y[3], -w2 * y[2] - acc]

        for i in range(substeps):
            s0 = i * h
            k1 = rhs(s0, y)
            k2 = rhs(s0 + h / 2, [a + h / 2 * b for a, b in zip(y, k1)])
            k3 = rhs(s0 + h / 2, [a + h / 2 * b for a, b in zip(y, k2)])
            k4 = rhs(s0 + h, [a + h * b for a, b in zip(y, k3)])
            y = [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
        ref = ramp(PERIOD)
    return y[0], math.hypot(y[2], y[3] / math.sqrt(w2)), outputs


def plain_residual(distance_m, length_m):
    w = math.sqrt(G / length_m)
    return 2.0 * V_MAX / w * abs(math.sin(w * distance_m / (2.0 * V_MAX)))


def modes_at(outputs, times):
    table = {round(t / PERIOD): out.mode for t, out in outputs}
    return [table[round(t / PERIOD)] for t in times]


def test_plain_step_leaves_the_closed_form_sway():
    x, residual, outputs = run(VelocityStep(CONFIG), 17.3, 10.0, L_ALIGNED)
    assert x == pytest.approx(17.3, abs=1e-12)
    assert residual == pytest.approx(plain_residual(7.3, L_ALIGNED), rel=1e-9)
    assert residual > 0.5 * V_MAX * math.sqrt(L_ALIGNED / G)
    commands = {round(t / PERIOD): out.velocity_command_mps for t, out in outputs}
    assert commands[0] == V_MAX and commands[729] == V_MAX and commands[730] == 0.0


@pytest.mark.parametrize('shaper_class, half_periods, levels', [
    (ZVShaper, 1, (0.5, 1.0, 0.5)),
    (ZVDShaper, 2, (0.25, 0.75, 1.0, 0.75, 0.25)),
])
def test_shaped_move_is_sway_free_and_lasts_d_over_v_plus_the_delay(
        shaper_class, half_periods, levels):
    distance = 7.0   # longer than the shaper: a cruise at Vmax in between
    x, residual, outputs = run(shaper_class(CONFIG), 10.0 + distance, 10.0, L_ALIGNED)
    assert x == pytest.approx(10.0 + distance, abs=1e-12)
    assert residual < 1e-12
    half = math.pi * math.sqrt(L_ALIGNED / G)
    duration = distance / V_MAX + half_periods * half
    moving = [t for t, out in outputs if out.velocity_command_mps != 0.0]
    assert moving[0] == 0.0
    assert moving[-1] == pytest.approx(duration - PERIOD, abs=1e-9)
    # The reference climbs in equal steps every half period, cruises, and comes down.
    edges = [i * half for i in range(half_periods + 1)]
    edges += [distance / V_MAX + i * half for i in range(half_periods + 1)]
    distinct = []
    for t, out in outputs:
        if not distinct or out.velocity_command_mps != distinct[-1]:
            distinct.append(out.velocity_command_mps)
    assert distinct == pytest.approx(list(levels) + [0.0])
    assert modes_at(outputs, [edges[0], edges[half_periods] - PERIOD]) == [Mode.START] * 2
    assert modes_at(outputs, [edges[half_periods], edges[half_periods + 1] - PERIOD]) \
        == [Mode.CRUISE] * 2
    assert modes_at(outputs, [edges[half_periods + 1], duration - PERIOD]) \
        == [Mode.BRAKING] * 2
    assert modes_at(outputs, [duration]) == [Mode.SETTLED]


def test_braking_point_is_where_the_shaped_reference_starts_to_slow():
    _, _, outputs = run(ZVShaper(CONFIG), 17.0, 10.0, L_ALIGNED)
    # Braking starts at D / Vmax; the ZV reference then lags the step by Vmax pi tau0 / 2.
    expected = 17.0 - V_MAX * math.pi * math.sqrt(L_ALIGNED / G) / 2.0
    assert outputs[0][1].braking_point_m == pytest.approx(expected, abs=1e-12)
    assert outputs[0][1].target_position_m == 17.0
    assert math.isnan(outputs[0][1].psi) and math.isnan(outputs[0][1].phi)


@pytest.mark.parametrize('shaper_class', [ZVShaper, ZVDShaper])
def test_short_and_backward_moves_end_at_the_target_without_sway(shaper_class):
    # 1.3 s of unshaped motion is shorter than the shaper: the impulses' pulses overlap.
    x, residual, _ = run(shaper_class(CONFIG), 8.7, 10.0, L_ALIGNED)
    assert x == pytest.approx(8.7, abs=1e-12)
    assert residual < 1e-12


@pytest.mark.parametrize('shaper_class', [ZVShaper, ZVDShaper])
def test_off_grid_edges_still_end_exactly_at_the_target(shaper_class):
    # L = 7.3 m puts the shaper's edges between samples.  The command is the mean over
    # the sample, so the distance is exact; the sway left is second order in the sample
    # period, far below the plain step's.
    length = 7.3
    x, residual, _ = run(shaper_class(CONFIG), 16.0, 10.0, length)
    assert x == pytest.approx(16.0, abs=1e-12)
    assert residual < 1e-4 * V_MAX * math.sqrt(length / G)
    assert plain_residual(6.0, length) > 0.5 * V_MAX * math.sqrt(length / G)


@pytest.mark.parametrize('shaper_class, sensitivity', [
    (ZVShaper, lambda x: abs(math.cos(x / 2.0))),
    (ZVDShaper, lambda x: math.cos(x / 2.0) ** 2),
])
def test_wrong_cable_reading_mistunes_the_shaper(shaper_class, sensitivity):
    # The sensor reads 21 % long: the shaper is tuned to w' = w / 1.1, its delay pi / w'
    # is 1.1 half periods of the real pendulum, x = w pi / w' = 1.1 pi, and
    # |sum A_i exp(-j i x)| is |cos(x/2)| (ZV) or cos(x/2)^2 (ZVD).
    true_length = L_ALIGNED / 1.21
    x, residual, _ = run(shaper_class(CONFIG), 17.0, 10.0, L_ALIGNED, true_length)
    assert x == pytest.approx(17.0, abs=1e-12)
    expected = plain_residual(7.0, true_length) * sensitivity(1.1 * math.pi)
    assert residual == pytest.approx(expected, rel=1e-9)
    assert residual > 1e-3


def test_target_during_a_move_redirects_it_without_sway():
    # At 3 s the unshaped reference has reached 13 m; sent back to 12 m it reverses
    # for 1 s, and the ZV shaped move ends 2 s (pi tau0) later, at 12 m, sway-free.
    x, residual, outputs = run(ZVShaper(CONFIG), 17.0, 10.0, L_ALIGNED, retarget=(3.0, 12.0))
    assert x == pytest.approx(12.0, abs=1e-12)
    assert residual < 1e-12
    assert modes_at(outputs, [5.99, 6.0]) == [Mode.BRAKING, Mode.SETTLED]


def test_idle_before_a_target_and_fault_without_a_usable_sample():
    shaper = ZVShaper(CONFIG.replaced(measurement_timeout_s=0.1))
    good = Measurements(0.0, 0.0, 10.0, L_ALIGNED)
    out = shaper.step(good, 0.0)
    assert (out.mode, out.velocity_command_mps) == (Mode.IDLE, 0.0)
    shaper.set_target(12.0, 0.01)
    for k, length in enumerate([math.nan, 0.1, 500.0]):
        # Non-finite or implausible cable readings: the move cannot be tuned, so wait.
        out = shaper.step(Measurements(0.0, 0.0, 10.0, length), 0.01 * (k + 1))
        assert (out.mode, out.velocity_command_mps) == (Mode.IDLE, 0.0)
        assert out.target_position_m == 12.0
    out = shaper.step(Measurements(0.0, 0.0, 10.0, math.nan), 0.2)
    assert (out.mode, out.velocity_command_mps) == (Mode.FAULT, 0.0)
    out = shaper.step(good, 0.21)
    assert out.mode is Mode.FAULT      # the move was abandoned; a new target restarts
    shaper.set_target(12.0, 0.22)
    out = shaper.step(good, 0.22)
    assert out.mode is Mode.START and out.velocity_command_mps > 0.0


def test_a_sample_steps_the_shaper_with_its_latest_values():
    # Open loop: from a Sample the shaper takes the latest value of each measurement,
    # whatever its stamp, so the move is the one the same values give as Measurements;
    # a measurement without a reading is no usable sample yet.
    by_sample, by_values = ZVShaper(CONFIG), ZVShaper(CONFIG)
    waiting = by_sample.step(Sample(trolley_position_m=Reading(10.0, -0.2)), -PERIOD)
    assert waiting.mode is Mode.IDLE
    by_values.step(Measurements(0.0, 0.0, 10.0, math.nan), -PERIOD)
    for shaper in (by_sample, by_values):
        shaper.set_target(14.0, 0.0)
    for k in range(800):
        t = k * PERIOD
        x = 10.0 + 0.004 * k
        stale = t - 0.05   # readings taken a while ago
        a = by_sample.step(Sample(Reading(0.01, stale), Reading(0.4, stale), Reading(x, stale),
                                  Reading(L_ALIGNED, stale)), t)
        b = by_values.step(Measurements(0.01, 0.4, x, L_ALIGNED), t)
        assert a == b, k
    assert a.mode is Mode.SETTLED and a.target_position_m == 14.0


@pytest.mark.parametrize('value, match', [
    (math.nan, 'finite'), ('here', 'number'), (150.0, 'rail'), (-1.0, 'rail'),
])
def test_bad_target_is_rejected(value, match):
    with pytest.raises(ParameterError, match=match):
        VelocityStep(CONFIG).set_target(value, 0.0)


def test_bad_config_is_rejected():
    with pytest.raises(ParameterError, match='ControllerConfig'):
        ZVDShaper({'v_max_mps': 1.0})


ACCEL, LAG = 3.0, 0.05


def test_compensated_shapers_ramp_within_the_drive_limit():
    # With drive_compensation the unshaped steps are ramped at the drive's limit a:
    # the move lasts D / Vmax + k pi tau0 + Vmax / a, and the command never changes by
    # more than a per second between samples.
    config = CONFIG.replaced(drive_compensation=True, drive_accel_limit_mps2=ACCEL)
    half = math.pi * math.sqrt(L_ALIGNED / G)
    for shaper_class, k in ((VelocityStep, 0), (ZVShaper, 1), (ZVDShaper, 2)):
        x, residual, outputs = run(shaper_class(config), 17.0, 10.0, L_ALIGNED)
        assert x == pytest.approx(17.0, abs=1e-12)
        commands = [out.velocity_command_mps for _, out in outputs]
        assert max(abs(b - a) for a, b in zip(commands, commands[1:])) \
            <= ACCEL * PERIOD * (1 + 1e-9)
        moving = [t for t, out in outputs if out.velocity_command_mps != 0.0]
        duration = 7.0 / V_MAX + k * half + V_MAX / ACCEL
        assert moving[-1] == pytest.approx(duration - PERIOD, abs=PERIOD + 1e-9)
        assert modes_at(outputs, [moving[-1] + PERIOD]) == [Mode.SETTLED]


def test_rate_limited_drive_detunes_raw_zvd_and_compensation_restores_it():
    # Raw ZVD steps of 1/4, 1/2, 1/4 Vmax ramp for different times (dV / a), so the
    # drive delays them unequally.  Each ramp is an acceleration pulse of dV over
    # d = |dV| / a: its sway phasor is dV exp(j w t) (exp(j w d) - 1) / (j w d), and the
    # lag scales the sum by 1 / |1 + j w T|; the residual amplitude is |sum| / w.
    w = math.sqrt(G / L_ALIGNED)
    half = math.pi / w
    steps = [(0.0, 0.25), (half, 0.5), (2 * half, 0.25),
             (7.0, -0.25), (7.0 + half, -0.5), (7.0 + 2 * half, -0.25)]
    phasor = sum(dv * cmath.exp(1j * w * t) * (cmath.exp(1j * w * abs(dv) / ACCEL) - 1)
                 / (1j * w * abs(dv) / ACCEL) for t, dv in steps)
    expected = abs(phasor) / w / abs(1 + 1j * w * LAG)
    x, raw, _ = run_through_drive(ZVDShaper(CONFIG), 7.0, L_ALIGNED, ACCEL, LAG)
    assert x == pytest.approx(7.0, abs=1e-9)
    assert raw == pytest.approx(expected, rel=1e-4)
    assert raw > 0.01
    config = CONFIG.replaced(drive_compensation=True, drive_accel_limit_mps2=ACCEL)
    x, compensated, _ = run_through_drive(ZVDShaper(config), 7.0, L_ALIGNED, ACCEL, LAG)
    assert x == pytest.approx(7.0, abs=1e-9)
    assert compensated < 0.05 * raw
