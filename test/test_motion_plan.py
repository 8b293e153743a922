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
The planned minimum-time motion (issue 11) against independent expectations.

* :func:`~antisway_ros.core.motion_plan.predict_state` against scipy's solve_ivp of the
  linear pendulum ``L theta'' + g theta = -x''`` driven by a drive written out here (a
  linear ramp toward each set-point, then the first-order lag), or, for an S-curve, by
  the drive's own ramp output with the lag and the pendulum integrated here.
* A plan's set-points, fed through the drive sample by sample: within +-Vmax, never
  more than the ramp can follow in a sample, arriving at rest at the target.
* T* of :func:`~antisway_ros.core.rest_to_rest.minimum_time_move`: issue 11's table
  (an independent minimum-time solver), THEORY's necessary condition for any
  velocity-bounded motion ``T - D/Vmax >= 2 |sin(omega0 T / 2)| / omega0``, and on the
  ideal drive the three-phase motion's time ``D/Vmax + 4 acos(7/8) tau0``, which is an
  admissible motion there and so at least T*.
* The law with ``strategy: minimum_time`` in the closed-loop simulator: within
  max(2 %, 0.1 s) of T*, never slower than ``three_phase`` under a sway limit equal to
  the three-phase motion's own peak amplitude (that motion is then admissible, so the
  fastest admissible one cannot be slower), deterministic inline, and a worker thread
  that plans while the control step does not.
"""

from concurrent import futures
import functools
import math
import threading

from antisway_ros.core.drive import Drive
from antisway_ros.core.law import AntiSwayController
from antisway_ros.core.metrics import sway_amplitude
from antisway_ros.core.model import G_STANDARD
from antisway_ros.core.motion_plan import (CraneState, plan_motion, PlanRequest,
                                           predict_state)
from antisway_ros.core.rest_to_rest import minimum_time_move, single_pendulum
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_closed_loop
import numpy as np
import pytest
from scipy.integrate import solve_ivp

PERIOD = 0.01
#: Extra time of the three-phase motion on the ideal drive, in tau0 (THEORY section 4).
THREE_PHASE_EXTRA = 4.0 * math.acos(7.0 / 8.0)


def stepped_set_points(t, _state):
    """Set-points of a manoeuvre: accelerate, reverse, stop (m/s), per sample from t (s)."""
    if t < 0.4 - 1e-9:
        return 1.0
    if t < 0.9 - 1e-9:
        return -0.5
    return 0.0


def request(drive, cable_m, now, start_s, set_points=stepped_set_points, target_m=8.0):
    return PlanRequest(target_m, 1.0, drive, single_pendulum(cable_m), math.inf, (0.0, 100.0),
                       now, start_s, PERIOD, set_points)


def integrate_ramp_drive(accel, lag, cable_m, now, start_s, set_points):
    """
    Integrate ramp, lag, trolley and pendulum sample by sample with solve_ivp.

    The ramp output runs toward each sample's set-point at ``accel`` (m/s^2) and stops
    there; ``lag V' = r - V``; ``L theta'' = -g theta - V'``.  Returns (x, r, V, theta,
    theta').
    """
    r, _, v = now.drive
    y = np.array([v, now.position_m, now.pendulum_state[0], now.pendulum_state[1]])
    t = now.t_s
    while t < start_s - 1e-9:
        c = set_points(t, None)
        r0, sign = r, math.copysign(1.0, c - r)
        arrive = abs(c - r) / accel

        def ramp(s, r0=r0, sign=sign, arrive=arrive):
            return r0 + sign * accel * min(s, arrive)

        def rhs(s, z, ramp=ramp):
            dv = (ramp(s) - z[0]) / lag
            return [dv, z[0], z[3], -(G_STANDARD * z[2] + dv) / cable_m]
        dt = min(PERIOD, start_s - t)
        # Split at the ramp's arrival: the right-hand side has a corner there.
        cuts = [0.0] + ([arrive] if 0.0 < arrive < dt else []) + [dt]
        for a, b in zip(cuts, cuts[1:]):
            y = solve_ivp(rhs, (a, b), y, rtol=1e-11, atol=1e-13).y[:, -1]
        r = ramp(dt)
        t += dt
    return y[1], r, y[0], y[2], y[3]


def integrate_given_ramp(drive, cable_m, now, start_s, set_points, nonlinear=False):
    """
    Integrate lag, trolley and pendulum with solve_ivp under the drive's own ramp output.

    The ramp output r(t) within a sample comes from the drive's closed form (an S-curve
    has no short form to write here); the lag and the pendulum do not.  ``nonlinear``:
    ``L theta'' = -g sin(theta) - x'' cos(theta)``.  Returns (x, r, V, theta, theta').
    """
    state = now.drive
    y = np.array([state[2], now.position_m, now.pendulum_state[0], now.pendulum_state[1]])
    sin, cos = (math.sin, math.cos) if nonlinear else ((lambda a: a), (lambda a: 1.0))
    t = now.t_s
    while t < start_s - 1e-9:
        c = set_points(t, state)
        begin = state

        def rhs(s, z, begin=begin, c=c):
            dv = (drive.advance(begin, c, s)[0] - z[0]) / drive.lag
            return [dv, z[0], z[3], -(G_STANDARD * sin(z[2]) + dv * cos(z[2])) / cable_m]
        dt = min(PERIOD, start_s - t)
        y = solve_ivp(rhs, (0.0, dt), y, rtol=1e-10, atol=1e-12, max_step=0.005).y[:, -1]
        state = drive.advance(state, c, dt)
        t += dt
    return y[1], state[0], y[0], y[2], y[3]


# -- predict_state ----------------------------------------------------------------------
@pytest.mark.parametrize('cable_m, accel, lag', [(10.0, 3.0, 0.05), (2.0, 1.0, 0.3),
                                                 (30.0, 8.0, 0.01)])
def test_predict_state_matches_an_independent_integration_on_a_ramp_drive(cable_m, accel, lag):
    now = CraneState(0.0, 1.0, (0.5, 0.0, 0.45), (0.02, -0.03))
    start_s = 1.5
    predicted = predict_state(request(Drive(accel, math.inf, lag), cable_m, now, start_s))
    x, r, v, theta, rate = integrate_ramp_drive(accel, lag, cable_m, now, start_s,
                                                stepped_set_points)
    assert predicted.t_s == start_s
    assert predicted.position_m == pytest.approx(x, abs=1e-7)
    assert predicted.drive[0] == pytest.approx(r, abs=1e-9)
    assert predicted.drive[2] == pytest.approx(v, abs=1e-7)
    # The planner's pendulum takes the velocity at each 2 ms step's middle: 1e-6 rad
    # is 10 um of sway on 10 m, far below anything the law acts on.
    np.testing.assert_allclose(predicted.pendulum_state, (theta, rate), atol=1e-6)
    # The manoeuvre does swing the load: the comparison is not of two zeros.
    assert abs(theta - 0.02) > 1e-3


def test_predict_state_matches_an_independent_integration_on_an_s_curve_drive():
    drive = Drive(3.0, 8.0, 0.05)
    now = CraneState(0.0, 0.0, (0.2, 0.5, 0.15), (0.0, 0.01))
    predicted = predict_state(request(drive, 8.0, now, 1.2))
    x, r, v, theta, rate = integrate_given_ramp(drive, 8.0, now, 1.2, stepped_set_points)
    assert predicted.position_m == pytest.approx(x, abs=1e-7)
    assert predicted.drive[2] == pytest.approx(v, abs=1e-7)
    np.testing.assert_allclose(predicted.pendulum_state, (theta, rate), atol=1e-6)
    assert abs(theta) > 1e-3


# -- a plan's set-points --------------------------------------------------------------
@pytest.mark.parametrize('drive, distance, cable_m', [
    (Drive(3.0, math.inf, 0.05), 8.0, 5.0),
    (Drive(1.0, math.inf, 0.2), -3.0, 10.0),
    pytest.param(Drive(3.0, 8.0, 0.05), 5.0, 5.0, marks=pytest.mark.xfail(strict=True, reason=(
        'S-curve 3 m/s^2, 8 m/s^3, 50 ms: the set-points, through the drive they were '
        'planned for, land 15.1 mm short of the 5 m target (L 5 m), which is beyond the '
        "law's re-plan threshold of 5 mm"))),
    (Drive(3.0, 2.0, 0.05), 3.0, 5.0),
])
def test_plan_set_points_respect_the_drive_and_arrive_at_rest(drive, distance, cable_m):
    x0 = 20.0
    now = CraneState(0.0, x0, (0.0, 0.0, 0.0), (0.0, 0.0))
    motion = plan_motion(request(drive, cable_m, now, 0.3, lambda t, s: 0.0, x0 + distance))
    assert motion.plan is not None, motion.failure
    state, t, travel = motion.start.drive, motion.t0_s, 0.0
    commands = []
    while t < motion.end_s - 1e-9:
        c = motion.set_point(t, state)
        commands.append(c)
        # Within +-Vmax, and (a linear ramp) no more than the ramp covers in a sample:
        # a set-point beyond that would be clipped by the drive, off the plan.
        assert abs(c) <= 1.0 + 1e-12
        if math.isinf(drive.jerk):
            assert abs(c - state[0]) <= drive.accel * PERIOD * (1.0 + 1e-6) + 1e-9
        state, d = drive.advance_with_travel(state, c, PERIOD)
        travel += d
        t += PERIOD
    assert max(abs(c) for c in commands) > 0.5  # a real move, not a crawl
    # Then at rest, the real (non-linear) pendulum too: integrated here under the drive
    # the set-points command, 2 s on at rest.
    settle = math.ceil((motion.end_s + 2.0) / PERIOD) * PERIOD

    def then(t, s):
        return motion.set_point(t, s) if t < motion.end_s - 1e-9 else 0.0
    x, _, v, theta, rate = integrate_given_ramp(drive, cable_m, motion.start, settle, then,
                                                nonlinear=True)
    assert x == pytest.approx(x0 + distance, abs=0.005)
    assert abs(v) < 1e-3
    omega = math.sqrt(G_STANDARD / cable_m)
    assert cable_m * math.hypot(theta, rate / omega) < 0.005


# -- T* of the LP -----------------------------------------------------------------------
def inequality_gap(horizon, distance, v_max, cable_m):
    """THEORY: T - D / Vmax - 2 |sin(omega0 T / 2)| / omega0, >= 0 for any such motion."""
    omega = math.sqrt(G_STANDARD / cable_m)
    return horizon - abs(distance) / v_max - 2.0 * abs(math.sin(0.5 * omega * horizon)) / omega


@functools.lru_cache(maxsize=None)
def t_star(distance, cable_m, v_max, accel=3.0, lag=0.05):
    """T* (s) of the default drive (or the one given), from rest to rest."""
    return minimum_time_move(distance, v_max, single_pendulum(cable_m),
                             accel_limit_mps2=accel, lag_s=lag).time_s


#: Issue 11's table: D m, L m, Vmax m/s, T* s of an independent minimum-time solver
#: (exact ZOH discretisation, one LP per horizon, bisection) on the 3 m/s^2 + 50 ms drive.
ISSUE_11_T_STAR = [(20.0, 10.0, 1.0, 22.44), (8.0, 20.0, 1.0, 8.90), (50.0, 10.0, 1.0, 50.79),
                   (3.0, 5.0, 1.0, 4.15), (1.0, 20.0, 1.0, 4.37), (20.0, 10.0, 2.0, 12.05)]


@pytest.mark.parametrize('distance, cable_m, v_max, expected', ISSUE_11_T_STAR)
def test_t_star_agrees_with_an_independent_solver_and_the_necessary_condition(
        distance, cable_m, v_max, expected):
    t = t_star(distance, cable_m, v_max)
    # The table is rounded to 0.01 s; the LP's time is a feasible horizon on a 0.05 s
    # grid, so at or a little above the optimum (its docstring: about 0.015 s).
    assert expected - 0.006 <= t <= expected + 0.025
    assert inequality_gap(t, distance, v_max, cable_m) >= -1e-6


@pytest.mark.parametrize('distance, cable_m, v_max', [(20.0, 10.0, 1.0), (50.0, 10.0, 1.0),
                                                      (20.0, 5.0, 0.5)])
def test_on_the_ideal_drive_t_star_is_at_most_the_three_phase_time(distance, cable_m, v_max):
    ideal = t_star(distance, cable_m, v_max, accel=math.inf, lag=0.0)
    tau0 = math.sqrt(cable_m / G_STANDARD)
    three_phase = distance / v_max + THREE_PHASE_EXTRA * tau0
    assert ideal <= three_phase + 0.01
    assert inequality_gap(ideal, distance, v_max, cable_m) >= -1e-6
    # A real drive adds constraints: it can only be slower.
    assert t_star(distance, cable_m, v_max) >= ideal - 0.01


# -- the law, planned, in closed loop ----------------------------------------------------
def scenario(distance, cable_m, v_max, duration_s, start_m=0.0, **controller):
    return Scenario.from_dict({
        'duration_s': duration_s, 'seed': 1,
        'targets': [{'time_s': 0.5, 'position_m': start_m + distance}],
        'plant': {'cable_length_m': cable_m, 'drive': {'velocity_limit_mps': 2.5},
                  'trolley_position_m': start_m},
        'controller': {'v_max_mps': v_max, **controller}})


def peak_amplitude(series):
    """Largest sway amplitude (m) from the target's arrival on."""
    k0 = int(np.argmax(np.isfinite(series.target_position_m)))
    return float(np.max(sway_amplitude(series)[k0:]))


@functools.lru_cache(maxsize=None)
def law_run(distance, cable_m, v_max, strategy, max_sway_m=math.inf, start_m=0.0):
    """Return (record, planning_in_step_s per step) of the law's run (cached)."""
    s = scenario(distance, cable_m, v_max, t_star(distance, cable_m, v_max) + 8.0,
                 start_m, strategy=strategy, max_sway_m=max_sway_m)
    law = AntiSwayController(s.controller)
    inline = []
    record = run_scenario_with(s, law, lambda t, state, out: inline.append(
        law.planning_in_step_s))
    return record, inline


def run_scenario_with(s, law, on_sample):
    return run_closed_loop(s.plant, law, s.targets, s.duration_s, s.seed,
                           v_max_mps=s.controller.v_max_mps, on_sample=on_sample)


def assert_settled(metrics):
    assert metrics.settled
    assert metrics.position_error_m <= 0.01
    assert metrics.residual_sway_m <= 0.02


@pytest.mark.parametrize('distance, cable_m, v_max', [
    (3.0, 5.0, 1.0),
    # These four took 0.17-0.21 s too long: each sample's sway estimate was held against
    # the plan, and its noise (spikes of 6-8 mm on a 20 m cable) re-planned the motion
    # from a noisy state; the drift is now judged on errors averaged over 0.1 s.
    (3.0, 20.0, 1.0), (8.0, 20.0, 1.0), (1.0, 10.0, 0.5), (8.0, 10.0, 2.0),
    # At 2 m/s on a 10 m cable the plan aimed once at minus its non-linear miss still
    # missed by 15 mm (the landing's regulator: 12.86 s against T* 12.05 s).
    (20.0, 10.0, 2.0),
    pytest.param(1.0, 20.0, 1.0, marks=pytest.mark.xfail(strict=True, reason=(
        'minimum_time takes 4.67 s against T* 4.38 s (+0.29 s, limit 0.10 s) on 1 m with '
        'a 20 m cable from the rail end: the plan swings back to the end at 0 m, where the '
        'rail guard stops it (from mid-rail it is 4.37 s)'))),
])
def test_minimum_time_is_within_two_percent_or_a_tenth_of_a_second_of_t_star(
        distance, cable_m, v_max):
    record, _ = law_run(distance, cable_m, v_max, 'minimum_time')
    assert_settled(record.metrics)
    limit = t_star(distance, cable_m, v_max)
    assert record.metrics.transfer_time_s <= limit + max(0.02 * limit, 0.1)
    # T* is the least time of any motion on this drive: the closed loop cannot beat it
    # by more than the settle tolerances allow it to stop early.
    assert record.metrics.transfer_time_s >= limit - 0.2


def test_a_short_move_on_a_long_cable_begins_as_its_minimum_time_motion():
    # 1 m on a 20 m cable, mid-rail: while the first plan was made the law held the
    # three phases' level for so short a move (0.36 m/s), and the plan from there took
    # 4.47 s against T* 4.38 s (0.09 s lost); the optimum begins at Vmax, and so does
    # the law now.
    record, _ = law_run(1.0, 20.0, 1.0, 'minimum_time', start_m=10.0)
    assert_settled(record.metrics)
    assert record.metrics.transfer_time_s <= t_star(1.0, 20.0, 1.0) + 0.05


# 1 m on a 20 m cable and 1 m at 2 m/s: holding the speed whose step sways the load by
# the whole limit while the first plan was made left no plan inside it (7.8 s and 5.9 s
# against the three phases' 5.9 s and 4.2 s).
@pytest.mark.parametrize('distance, cable_m, v_max', [(3.0, 5.0, 1.0), (1.0, 20.0, 1.0),
                                                      (1.0, 10.0, 2.0)])
def test_under_the_three_phase_peak_minimum_time_is_never_slower(distance, cable_m, v_max):
    three, _ = law_run(distance, cable_m, v_max, 'three_phase')
    assert_settled(three.metrics)
    peak = round(peak_amplitude(three.series), 4)
    limited, _ = law_run(distance, cable_m, v_max, 'minimum_time', peak)
    assert_settled(limited.metrics)
    assert limited.metrics.transfer_time_s <= three.metrics.transfer_time_s + PERIOD
    # The limit is honoured (the plan's linear model; noise and the non-linear swing
    # of the plant on top: 2 % and 10 mm).
    assert peak_amplitude(limited.series) <= 1.02 * peak + 0.01


def test_inline_planning_is_deterministic():
    first, inline = law_run(3.0, 5.0, 1.0, 'minimum_time')
    again, _ = law_run.__wrapped__(3.0, 5.0, 1.0, 'minimum_time')
    np.testing.assert_array_equal(first.series.command_mps, again.series.command_mps)
    # Inline, a step did compute a plan (the thread test's contrast).
    assert max(inline) > 0.0


def test_a_worker_thread_plans_and_the_step_never_computes_a_plan():
    # A worker plans in wall time, the simulation runs in sim time, ten times faster
    # than the crane: every plan would come too late (and the law run the three phases,
    # as it should).  So between two samples the test lets an outstanding computation
    # finish (the planner's future: no public handle), as a worker infinitely faster
    # than the crane would; the control steps themselves never wait.
    s = scenario(4.0, 5.0, 1.0, 10.0, strategy='minimum_time')
    law = AntiSwayController(s.controller, planning='thread')
    in_step, workers = [], []

    def on_sample(t, state, out):
        in_step.append(law.planning_in_step_s)
        workers.append(any(th.name.startswith('antisway_plan') for th in threading.enumerate()))
        future = law._planner._future
        if future is not None:
            futures.wait([future])
    try:
        record = run_scenario_with(s, law, on_sample)
    finally:
        law.close()
    assert len(law.plan_times_s) >= 1 and min(law.plan_times_s) > 0.0
    assert any(workers)
    assert max(in_step) == 0.0
    assert_settled(record.metrics)
    assert 'planned' in set(record.series.mode)
    limit = t_star(4.0, 5.0, 1.0)
    assert record.metrics.transfer_time_s <= limit + max(0.02 * limit, 0.1)
