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
Minimum transfer time of the phase-plane oscillator, by linear programming.

A second method, independent of the switch lines, for the benchmark's reference
time: it uses only the dimensionless dynamics of :mod:`antisway_ros.core.model`::

    psi' = phi,   phi' = u - psi,   |u| <= 1       (' = d / d(t / tau0))

and knows nothing of bang-bang arcs, semicircles or switch points.  All times are
dimensionless (multiply by tau0 = sqrt(L/g) for seconds).

Method
------
Split a horizon ``T`` into ``N`` steps of ``h = T / N`` and hold ``u_k`` constant on
step ``k``.  The free flow is a clockwise rotation, so this zero-order-hold map is
exact, not an approximation of the ODE::

    x(T) = Rot(T) x0 + 2 sin(h/2) sum_k u_k (sin m_k, cos m_k)

with ``m_k`` the time to go at the middle of step ``k``.  Whether the target ``xT``
can be reached (within ``ARRIVAL_BOX`` = 1e-9 in each component) is then a linear
feasibility problem in ``u`` in ``[-1, 1]^N`` with two pairs of rows, solved by HiGHS;
a "feasible" answer is re-checked in unscaled units.

*Upper bound.*  A piecewise-constant control is an admissible control, so a horizon
that is feasible for it is >= the continuous minimum time ``T*``.  So is a single
constant arc ``u = +-1`` that runs through the target (a state on a last arc, where
the discrete problem is feasible only for horizons on its grid).

*Lower bound.*  In a unit direction ``d`` the support function of the continuous
reachable set is ``int |f|`` and that of the discrete one ``sum_k |int_k f|``, with
``f(t) = d . exp(A (T - t)) B`` a unit-frequency, unit-amplitude sinusoid.  Only the
steps that contain a zero of ``f`` (at most ``floor(T / pi) + 1``) lose anything,
each at most ``h^2 / 4`` (|f'| <= 1).  So the continuous reachable set lies within
``eps = (floor(T / pi) + 1) h^2 / 4`` of the discrete one, and if even the relaxed
problem ``|x(T) - xT|_i <= ARRIVAL_BOX + eps`` is infeasible, then ``T < T*``.

The target is an equilibrium that a bounded control can hold (``phi = 0``,
``|psi| <= 1``), so reachability is monotone in ``T``; bisection on both problems
gives a bracket ``T_lo <= T* <= T_hi``.  Every bracket end is a horizon that was
actually tested, so the bracket holds even where the discrete problem is not exactly
monotone in ``T``.

Accuracy and cost (measured): the bracket width is about ``0.1 h^2 T``.  The step is
chosen from ``tol`` (h = sqrt(5 tol), 0.022 for the default 1e-4) and halved until
``T_hi - T_lo <= 2 tol T_hi``, so the returned midpoint is within ``tol`` (relative)
of ``T*``.  From rest to the start target the default gives the bracket
[1.823404, 1.823609] around the exact 1.823477.  About 25 LPs of ~100 variables per
state, 30-70 ms; 500 random states in about 30 s on one core.
"""

from concurrent.futures import ProcessPoolExecutor
import math
from typing import Callable, Sequence, Tuple, Union

import numpy as np
from scipy.optimize import linprog

from .errors import ParameterError

__all__ = ['TARGETS', 'bisect_feasible', 'minimum_time', 'minimum_time_bounds', 'minimum_times']

#: Named targets: start (load at Vmax, no sway) and braking (load at rest, no sway).
TARGETS = {'start': (1.0, 0.0), 'braking': (0.0, 0.0)}

#: Allowed range of the relative accuracy ``tol``: below 1e-5 the LP's own feasibility
#: tolerance dominates; above 1e-2 the result is no use as a reference.
TOL_RANGE = (1e-5, 1e-2)

#: Longest horizon searched, dimensionless (about 100 natural periods).
MAX_TIME = 600.0

#: Fewest steps per horizon: short horizons (states near the target) need the
#: resolution as much as long ones.
_MIN_STEPS = 24

#: Half-width of the box around the target that counts as arrived, dimensionless.
ARRIVAL_BOX = 1e-9

#: Refinements (halving the step) before giving up on ``tol``.
_MAX_REFINEMENTS = 6

Target = Union[str, Tuple[float, float]]


def _check_finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f'{name} must be a finite number, got {value!r}') from None
    if not math.isfinite(v):
        raise ParameterError(f'{name} must be a finite number, got {value!r}')
    return v


def _check_target(target: Target) -> Tuple[float, float]:
    """Return the target as (psi, phi); it must be an equilibrium the control can hold."""
    if isinstance(target, str):
        if target not in TARGETS:
            raise ParameterError(f'target must be one of {", ".join(map(repr, TARGETS))} '
                                 f'or a pair (psi, 0) with |psi| <= 1, got {target!r}')
        return TARGETS[target]
    try:
        psi_t, phi_t = target
    except (TypeError, ValueError):
        raise ParameterError(f'target must be a name or a pair (psi, 0) with |psi| <= 1, '
                             f'got {target!r}') from None
    psi_t = _check_finite('target psi', psi_t)
    phi_t = _check_finite('target phi', phi_t)
    if phi_t != 0.0 or abs(psi_t) > 1.0:
        raise ParameterError(f'target must be an equilibrium (psi, 0) with |psi| <= 1 (the '
                             f'control must hold it), got {target!r}')
    return psi_t, phi_t


def _check_tol(tol) -> float:
    tol = _check_finite('tol', tol)
    lo, hi = TOL_RANGE
    if not lo <= tol <= hi:
        raise ParameterError(f'tol = {tol:g} is outside [{lo:g}, {hi:g}] (relative accuracy)')
    return tol


class _Horizon:
    """Feasibility of hitting the target at a horizon, with a fixed step size."""

    def __init__(self, x0: np.ndarray, x_target: np.ndarray, step: float, min_steps: int):
        self.x0, self.x_target = x0, x_target
        self.step, self.min_steps = step, min_steps
        self.lp_count = 0

    def _problem(self, horizon: float):
        """Return (unit columns, miss, slack, step gain) of the LP at ``horizon``."""
        n = max(self.min_steps, math.ceil(horizon / self.step))
        h = horizon / n
        # Step k moves the end state by u_k 2 sin(h/2) (sin m_k, cos m_k), m_k = the
        # time to go at the step's middle; written so to avoid the cancellation in
        # e(s - h) - e(s), and divided by the gain so the LP's coefficients are O(1).
        m = horizon - (np.arange(n) + 0.5) * h
        columns = np.stack([np.sin(m), np.cos(m)])
        gain = 2.0 * math.sin(0.5 * h)
        c, si = math.cos(horizon), math.sin(horizon)
        free = np.array([c * self.x0[0] + si * self.x0[1], -si * self.x0[0] + c * self.x0[1]])
        slack = (math.floor(horizon / math.pi) + 1) * h * h / 4.0
        return columns, self.x_target - free, slack, gain

    def _solve(self, columns: np.ndarray, miss: np.ndarray, box: float, gain: float) -> bool:
        """Tell whether some u in [-1, 1]^N has |gain columns u - miss|_i <= box."""
        self.lp_count += 1
        res = linprog(np.zeros(columns.shape[1]), bounds=(-1.0, 1.0), method='highs',
                      options={'primal_feasibility_tolerance': 1e-10},
                      A_ub=np.vstack([columns, -columns]),
                      b_ub=np.concatenate([miss + box, box - miss]) / gain)
        if res.status != 0:
            return False
        # HiGHS judges feasibility on scaled rows and bounds, so a control slightly over
        # the limit could pass: the answer is checked again in the unscaled units, with
        # room for the rounding of a solution that lies on the box (about 1e-14).
        u = np.clip(res.x, -1.0, 1.0)
        return float(np.max(np.abs(gain * (columns @ u) - miss))) <= box + 1e-11

    def exact(self, horizon: float) -> bool:
        """Tell whether a piecewise-constant control reaches the arrival box at ``horizon``."""
        columns, miss, _, gain = self._problem(horizon)
        return self._solve(columns, miss, ARRIVAL_BOX, gain)

    def relaxed(self, horizon: float) -> bool:
        """Tell whether the relaxed problem is feasible (if not, T* > ``horizon``)."""
        columns, miss, slack, gain = self._problem(horizon)
        return self._solve(columns, miss, ARRIVAL_BOX + slack, gain)


def bisect_feasible(feasible: Callable[[float], bool], lo: float, hi: float,
                    width: float) -> Tuple[float, float]:
    """
    Shrink [lo, hi] (lo infeasible or 0, hi feasible) to ``width``.

    Shared with :mod:`antisway_ros.core.rest_to_rest`: both bisect a horizon on the
    feasibility of one LP per horizon.
    """
    while hi - lo > width:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def _single_arc_time(x0: np.ndarray, x_target: np.ndarray) -> float:
    """
    Return the time to the target with one constant control u = +-1, or inf.

    An admissible control, so an upper bound.  It matters for a state on a last arc:
    there the discrete problem is feasible only for a horizon on the grid, and the
    LP's upper bound would be a whole step late.
    """
    best = math.inf
    for u in (-1.0, 1.0):
        r0 = math.hypot(x0[0] - u, x0[1])
        r_target = math.hypot(x_target[0] - u, x_target[1])
        if r_target > 0.0 and abs(r0 - r_target) <= ARRIVAL_BOX:
            # Clockwise at unit angular speed: the time is the fall in the polar angle.
            fall = (math.atan2(x0[1], x0[0] - u)
                    - math.atan2(x_target[1], x_target[0] - u)) % (2.0 * math.pi)
            best = min(best, fall)
    return best


def _bracket(x0, x_target, step, min_steps, tol) -> Tuple[float, float]:
    horizon = _Horizon(x0, x_target, step, min_steps)
    # Upper bound: double the horizon until feasible, halve it while it stays feasible.
    t_arc = _single_arc_time(x0, x_target)
    if math.isfinite(t_arc):
        lo, hi = 0.0, t_arc
    elif horizon.exact(1.0):
        lo, hi = 0.5, 1.0
        while horizon.exact(lo):
            hi, lo = lo, 0.5 * lo
    else:
        lo, hi = 1.0, 2.0
        while not horizon.exact(hi):
            if hi > MAX_TIME:
                raise ParameterError(f'psi0, phi0 = ({x0[0]:g}, {x0[1]:g}) needs more than '
                                     f'{MAX_TIME:g} (dimensionless) to reach the target')
            lo, hi = hi, 2.0 * hi
    _, t_hi = bisect_feasible(horizon.exact, lo, hi, 0.25 * tol * hi)
    # Lower bound: step down from the upper bound until even the relaxed problem fails.
    gap = tol * t_hi
    while True:
        t_lo = max(0.0, t_hi - gap)
        if t_lo == 0.0 or not horizon.relaxed(t_lo):
            break
        gap *= 2.0
    t_lo, _ = bisect_feasible(horizon.relaxed, t_lo, t_hi, 0.25 * tol * t_hi)
    return t_lo, t_hi


def minimum_time_bounds(psi0: float, phi0: float, target: Target = (1.0, 0.0),
                        tol: float = 1e-4) -> Tuple[float, float]:
    """
    Return (lower, upper) bounds of the minimum time from (psi0, phi0) to ``target``.

    Dimensionless (time in tau0).  ``target`` is ``'start'`` = (1, 0), ``'braking'`` =
    (0, 0) or any equilibrium ``(psi, 0)`` with ``|psi| <= 1``; arriving means being
    within ARRIVAL_BOX of it.  The bracket is narrowed until ``upper - lower <= 2 tol
    upper``; ``tol`` in [1e-5, 1e-2].  Raises ParameterError naming the bad argument,
    or naming psi0, phi0 if the bracket cannot be narrowed.  That happens only very
    close (about 1e-6) to a last arc into the target, where the minimum time grows
    like the square root of the distance to the arc, or for the start target jumps by
    about pi across its outer side (the start target is held with u at its bound).
    """
    x0 = np.array([_check_finite('psi0', psi0), _check_finite('phi0', phi0)])
    x_target = np.array(_check_target(target))
    tol = _check_tol(tol)
    if np.max(np.abs(x0 - x_target)) <= ARRIVAL_BOX:
        return 0.0, 0.0
    # The bracket width is about 0.1 h^2 T: aim at a quarter of the allowed width.
    step = min(0.5, math.sqrt(5.0 * tol))
    min_steps = _MIN_STEPS
    for _ in range(_MAX_REFINEMENTS):
        lo, hi = _bracket(x0, x_target, step, min_steps, tol)
        if hi - lo <= 2.0 * tol * hi:
            return lo, hi
        step, min_steps = 0.5 * step, 2 * min_steps
    raise ParameterError(f'psi0, phi0 = ({psi0:g}, {phi0:g}): the minimum time is not '
                         f'resolved to tol = {tol:g} (bracket [{lo:.6g}, {hi:.6g}]); the '
                         'state is too close to a last arc into the target')


def minimum_time(psi0: float, phi0: float, target: Target = (1.0, 0.0),
                 tol: float = 1e-4) -> float:
    """
    Return the minimum time from (psi0, phi0) to ``target``, dimensionless (x tau0 = s).

    The midpoint of :func:`minimum_time_bounds`: within ``tol`` (relative) of the
    continuous optimum.
    """
    lo, hi = minimum_time_bounds(psi0, phi0, target, tol)
    return 0.5 * (lo + hi)


def _minimum_time_row(args) -> float:
    psi0, phi0, target, tol, strict = args
    try:
        return minimum_time(psi0, phi0, target, tol)
    except ParameterError:
        if strict:
            raise
        return math.nan


def minimum_times(states: Sequence[Sequence[float]], target: Target = (1.0, 0.0),
                  tol: float = 1e-4, workers: int = 1, strict: bool = True) -> np.ndarray:
    """
    Return the minimum times (dimensionless) of many initial states, shape (n,).

    ``states`` is array-like of shape (n, 2), rows (psi0, phi0).  ``workers`` > 1
    spreads the states over that many processes (each state costs 20-50 ms).  With
    ``strict`` false a state whose time cannot be resolved (see
    :func:`minimum_time_bounds`) gives NaN instead of raising.
    """
    arr = np.asarray(states, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f'states must have shape (n, 2) of (psi0, phi0), '
                             f'got shape {arr.shape}')
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f'workers must be an integer >= 1, got {workers!r}')
    _check_target(target)
    _check_tol(tol)
    jobs = [(psi0, phi0, target, tol, strict) for psi0, phi0 in arr]
    if workers == 1 or len(jobs) < 2:
        return np.array([_minimum_time_row(j) for j in jobs])
    with ProcessPoolExecutor(max_workers=workers) as pool:
        chunk = max(1, len(jobs) // (4 * workers))
        return np.array(list(pool.map(_minimum_time_row, jobs, chunksize=chunk)))
