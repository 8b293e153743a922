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
Planned motion: the minimum-time rest-to-rest move, planned off the control step.

A plan (:func:`~antisway_ros.core.rest_to_rest.minimum_time_move`) takes 0.04-0.33 s
to compute, and up to a few seconds under a binding sway limit: far more than a control
period.  So a plan is *requested* for a start time ``PLAN_DELAY_S`` (or more) ahead,
from the state the crane will be in then: the request carries the estimated state now
and the set-points the law commits to until the start (a held level, or the previous
plan's), and the planner predicts the start state with the drive's exact closed form
and the pendulum's exact linear map.  The law keeps commanding those set-points, and
takes the plan up at its start time if it is there.

Two ways to run the planner, one result: ``'inline'`` computes a plan when the law
first asks for it at or after its start time (deterministic: a simulation or a test
gets the same plan whatever the machine's speed; the step that takes it waits), and
``'thread'`` computes it in a worker thread as soon as it is requested (a real-time
node: the control step never waits, and a plan not ready at its start time is
dropped and requested again with a longer delay).

Executing a plan: the drive's ramp output should follow the plan's ``r(t)``; its ramp
generator runs toward each sample's set-point at up to its acceleration limit, so the
set-point of the sample ``[t, t + dt]`` is the plan's ``r(t + dt)``.  Units: m, s.
"""

from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
import math
import threading
import time
from typing import Callable, Optional, Sequence, Tuple

import numpy as np
from scipy.linalg import expm

from .drive import Drive, DriveState
from .errors import ParameterError
from .rest_to_rest import InitialState, minimum_time_move, PendulumBlock, RestToRestPlan

__all__ = ['PLAN_DELAY_S', 'PLANNING_MODES', 'PlanRequest', 'MotionPlan', 'Planner',
           'predict_state', 'plan_motion']

#: Shortest time from a request to the plan's start, s (inline planning: always this).
PLAN_DELAY_S = 0.3
#: Longest delay a real-time planner grows to, s.
MAX_PLAN_DELAY_S = 8.0
#: How the planner runs (see the module docstring).
PLANNING_MODES = ('inline', 'thread')
#: Prediction step of the pendulum between two set-points, s.
_PREDICTION_STEP_S = 0.002
#: Bisection steps of an S-curve drive's set-point.
_BISECTIONS = 24
#: Integration step of the non-linear pendulum along a plan, s (RK4).
NONLINEAR_STEP_S = 0.01
#: A plan's non-linear miss (sway amplitude at its end, m) worth another aimed pass ...
NONLINEAR_MISS_M = 0.003
#: ... of at most this many.
NONLINEAR_PASSES = 3


@dataclass(frozen=True)
class CraneState:
    """
    An estimated crane state at time ``t_s`` (s).

    ``drive`` is the drive state (ramp output m/s, its rate m/s^2, trolley velocity
    m/s); ``pendulum_state`` the pendulum block's state (angles rad, rates rad/s).
    """

    t_s: float
    position_m: float
    drive: DriveState
    pendulum_state: Tuple[float, ...]


@dataclass(frozen=True)
class PlanRequest:
    """
    What a plan needs: the move, the models, the state now and the set-points until the start.

    ``set_points(t, drive_state)`` returns the set-point (m/s) the law sends for the
    sample beginning at ``t`` (s) from that drive state, for ``now.t_s <= t < start_s``;
    ``period_s`` is the control period.
    """

    target_m: float
    v_max_mps: float
    drive: Drive
    pendulum: PendulumBlock
    max_sway_m: float
    rail_m: Tuple[float, float]
    now: CraneState
    start_s: float
    period_s: float
    set_points: Callable[[float, DriveState], float] = field(repr=False)
    hint_s: Optional[float] = None
    #: The drive the plan is made for, if not ``drive``: a jerk limit the law adds
    #: itself (its set-points then follow it; the drive's ramp is not the limit).
    plan_drive: Optional[Drive] = None


@dataclass(frozen=True)
class MotionPlan:
    """
    A planned move: the plan, the law time its t = 0 falls on, and where it started.

    ``failure`` names why no plan was found (then ``plan`` is None).
    """

    request: PlanRequest
    start: CraneState
    plan: Optional[RestToRestPlan]
    planning_time_s: float
    failure: str = ''
    #: The non-linear pendulum along the plan: times from the plan's start (s), the
    #: sway s (m) and s' / omega (m), linear in the angles as the estimator reports
    #: them; None: the plan's own (linear) sway.
    reference: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = field(
        default=None, repr=False)

    @property
    def t0_s(self) -> float:
        """Return the law time of the plan's start, s."""
        return self.start.t_s

    @property
    def end_s(self) -> float:
        """Return the law time the plan arrives at rest, s."""
        return self.t0_s + self.plan.time_s

    def set_point(self, t: float, state: DriveState) -> float:
        """
        Return the set-point (m/s) of the sample from t (s), the drive in ``state``.

        A ramp generator runs to its set-point at its acceleration limit: the plan's r at
        the sample's end.  An S-curve's runs there along its own jerk-limited path, which
        a moving set-point would only drag behind: the set-point is the one whose
        sample ends at the plan's ramp rate (the rate grows with the set-point; the
        output then differs by a second-order amount, as in timed_set_point).
        """
        v = self.request.v_max_mps
        u = t + self.request.period_s - self.t0_s
        drive = self.request.drive
        if math.isinf(drive.jerk) or math.isinf(drive.accel):
            return min(max(self.plan.ramp_output_at(u), -v), v)
        goal = self.plan.ramp_rate_at(u)
        dt = self.request.period_s
        lo, hi = -v, v
        rate = lambda c: drive.advance(state, c, dt)[1]  # noqa: E731
        if goal <= rate(lo):
            return lo
        if goal >= rate(hi):
            return hi
        for _ in range(_BISECTIONS):
            c = 0.5 * (lo + hi)
            if rate(c) < goal:
                lo = c
            else:
                hi = c
        return 0.5 * (lo + hi)

    def position_at(self, t: float) -> float:
        """Return the planned trolley position at law time t, m."""
        return self.plan.position_at(t - self.t0_s)  # (the plan's x starts at x0)

    def velocity_at(self, t: float) -> float:
        """Return the planned trolley velocity at law time t, m/s."""
        return self.plan.velocity_at(t - self.t0_s)

    def sway_state_at(self, t: float, omega_radps: float) -> complex:
        """Return the planned load sway as s + i s'/omega (m) at law time t."""
        u = t - self.t0_s
        if self.reference is not None:
            times, sway, rate = self.reference
            return complex(float(np.interp(u, times, sway)),
                           float(np.interp(u, times, rate)) / omega_radps)
        h = 1e-3
        # Inside the plan (a difference across its start would see the held state).
        u = min(max(u, h), self.plan.time_s - h)
        s0, s1 = self.plan.sway_at(u - h), self.plan.sway_at(u + h)
        return complex(0.5 * (s0 + s1), (s1 - s0) / (2.0 * h) / omega_radps)


def _pendulum_maps(block: PendulumBlock, dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (F, G): w(t + dt) = F w(t) + G V over a step of constant trolley velocity V.

    In the coordinates ``w = z - b V`` the block is ``w' = A w + A b V``; the map is the
    exponential of the augmented matrix (exact for a constant V).
    """
    a = np.asarray(block.a_matrix, dtype=float)
    b = np.asarray(block.b_vector, dtype=float)
    n = len(b)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a
    m[:n, n] = a @ b
    e = expm(m * dt)
    return e[:n, :n], e[:n, n]


def predict_state(request: PlanRequest) -> CraneState:
    """
    Return the crane state at ``request.start_s`` under the request's set-points.

    The drive advances exactly (its closed form) sample by sample; the pendulum by its
    exact map over short steps of the drive's velocity (taken at each step's middle).
    """
    now = request.now
    drive = request.drive
    b = np.asarray(request.pendulum.b_vector, dtype=float)
    state = now.drive
    x = now.position_m
    w = np.asarray(now.pendulum_state, dtype=float) - b * state[2]
    t = now.t_s
    maps = {}
    while t < request.start_s - 1e-9:
        dt = min(request.period_s, request.start_s - t)
        command = request.set_points(t, state)
        n = max(1, int(math.ceil(dt / _PREDICTION_STEP_S)))
        h = dt / n
        if h not in maps:
            maps[h] = _pendulum_maps(request.pendulum, h)
        f, g = maps[h]
        mids = (np.arange(n) + 0.5) * h
        for v in drive.velocity_at(state, command, mids):
            w = f @ w + g * v
        state, travel = drive.advance_with_travel(state, command, dt)
        x += travel
        t += dt
    z = w + b * state[2]
    return CraneState(request.start_s, x, state, tuple(float(v) for v in z))


def _initial(request: PlanRequest, start: CraneState) -> InitialState:
    """Return the planner's initial state, the ramp state kept inside the drive's limits."""
    v, drive = request.v_max_mps, request.plan_drive or request.drive
    r, rate, vel = start.drive
    r = min(max(r, -v), v)
    if math.isfinite(drive.accel):
        rate = min(max(rate, -drive.accel), drive.accel)
    if math.isfinite(drive.jerk) and rate != 0.0:
        # A rate that would carry r past Vmax before the jerk limit stops it is cut.
        room = v - r if rate > 0.0 else v + r
        rate = math.copysign(min(abs(rate), math.sqrt(max(0.0, 2.0 * drive.jerk * room))),
                             rate)
    if drive.lag == 0.0:
        vel = r
    return InitialState(start.position_m, vel, r, rate, start.pendulum_state)


def nonlinear_sway(plan: RestToRestPlan, pendulum: PendulumBlock, z0: Sequence[float],
                   step_s: float = NONLINEAR_STEP_S):
    """
    Return (times s, theta rad, theta' rad/s) of the non-linear pendulum along a plan.

    A single pendulum: ``theta'' = A10 sin(theta) + b1 x'' cos(theta)`` with the linear
    block's own coefficients (``-g / L`` and ``-1 / L``), the trolley acceleration of
    the plan, RK4 from ``z0``.
    """
    a10, b1 = float(pendulum.a_matrix[1, 0]), float(pendulum.b_vector[1])
    n = max(2, int(math.ceil(plan.time_s / step_s)))
    h = plan.time_s / n
    half = np.arange(2 * n + 1) * (0.5 * h)
    accel = np.gradient(plan.velocity_at(half), 0.5 * h)
    theta, rate = float(z0[0]), float(z0[1])
    thetas, rates = np.empty(n + 1), np.empty(n + 1)
    thetas[0], rates[0] = theta, rate
    sin, cos = math.sin, math.cos
    for k in range(n):
        a0, am, a1 = accel[2 * k], accel[2 * k + 1], accel[2 * k + 2]
        k1t, k1r = rate, a10 * sin(theta) + b1 * a0 * cos(theta)
        t2, r2 = theta + 0.5 * h * k1t, rate + 0.5 * h * k1r
        k2t, k2r = r2, a10 * sin(t2) + b1 * am * cos(t2)
        t3, r3 = theta + 0.5 * h * k2t, rate + 0.5 * h * k2r
        k3t, k3r = r3, a10 * sin(t3) + b1 * am * cos(t3)
        t4, r4 = theta + h * k3t, rate + h * k3r
        k4t, k4r = r4, a10 * sin(t4) + b1 * a1 * cos(t4)
        theta += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
        rate += h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r)
        thetas[k + 1], rates[k + 1] = theta, rate
    return half[::2], thetas, rates


def plan_motion(request: PlanRequest) -> MotionPlan:
    """
    Return the minimum-time plan of a request (or its failure, named).

    A single pendulum swings non-linearly: where the plan's own (linear) pendulum
    arrives at rest, the real one misses by what the non-linear model integrates along
    the plan.  The plan is made again with the linear pendulum aimed at minus that miss,
    and again while the miss left exceeds :data:`NONLINEAR_MISS_M` (at most
    :data:`NONLINEAR_PASSES` passes: at 2 m/s on a 10 m cable one left 15 mm of the
    53 mm); the non-linear sway along it is the reference the law compares the estimate
    with.
    """
    started = time.perf_counter()
    start = predict_state(request)
    drive = request.plan_drive or request.drive
    block = request.pendulum

    def solve(final=(), hint=request.hint_s):
        return minimum_time_move(
            request.target_m - start.position_m, request.v_max_mps, block,
            accel_limit_mps2=drive.accel, jerk_limit_mps3=drive.jerk, lag_s=drive.lag,
            initial=_initial(request, start), max_sway_m=request.max_sway_m,
            rail_min_m=request.rail_m[0], rail_max_m=request.rail_m[1],
            horizon_hint_s=hint, final_pendulum_state=final)

    reference = None
    try:
        plan = solve()
        if block.size == 2 and math.isfinite(drive.accel) and plan.time_s > 0.0:
            _, theta, rate = nonlinear_sway(plan, block, start.pendulum_state)
            aimed = (0.0, 0.0)
            omega = math.sqrt(-float(block.a_matrix[1, 0]))
            length = abs(float(block.sway_row[0]))
            for passes in range(NONLINEAR_PASSES):
                if passes and length * math.hypot(theta[-1],
                                                  rate[-1] / omega) <= NONLINEAR_MISS_M:
                    break
                aimed = (aimed[0] - theta[-1], aimed[1] - rate[-1])
                try:
                    plan = solve(aimed, plan.time_s)
                except ParameterError:
                    break  # (e.g. a sway limit the offset crosses): the plan before
                times, theta, rate = nonlinear_sway(plan, block, start.pendulum_state)
                z = np.vstack([theta, rate])
                reference = (times, block.sway_row @ z, block.sway_rate_row @ z)
    except ParameterError as e:
        return MotionPlan(request, start, None, time.perf_counter() - started, str(e))
    return MotionPlan(request, start, plan, time.perf_counter() - started,
                      reference=reference)


class Planner:
    """
    One outstanding plan request at a time, computed inline or in a worker thread.

    ``request(r)`` replaces any outstanding request; ``poll(t)`` returns the plan once
    its start time has come (``'inline'``: computed then; ``'thread'``: if it is done,
    else ``'late'``), or None before that.
    """

    def __init__(self, mode: str = 'inline'):
        if mode not in PLANNING_MODES:
            raise ParameterError(f'planning must be one of {PLANNING_MODES}, got {mode!r}')
        self.mode = mode
        self._pending: Optional[PlanRequest] = None
        self._future: Optional[Future] = None
        self._executor: Optional[ThreadPoolExecutor] = None
        self._lock = threading.Lock()
        self.planning_times_s: Sequence[float] = []
        self.longest_s = 0.0

    @property
    def pending(self) -> Optional[PlanRequest]:
        """Return the outstanding request, or None."""
        return self._pending

    def delay_s(self) -> float:
        """Return the delay to ask for, s: fixed inline, else twice the longest plan so far."""
        if self.mode == 'inline':
            return PLAN_DELAY_S
        return min(max(PLAN_DELAY_S, 2.0 * self.longest_s), MAX_PLAN_DELAY_S)

    def request(self, request: PlanRequest) -> None:
        """Ask for a plan (any outstanding request is dropped)."""
        self.cancel()
        self._pending = request
        if self.mode == 'thread':
            if self._executor is None:
                self._executor = ThreadPoolExecutor(1, thread_name_prefix='antisway_plan')
            self._future = self._executor.submit(plan_motion, request)

    def cancel(self) -> None:
        """Drop the outstanding request (a running computation finishes unused)."""
        self._pending = None
        if self._future is not None:
            self._future.cancel()
        self._future = None

    def poll(self, t: float):
        """
        Return the plan of the outstanding request at law time t (s).

        None before its start time; a :class:`MotionPlan` at or after it; the string
        ``'late'`` if a worker has not finished by then (the request is dropped).
        """
        request = self._pending
        if request is None or t < request.start_s - 1e-9:
            return None
        if self.mode == 'inline':
            result = plan_motion(request)
        elif self._future.done():
            result = self._future.result()
        else:
            self.longest_s = max(self.longest_s, t - request.now.t_s)
            self.cancel()
            return 'late'
        self._pending, self._future = None, None
        self.planning_times_s = list(self.planning_times_s) + [result.planning_time_s]
        self.longest_s = max(self.longest_s, result.planning_time_s)
        return result

    def close(self) -> None:
        """Stop the worker thread (if any)."""
        self.cancel()
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = None
