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
Minimum-time rest-to-rest motion on the real drive, by linear programming.

The drive is the project's (:mod:`antisway_ros.core.drive`, with an optional jerk
limit): the ramp generator's output ``r`` (m/s), with rate ``ar = dr/dt`` (m/s^2),
obeys ``|r| <= Vmax``, ``|ar| <= a``, ``|d ar/dt| <= j``; the speed loop follows,
``T_lag dV/dt = r - V`` (``V = r`` when ``T_lag = 0``), and ``dx/dt = V``.  The load
is a linear, undamped pendulum block driven by the trolley's acceleration
(:class:`PendulumBlock`: the pendulum of THEORY section 1, or the hook and load of
section 7).  The planner chooses ``r(t)``; the law commands it.

Problem: from a given state (trolley position and velocity, ramp output and rate,
pendulum state) reach, in the least time ``T*``, rest at ``x0 + D`` -- r = ar = V = 0
and the pendulum at rest -- within the drive's limits and, optionally, a sway
amplitude limit and the rail.

Method
------
*Exact discretisation.*  The input held constant over each plan step is the highest
derivative of ``r`` the drive limits: the jerk if ``j`` is finite, else the
acceleration if ``a`` is finite, else ``r`` itself.  Drive, lag, trolley and
pendulum are then one linear time-invariant chain, and its zero-order-hold map over a
step (the exponential of the augmented matrix) is exact: every state at every knot is
a linear function of the inputs, with no ODE approximation.  The pendulum runs in
the coordinates ``z - b V`` (``z`` its state, ``b`` its input vector), driven by
the velocity, so an ideal drive's velocity steps need no impulses.

*One horizon, one LP* (HiGHS, zero objective), partially condensed: the variables
are the drive's own knots (so its limits are bounds and two-term rows) and the lag,
trolley and pendulum states at checkpoints every CHECKPOINT_STEPS knots, which the
step maps tie together; every state at every knot is then an affine function of a
few dozen variables, and a limit there is a short row.  The sway amplitude
``sqrt(s^2 + (ds/dt / omega)^2)`` (``s`` the load's displacement from below the
trolley, m) is bounded by the inscribed regular POLYGON_SIDES-gon in the plane
(s, ds/dt / omega): a plan's amplitude is <= ``max_sway_m`` at every knot, and no
motion whose amplitude stays <= cos(pi / 16) = 0.981 ``max_sway_m`` is excluded.  A
"feasible" answer is re-simulated from its inputs (clipped to their bounds) through
the exact step maps, and the arrival (ARRIVAL_TOL) and every limit are checked again
in physical units.

*Cruise.*  A long move is planned as a start window and an end window of fixed
steps, joined by a cruise of free length on which the drive is steady (``ar = 0``,
``V = r``, the input held).  On a cruise the pendulum swings freely; a constant speed
only turns its phase, so an action in the middle of a move can be moved by whole
periods into a window: windows of 1.25 slow periods plus the drive's own times lose
nothing measurable (the test compares with a uniform grid, ``cruise=False``).  It
keeps the LP at a few hundred steps for any length of move.

*Bracket.*  Upper: the shortest horizon found feasible; the plan is an admissible
motion, so ``T* <= time_s``.  Lower: :func:`rest_to_rest_lower_bound`, proven for
the continuous problem (an LP that fails on a grid proves nothing about it).  The
bound is tried first, so where it is attained (an ideal drive's move of whole
periods) the plan is exactly optimal.  Otherwise bisection stops when a feasible and
an infeasible horizon are ``time_tol_s`` apart; the grid itself costs about 0.015 s
at the default step (measured against REFERENCE_STEP_S over the benchmark's moves),
up to about a step where the optimum's switches are fewer than its end conditions.

Between the knots: ``r`` and ``ar`` are exact piecewise polynomials, so their bounds
hold throughout, except that with a jerk limit ``r`` may pass ``Vmax`` by at most
``j h^2 / 8`` inside a step where ``ar`` changes sign.  Position and sway are bounded
at the knots: every step, and on a cruise at both ends for a single pendulum, whose
amplitude is constant there, or every eighth of the fastest period for a multi-mode
block.

Measured (default drive a = 3 m/s^2, lag 0.05 s; BLAS on one thread of a shared
2-core machine): D 1-50 m, L 2-20 m, Vmax 0.25-3 m/s plan in 0.04-0.33 s (median
0.07 s), 6-9 LPs of up to ~500 steps; a long move lands 0.42-0.45 s above the
inequality of THEORY section 7 (Vmax / a = 0.33 s, the lag 0.05 s, the grid).  A
binding sway limit costs 16 rows per knot: 0.3-3.7 s; a limit the free plan keeps
costs only that plan.  The default step, 0.05 s, is 1/9 of the shortest natural time
of the project's cables (tau0 = 0.45 s at L = 2 m), the default lag, and five
periods of the law's 100 Hz loop, which resamples ``r(t)``.  REFERENCE_STEP_S
(0.01 s) is for the benchmark's reference times: 0.2-21 s a plan.
"""

from dataclasses import dataclass, field, replace
import math
import time
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
from numpy.polynomial import Polynomial
from scipy import sparse
from scipy.linalg import expm
from scipy.optimize import linprog

from .drive import DRIVE_PARAMETERS
from .errors import ParameterError
from .minimum_time import bisect_feasible
from .model import check_positive, G_STANDARD
from .params import check_value, ParamSpec, spec_by_name

__all__ = [
    'DEFAULT_STEP_S', 'REFERENCE_STEP_S', 'POLYGON_SIDES', 'InitialState', 'PendulumBlock',
    'RestToRestPlan', 'hook_and_load', 'minimum_time_move', 'rest_to_rest_lower_bound',
    'single_pendulum', 'velocity_bound_lower_time',
]

#: Default plan step, s (see the module docstring for the choice).
DEFAULT_STEP_S = 0.05

#: Finer step for the benchmark's reference minimum time, s.
REFERENCE_STEP_S = 0.01

#: Sides of the inscribed polygon that stands for the sway amplitude limit.
POLYGON_SIDES = 16

#: Longest horizon searched, s.
MAX_HORIZON_S = 3600.0

#: Fewest steps of a horizon planned on a uniform grid (short moves).
_MIN_STEPS = 24

#: A verified plan arrives within this of the target, relative to each state's scale
#: (Vmax for the speeds, the travel for the position, the sway a Vmax step causes).
ARRIVAL_TOL = 1e-6

#: A verified plan keeps its limits to within this, relative.
_LIMIT_TOL = 1e-6

#: Longest quasi-static ramp (Vmax / (omega^2 max_sway_m)) a sway limit may ask for,
#: s; a limit that needs more is refused rather than planned over minutes.
MAX_SWAY_RAMP_S = 120.0

#: HiGHS, measured on these LPs: the dual simplex is fastest without the polygon's rows,
#: the interior point with them; each now and then stops on numerical trouble (status
#: 4) or stalls (status 1: measured 150 000-270 000 dual simplex iterations in 20 s on a
#: hook-and-load re-plan, where the LPs decided in that run took at most 6 800, median
#: 570), and then the other decides.  The limit counts iterations, not seconds, so a
#: plan is the same on any machine.  An LP neither
#: decides counts as infeasible, which never makes a bound false.
_HIGHS_OPTIONS = {'primal_feasibility_tolerance': 1e-9, 'maxiter': 30000}

#: Knots between the LP's checkpoints of the lag, trolley and pendulum states.
CHECKPOINT_STEPS = 16

#: LP entries below this (a lag's decay over a cruise) are dropped.
_NEGLIGIBLE = 1e-13

_DRIVE = spec_by_name(DRIVE_PARAMETERS)

_PARAMETERS = spec_by_name((
    ParamSpec('distance_m', 0.0, 'Signed travel to the target', 'm', -1.0e4, 1.0e4),
    ParamSpec('v_max_mps', 1.0, 'Velocity bound of the ramp output', 'm/s', 0.0, 100.0,
              low_open=True),
    _DRIVE['accel_limit_mps2'],
    ParamSpec('jerk_limit_mps3', math.inf, 'Ramp-generator jerk limit (.inf = none)',
              'm/s^3', 0.0, 1.0e7, low_open=True, allow_inf=True),
    _DRIVE['lag_s'],
    ParamSpec('max_sway_m', math.inf, 'Sway amplitude limit (.inf = none)', 'm', 0.0, 1.0e3,
              low_open=True, allow_inf=True),
    ParamSpec('rail_min_m', 0.0, 'Lowest trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('rail_max_m', 0.0, 'Highest trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('step_s', DEFAULT_STEP_S, 'Plan step', 's', 0.002, 0.5),
    ParamSpec('time_tol_s', 0.01, 'Bisection width', 's', 1e-4, 1.0),
    ParamSpec('horizon_hint_s', 1.0, 'First horizon tried', 's', 0.0, MAX_HORIZON_S,
              low_open=True),
    ParamSpec('trolley_position_m', 0.0, 'Initial trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('trolley_velocity_mps', 0.0, 'Initial trolley velocity', 'm/s', -100.0, 100.0),
    ParamSpec('ramp_output_mps', 0.0, 'Initial ramp output', 'm/s', -100.0, 100.0),
    ParamSpec('ramp_rate_mps2', 0.0, 'Initial ramp rate', 'm/s^2', -1.0e6, 1.0e6),
))


# --------------------------------------------------------------------------------------
# The pendulum block and the initial state


@dataclass(frozen=True, eq=False)
class PendulumBlock:
    """
    Linear, undamped sway dynamics driven by the trolley's acceleration.

    ``dz/dt = a_matrix z + b_vector x''`` (``x''`` in m/s^2); the load's horizontal
    displacement from below the trolley is ``s = sway_row . z`` (m), its rate
    ``ds/dt = sway_rate_row . z`` (m/s), and the sway amplitude is
    ``sqrt(s^2 + (ds/dt / amplitude_frequency_radps)^2)`` (m): exact for a single
    pendulum, a measure that bounds ``|s|`` for a multi-mode block.  Build one with
    :func:`single_pendulum` or :func:`hook_and_load`.
    """

    a_matrix: np.ndarray
    b_vector: np.ndarray
    sway_row: np.ndarray
    sway_rate_row: np.ndarray
    amplitude_frequency_radps: float
    state_names: Tuple[str, ...]

    def __post_init__(self):
        a = np.array(self.a_matrix, dtype=float)
        n = a.shape[0] if a.ndim == 2 else 0
        if n == 0 or a.shape != (n, n):
            raise ParameterError(f'pendulum.a_matrix must be square, got shape {a.shape}')
        for name in ('b_vector', 'sway_row', 'sway_rate_row'):
            v = np.array(getattr(self, name), dtype=float)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ParameterError(f'pendulum.{name} must be {n} finite numbers, '
                                     f'got {getattr(self, name)!r}')
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        if not np.all(np.isfinite(a)):
            raise ParameterError('pendulum.a_matrix must be finite')
        eig = np.linalg.eigvals(a)
        size = float(np.max(np.abs(eig)))
        if n % 2 or size == 0.0 or np.any(np.abs(eig.real) > 1e-9 * size) \
                or np.any(np.abs(eig.imag) < 1e-9 * size):
            raise ParameterError('pendulum.a_matrix must describe undamped oscillations '
                                 f'(eigenvalues +-i omega, omega > 0), got {eig!r}')
        a.setflags(write=False)
        object.__setattr__(self, 'a_matrix', a)
        object.__setattr__(self, 'amplitude_frequency_radps', check_positive(
            'pendulum.amplitude_frequency_radps', self.amplitude_frequency_radps))
        if len(self.state_names) != n:
            raise ParameterError(f'pendulum.state_names must name {n} states')

    @property
    def size(self) -> int:
        """Return the number of states."""
        return self.a_matrix.shape[0]

    @property
    def mode_frequencies_radps(self) -> np.ndarray:
        """Return the mode frequencies, rad/s, ascending."""
        eig = np.linalg.eigvals(self.a_matrix)
        return np.sort(eig.imag[eig.imag > 0.0])

    def modes(self) -> List[Tuple[float, np.ndarray]]:
        """
        Return [(omega, l), ...]: each mode's frequency and left eigenvector.

        ``l a_matrix = i omega l``, so ``d(l . z)/dt = i omega (l . z) + (l . b) x''``.
        """
        eig, vecs = np.linalg.eig(self.a_matrix.T)
        return sorted(((float(lam.imag), vecs[:, k]) for k, lam in enumerate(eig)
                       if lam.imag > 0.0), key=lambda m: m[0])


def single_pendulum(cable_length_m: float, g_mps2: float = G_STANDARD) -> PendulumBlock:
    """
    Return the linear pendulum of THEORY section 1, state (theta rad, dtheta/dt rad/s).

    ``L theta'' + g theta = -x''``; sway ``s = L theta`` (m), amplitude frequency
    ``omega0 = sqrt(g / L)``.
    """
    length = check_positive('cable_length_m', cable_length_m)
    g = check_positive('g_mps2', g_mps2)
    return PendulumBlock(a_matrix=np.array([[0.0, 1.0], [-g / length, 0.0]]),
                         b_vector=np.array([0.0, -1.0 / length]),
                         sway_row=np.array([length, 0.0]),
                         sway_rate_row=np.array([0.0, length]),
                         amplitude_frequency_radps=math.sqrt(g / length),
                         state_names=('theta_rad', 'theta_rate_radps'))


def hook_and_load(cable_length_m: float, rigging_length_m: float, mass_ratio: float,
                  g_mps2: float = G_STANDARD) -> PendulumBlock:
    """
    Return the linear hook + load double pendulum of THEORY section 7.

    State (theta1, theta2 rad, dtheta1/dt, dtheta2/dt rad/s): cable angle (length
    ``L1``, hook mass m1), rigging angle (length ``L2``, load mass m2 = ``mass_ratio``
    m1), both positive toward +x::

        (1 + mu) L1 theta1'' + mu L2 theta2'' + (1 + mu) g theta1 = -(1 + mu) x''
                 L1 theta1'' +    L2 theta2'' +            g theta2 = -x''

    The sway is the load's displacement ``L1 theta1 + L2 theta2`` (m); its amplitude
    is measured at the slower mode's frequency.
    """
    l1 = check_positive('cable_length_m', cable_length_m)
    l2 = check_positive('rigging_length_m', rigging_length_m)
    mu = check_positive('mass_ratio', mass_ratio)
    g = check_positive('g_mps2', g_mps2)
    mass = np.array([[(1.0 + mu) * l1, mu * l2], [l1, l2]])
    stiffness = np.diag([(1.0 + mu) * g, g])
    force = -np.array([1.0 + mu, 1.0])
    a = np.zeros((4, 4))
    a[:2, 2:] = np.eye(2)
    a[2:, :2] = -np.linalg.solve(mass, stiffness)
    b = np.concatenate([np.zeros(2), np.linalg.solve(mass, force)])
    eig = np.linalg.eigvals(a)
    return PendulumBlock(a_matrix=a, b_vector=b, sway_row=np.array([l1, l2, 0.0, 0.0]),
                         sway_rate_row=np.array([0.0, 0.0, l1, l2]),
                         amplitude_frequency_radps=float(np.min(eig.imag[eig.imag > 0])),
                         state_names=('theta1_rad', 'theta2_rad', 'theta1_rate_radps',
                                      'theta2_rate_radps'))


@dataclass(frozen=True)
class InitialState:
    """
    The state a plan starts from (default: at rest, no sway).

    Attributes
    ----------
    trolley_position_m : float
        Trolley position x0, m; the target is ``x0 + distance_m``.
    trolley_velocity_mps : float
        Trolley velocity V0, m/s (the speed loop's output); within ``v_max_mps``
        only without a lag (where it is the ramp's output).
    ramp_output_mps : float
        Ramp-generator output r0, m/s.  A state only with a lag and an acceleration
        limit: without a lag ``r = V`` (V0 is used), without a ramp ``r`` jumps.
    ramp_rate_mps2 : float
        Ramp-generator rate ar0, m/s^2.  A state only with a jerk limit (otherwise the
        acceleration jumps and this is ignored).
    pendulum_state : sequence of float
        The pendulum block's state in its own coordinates (a single pendulum: theta rad,
        dtheta/dt rad/s); empty = at rest.

    """

    trolley_position_m: float = 0.0
    trolley_velocity_mps: float = 0.0
    ramp_output_mps: float = 0.0
    ramp_rate_mps2: float = 0.0
    pendulum_state: Sequence[float] = ()


# --------------------------------------------------------------------------------------
# Validation: one problem record for the planner and the lower bound


@dataclass(frozen=True, eq=False)
class _Problem:
    """A validated problem; speeds m/s, times s, the initial state as the chain uses it."""

    distance: float
    v_max: float
    accel: float
    jerk: float
    lag: float
    block: PendulumBlock
    x0: float
    v0: float
    r0: float
    ar0: float
    z0: np.ndarray
    max_sway: float
    rail: Tuple[float, float]
    zf: Optional[np.ndarray] = None  # pendulum state at the end (None: at rest)

    def amplitude(self, z: np.ndarray) -> float:
        """Return the sway amplitude of pendulum state ``z``, m."""
        s = float(self.block.sway_row @ z)
        rate = float(self.block.sway_rate_row @ z)
        return math.hypot(s, rate / self.block.amplitude_frequency_radps)


def _check(name: str, value, where: str = ''):
    return check_value(_PARAMETERS[name], value, where=where)


def _check_problem(distance_m, v_max_mps, pendulum, accel_limit_mps2, jerk_limit_mps3, lag_s,
                   initial, max_sway_m=math.inf, rail_min_m=None, rail_max_m=None,
                   final_pendulum_state=()) -> _Problem:
    distance = _check('distance_m', distance_m)
    v_max = _check('v_max_mps', v_max_mps)
    accel = _check('accel_limit_mps2', accel_limit_mps2)
    jerk = _check('jerk_limit_mps3', jerk_limit_mps3)
    lag = _check('lag_s', lag_s)
    max_sway = _check('max_sway_m', max_sway_m)
    if not isinstance(pendulum, PendulumBlock):
        raise ParameterError(f'pendulum must be a PendulumBlock (single_pendulum(L) or '
                             f'hook_and_load(...)), got {pendulum!r}')
    initial = InitialState() if initial is None else initial
    if not isinstance(initial, InitialState):
        raise ParameterError(f'initial must be an InitialState, got {initial!r}')
    x0 = _check('trolley_position_m', initial.trolley_position_m, 'initial.')
    v0 = _check('trolley_velocity_mps', initial.trolley_velocity_mps, 'initial.')
    r0 = _check('ramp_output_mps', initial.ramp_output_mps, 'initial.')
    ar0 = _check('ramp_rate_mps2', initial.ramp_rate_mps2, 'initial.')
    # States the drive does not have are not constraints either (see InitialState):
    # without a lag the ramp output is the velocity, and only a ramp's is bounded.
    ramp_name = 'ramp_output_mps'
    if lag == 0.0 or math.isinf(accel):
        r0, ramp_name = v0, 'trolley_velocity_mps'
    if math.isinf(jerk):
        ar0 = 0.0
    if math.isfinite(accel) and abs(r0) > v_max:
        raise ParameterError(f'initial.{ramp_name} = {r0:g} is outside [-v_max_mps, v_max_mps] '
                             f'= [{-v_max:g}, {v_max:g}] m/s (the ramp output)')
    if abs(ar0) > accel:
        raise ParameterError(f'initial.ramp_rate_mps2 = {ar0:g} is outside [-accel_limit_mps2, '
                             f'accel_limit_mps2] = [{-accel:g}, {accel:g}] m/s^2')
    if math.isfinite(jerk) and abs(r0 + ar0 * abs(ar0) / (2.0 * jerk)) > v_max:
        # The jerk limit stops the rate only after it has carried r by ar0^2 / (2 j).
        raise ParameterError(f'initial.ramp_rate_mps2 = {ar0:g} carries the ramp output from '
                             f'{r0:g} to {r0 + ar0 * abs(ar0) / (2.0 * jerk):g} m/s before '
                             f'jerk_limit_mps3 = {jerk:g} stops it, beyond v_max_mps = {v_max:g}')
    z0 = np.zeros(pendulum.size) if len(initial.pendulum_state) == 0 else \
        np.array(initial.pendulum_state, dtype=float)
    if z0.shape != (pendulum.size,) or not np.all(np.isfinite(z0)):
        raise ParameterError(f'initial.pendulum_state must be {pendulum.size} finite numbers '
                             f'({", ".join(pendulum.state_names)}), got '
                             f'{initial.pendulum_state!r}')
    lo = -math.inf if rail_min_m is None else _check('rail_min_m', rail_min_m)
    hi = math.inf if rail_max_m is None else _check('rail_max_m', rail_max_m)
    if lo >= hi:
        raise ParameterError(f'rail_min_m = {lo:g} must be below rail_max_m = {hi:g}')
    if not lo <= x0 <= hi:
        raise ParameterError(f'initial.trolley_position_m = {x0:g} is outside the rail '
                             f'[rail_min_m, rail_max_m] = [{lo:g}, {hi:g}] m')
    if not lo <= x0 + distance <= hi:
        raise ParameterError(f'distance_m = {distance:g} takes the trolley to '
                             f'{x0 + distance:g} m, outside the rail [rail_min_m, rail_max_m] '
                             f'= [{lo:g}, {hi:g}] m; allowed [{lo - x0:g}, {hi - x0:g}] m')
    zf = None
    if len(final_pendulum_state):
        zf = np.array(final_pendulum_state, dtype=float)
        if zf.shape != (pendulum.size,) or not np.all(np.isfinite(zf)):
            raise ParameterError(f'final_pendulum_state must be {pendulum.size} finite numbers '
                                 f'({", ".join(pendulum.state_names)}), got '
                                 f'{final_pendulum_state!r}')
    problem = _Problem(distance, v_max, accel, jerk, lag, pendulum, x0, v0, r0, ar0, z0,
                       max_sway, (lo, hi), zf)
    if math.isfinite(max_sway):
        # The polygon is inscribed: the initial amplitude must fit inside it.
        needed = problem.amplitude(z0) / math.cos(math.pi / POLYGON_SIDES)
        if needed > max_sway:
            raise ParameterError(f'max_sway_m = {max_sway:g} m is below the initial sway '
                                 f'amplitude / cos(pi/{POLYGON_SIDES}) = {needed:.6g} m')
        omega = pendulum.amplitude_frequency_radps
        smallest = v_max / (omega * omega * MAX_SWAY_RAMP_S)
        if max_sway < smallest:
            raise ParameterError(f'max_sway_m = {max_sway:g} m is too small: reaching '
                                 f'v_max_mps = {v_max:g} with the load within it takes '
                                 f'longer than {MAX_SWAY_RAMP_S:g} s; allowed >= '
                                 f'v_max / (omega^2 {MAX_SWAY_RAMP_S:g} s) = {smallest:.3g} m')
    return problem


# --------------------------------------------------------------------------------------
# Lower bound (analytic, for the continuous problem)


def _fastest_rise(r0: float, ar0: float, accel: float,
                  jerk: float) -> Optional[List[Tuple[float, float, Polynomial]]]:
    """
    Return the fastest rise of r from (r0, ar0) as [(t_from, t_to, poly in t)], or None.

    Every admissible ramp output lies below it: its rate is at most
    ``min(ar0 + j t, a)``.  None: no limit (the ramp output can jump).
    """
    if math.isinf(jerk):
        if math.isinf(accel):
            return None
        return [(0.0, math.inf, Polynomial([r0, accel]))]
    rise = Polynomial([r0, ar0, 0.5 * jerk])
    if math.isinf(accel):
        return [(0.0, math.inf, rise)]
    t_knee = (accel - ar0) / jerk
    return [(0.0, t_knee, rise),
            (t_knee, math.inf, Polynomial([rise(t_knee) - accel * t_knee, accel]))]


def _reach_time(rise, v_max: float) -> float:
    """Return the time after which the rise stays at or above ``v_max`` (0: None)."""
    if rise is None:
        return 0.0
    crossings = [0.0]
    for lo, hi, p in rise:
        crossings.extend(t.real for t in (p - v_max).trim().roots()
                         if abs(t.imag) < 1e-12 and lo <= t.real <= hi)
    return max(crossings)


def _exp_integral(p: Polynomial, lam: complex, a: float, b: float) -> complex:
    """Return the integral of p(t) exp(lam t) over [a, b] (closed form, exact)."""
    def antiderivative(t):
        total, d, sign = 0.0, p, 1.0
        for k in range(p.degree() + 1):
            total += sign * d(t) / lam ** (k + 1)
            d, sign = d.deriv(), -sign
        return np.exp(lam * t) * total
    return antiderivative(b) - antiderivative(a)


def _deficit_integrals(horizon: float, v_max: float, start, end,
                       lams: Sequence[complex]) -> Tuple[float, np.ndarray]:
    """
    Return the integrals of q and of q exp(lam t) over [0, horizon], for each lam.

    ``q(t) = v_max - min(v_max, start(t), end(horizon - t)) >= 0``: the least speed
    any admissible ramp output gives up at t, the envelopes being :func:`_fastest_rise`
    pieces (None = no envelope).  Exact: q is a polynomial between breakpoints.
    """
    functions = [[(0.0, horizon, Polynomial([v_max]))]]
    if start is not None:
        functions.append([(a, min(b, horizon), p) for a, b, p in start if a < horizon])
    if end is not None:
        flip = Polynomial([horizon, -1.0])
        functions.append([(max(0.0, horizon - b), horizon - a, p(flip))
                          for a, b, p in end if a < horizon])
    cuts = sorted({0.0, horizon, *(t for f in functions for piece in f for t in piece[:2]
                                   if 0.0 < t < horizon)})
    total, total_exp = 0.0, np.zeros(len(lams), dtype=complex)
    for a, b in zip(cuts[:-1], cuts[1:]):
        polys = [next(p for lo, hi, p in f if lo <= 0.5 * (a + b) <= hi) for f in functions]
        # Where two envelopes cross the minimum changes hands: a breakpoint too.
        inner = {a, b}
        for i in range(len(polys)):
            for k in range(i + 1, len(polys)):
                diff = polys[i] - polys[k]
                diff = diff.trim()
                if diff.degree() > 0:
                    inner.update(t.real for t in diff.roots()
                                 if abs(t.imag) < 1e-12 and a < t.real < b)
        inner = sorted(inner)
        for lo, hi in zip(inner[:-1], inner[1:]):
            mid = 0.5 * (lo + hi)
            p = min(polys, key=lambda q: q(mid))
            if p is polys[0]:
                continue  # running at v_max gives nothing up
            deficit = Polynomial([v_max]) - p
            integral = deficit.integ()
            total += integral(hi) - integral(lo)
            total_exp += np.array([_exp_integral(deficit, lam, lo, hi) for lam in lams])
    return total, total_exp


def _necessary_margin(problem: _Problem, sign: float) -> Callable[[float], float]:
    """
    Return the margin m(T), m: no motion fits a horizon T where it is negative.

    For ``sign`` = +1; -1 applies the same to the mirrored move.  Any admissible ramp
    output lies below ``env(t) = min(Vmax, rise from (r0, ar0), rise backwards from
    rest at T)``.  Rest at T fixes two of its moments: the travel ``int r = D -
    T_lag V0`` (the lag returns T_lag V0; ``V(T) = 0``), and for each pendulum mode
    ``int r exp(-i omega t) = (1 + i omega T_lag) Z - T_lag V0``, with ``Z`` the
    velocity moment the mode needs (from ``l . z`` and V0; 0 from rest).  With
    ``q = env - r >= 0``, ``|int q exp(-i omega t)| <= int q``, so::

        m(T) = int env - int r - max over modes |int env exp(-i omega t) - int r e..|

    must be >= 0.  The velocity bound alone (no ramp, from rest) gives THEORY
    section 7's ``Vmax T - D >= 2 Vmax |sin(omega0 T / 2)| / omega0``.
    """
    p = problem
    v0, r0, ar0 = sign * p.v0, sign * p.r0, sign * p.ar0
    z0 = sign * p.z0
    travel = sign * p.distance - p.lag * v0
    start = _fastest_rise(r0, ar0, p.accel, p.jerk)
    end = _fastest_rise(0.0, 0.0, p.accel, p.jerk)
    lams, moments = [], []
    for omega, ell in p.block.modes():
        gain = ell @ p.block.b_vector
        if abs(gain) < 1e-12 * np.linalg.norm(ell) * np.linalg.norm(p.block.b_vector):
            continue  # a mode the trolley cannot excite sets no condition
        z_velocity = (v0 - (ell @ z0) / gain) / (1j * omega)
        lams.append(-1j * omega)
        moments.append((1.0 + 1j * omega * p.lag) * z_velocity - p.lag * v0)
    moments = np.array(moments)
    lam = np.array(lams)
    # Once the two ramps no longer meet, the start's deficit is fixed and the end's
    # moves with T: int over [T - t_e, T] of q_e(T - t) e^{lam t} = e^{lam T} int q_e e^{-lam s}.
    t_start, t_end = _reach_time(start, p.v_max), _reach_time(end, p.v_max)
    start_deficit, start_exp = _deficit_integrals(t_start, p.v_max, start, None, lam)
    end_deficit, end_exp = _deficit_integrals(t_end, p.v_max, end, None, -lam)

    def margin(horizon: float) -> float:
        if horizon >= t_start + t_end:
            deficit = start_deficit + end_deficit
            deficit_exp = start_exp + np.exp(lam * horizon) * end_exp
        else:
            deficit, deficit_exp = _deficit_integrals(horizon, p.v_max, start, end, lam)
        env = p.v_max * horizon - deficit
        worst = 0.0
        if lams:
            env_exp = p.v_max * (np.exp(lam * horizon) - 1.0) / lam - deficit_exp
            worst = float(np.max(np.abs(env_exp - moments)))
        return env - travel - worst
    return margin


#: Most margin evaluations of the lower bound's scan (about 1 ms each; the default
#: drive's moves of D 1-50 m, L 2-20 m, Vmax 0.5-2 m/s take at most 214).
_SCAN_EVALUATIONS = 500


def _first_admissible(margin: Callable[[float], float], start: float, lipschitz: float) -> float:
    """
    Return T such that ``margin < 0`` on all of [start, T) (start: known to be below T*).

    Steps of ``-margin / lipschitz`` cannot skip a zero of a function with that
    Lipschitz constant, so every horizon passed over is proven infeasible; the scan
    stops at the first T where the margin is >= 0 (or its steps become negligible), or
    after :data:`_SCAN_EVALUATIONS`: T is a proven bound all the same, only a looser
    one (a drive of 0.1 m/s^2 crept on for 10^5 steps, two minutes of planning).
    """
    horizon = start
    for _ in range(_SCAN_EVALUATIONS):
        m = margin(horizon)
        if m >= 0.0 or horizon > MAX_HORIZON_S:
            break
        step = -m / lipschitz
        if step <= 1e-12 * max(1.0, horizon):
            break
        horizon += step
    return horizon


def _lower_bound(problem: _Problem) -> float:
    """Return a lower bound (s) of the minimum time of ``problem`` (see the margin)."""
    margins = [_necessary_margin(problem, sign) for sign in (1.0, -1.0)]
    # dm/dT: the speed term and each moment change by at most Vmax + |env(T, T)| as T
    # grows, and |env(T, T)| <= Vmax or the start envelope's dip below -|r0|.
    dip = problem.ar0 ** 2 / (2.0 * problem.jerk)
    lipschitz = 1.01 * 2.0 * (2.0 * problem.v_max + dip)
    # No horizon shorter than the travel the ramp output must deliver at Vmax.
    start = abs(problem.distance - problem.lag * problem.v0) / problem.v_max
    return _first_admissible(lambda t: min(m(t) for m in margins), start, lipschitz)


def rest_to_rest_lower_bound(distance_m: float, v_max_mps: float, pendulum: PendulumBlock, *,
                             accel_limit_mps2: float = _DRIVE['accel_limit_mps2'].default,
                             jerk_limit_mps3: float = math.inf,
                             lag_s: float = _DRIVE['lag_s'].default,
                             initial: Optional[InitialState] = None) -> float:
    """
    Return a lower bound (s) of the minimum time of the move, proven analytically.

    Valid for the continuous problem (any ramp output within the drive's limits), with
    or without sway and rail limits, which only lengthen a move.  Method: see
    :func:`_necessary_margin` -- two moments of the ramp output are fixed by rest at
    the target, and the drive's velocity and ramp limits bound how much of them a
    horizon can deliver.  The lag enters through those moments only, so the bound
    does not grow by the lag; a ramp adds ``Vmax / a`` (the travel its two ramps give
    up), a jerk limit the S-curve's share.  Arguments as :func:`minimum_time_move`.
    """
    problem = _check_problem(distance_m, v_max_mps, pendulum, accel_limit_mps2,
                             jerk_limit_mps3, lag_s, initial)
    return _lower_bound(problem)


def velocity_bound_lower_time(distance_m: float, v_max_mps: float, cable_length_m: float,
                              g_mps2: float = G_STANDARD) -> float:
    """
    Return the least T (s) with ``T - |D| / Vmax >= 2 |sin(omega0 T / 2)| / omega0``.

    THEORY section 7: a lower bound of the rest-to-rest time of any motion with
    ``|V| <= Vmax`` that leaves the linear pendulum (``omega0 = sqrt(g / L)``) at rest,
    even on an ideal drive.  Not a motion's time: the ideal drive's minimum lies above
    it (between whole periods) and a real drive's about ``Vmax / a`` + lag above that.
    """
    return rest_to_rest_lower_bound(distance_m, v_max_mps,
                                    single_pendulum(cable_length_m, g_mps2),
                                    accel_limit_mps2=math.inf, lag_s=0.0)


# --------------------------------------------------------------------------------------
# The linear chain and its exact step maps


class _Chain:
    """
    Ramp generator, lag, trolley and pendulum as one LTI system ``X' = A X + B u``.

    States, in order: r (if the ramp has a state), ar (jerk limit), V (lag), x, and the
    pendulum in the coordinates ``zeta = z - b V``.  Every reported quantity is an
    output ``c . X + d u`` (u: the step's input); ``d`` is not zero only without a
    ramp, where r, and V without a lag, jump with the input.
    """

    def __init__(self, problem: _Problem):
        p = problem
        block = p.block
        self.order = 2 if math.isfinite(p.jerk) else 1 if math.isfinite(p.accel) else 0
        names = ['r', 'ar'][:self.order] + (['V'] if p.lag > 0.0 else []) + ['x']
        self.index = {name: i for i, name in enumerate(names)}
        n_drive = len(names)
        self.n = n = n_drive + block.size
        zeta = slice(n_drive, n)
        a, b = np.zeros((n, n)), np.zeros(n)

        def unit(name):
            e = np.zeros(n)
            e[self.index[name]] = 1.0
            return e

        self.ramp = (unit('r'), 0.0) if self.order else (np.zeros(n), 1.0)
        if self.order == 2:
            self.rate = (unit('ar'), 0.0)
        else:
            self.rate = (np.zeros(n), 1.0 if self.order == 1 else 0.0)
        if self.order == 2:
            a[self.index['r'], self.index['ar']] = 1.0
            b[self.index['ar']] = 1.0
        elif self.order == 1:
            b[self.index['r']] = 1.0
        if p.lag > 0.0:
            iv = self.index['V']
            a[iv] += self.ramp[0] / p.lag
            b[iv] += self.ramp[1] / p.lag
            a[iv, iv] -= 1.0 / p.lag
            self.velocity = (unit('V'), 0.0)
        else:
            self.velocity = self.ramp
        vc, vd = self.velocity
        ix = self.index['x']
        a[ix] += vc
        b[ix] += vd
        ab = block.a_matrix @ block.b_vector
        a[zeta, zeta] = block.a_matrix
        a[zeta] += np.outer(ab, vc)
        b[zeta] += ab * vd
        self.a, self.b = a, b
        # Physical pendulum state z = zeta + b V, and the sway outputs.
        cz = np.zeros((block.size, n))
        cz[:, zeta] = np.eye(block.size)
        cz += np.outer(block.b_vector, vc)
        dz = block.b_vector * vd
        self.pendulum = (cz, dz)
        self.sway = (block.sway_row @ cz, float(block.sway_row @ dz))
        self.sway_rate = (block.sway_rate_row @ cz, float(block.sway_rate_row @ dz))
        self.omega = block.amplitude_frequency_radps
        self.zeta = zeta
        self.problem = p
        self.scale = self._scales()
        self.input_bound = {2: p.jerk, 1: p.accel, 0: p.v_max}[self.order]
        self._maps = {}

    def _scales(self) -> np.ndarray:
        """Typical size of each state, so the LP's rows and columns are O(1)."""
        p = self.problem
        scale = np.ones(self.n)
        for name in ('r', 'V'):
            if name in self.index:
                scale[self.index[name]] = p.v_max
        if 'ar' in self.index:
            scale[self.index['ar']] = p.accel if math.isfinite(p.accel) else \
                math.sqrt(p.jerk * p.v_max)
        scale[self.index['x']] = max(abs(p.x0), abs(p.x0 + p.distance),
                                     p.v_max / self.omega)
        # zeta after a velocity step of Vmax: -(I - exp(A t)) b Vmax, over a slow period.
        eig, vecs = np.linalg.eig(p.block.a_matrix)
        coef = np.linalg.solve(vecs, p.block.b_vector)
        period = 2.0 * math.pi / float(np.min(eig.imag[eig.imag > 0]))
        t = np.linspace(0.0, period, 65)
        response = (vecs @ (coef[:, None] * np.exp(np.outer(eig, t)))).real
        peak = np.max(np.abs(response - p.block.b_vector[:, None]), axis=1) * p.v_max
        scale[self.zeta] = np.where(peak > 0.0, peak, 1.0)
        return scale

    def step_map(self, duration: float) -> Tuple[np.ndarray, np.ndarray]:
        """Return (Phi, Gamma): X(t + duration) = Phi X(t) + Gamma u, exact."""
        key = float(duration)
        if key not in self._maps:
            n = self.n
            m = np.zeros((n + 1, n + 1))
            m[:n, :n], m[:n, n] = self.a, self.b
            e = expm(m * duration)
            if len(self._maps) > 64:
                self._maps.clear()
            self._maps[key] = (e[:n, :n], e[:n, n])
        return self._maps[key]

    def step_maps(self, durations: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return stacked (Phi, Gamma) for many durations at once (one expm call)."""
        n = self.n
        m = np.zeros((n + 1, n + 1))
        m[:n, :n], m[:n, n] = self.a, self.b
        e = expm(m[None, :, :] * np.asarray(durations, dtype=float)[:, None, None])
        return e[:, :n, :n], e[:, :n, n]

    def initial_state(self) -> np.ndarray:
        """Return X0 (the velocity V0 before any jump of an ideal drive)."""
        p = self.problem
        x = np.zeros(self.n)
        for name, value in (('r', p.r0), ('ar', p.ar0), ('V', p.v0), ('x', p.x0)):
            if name in self.index:
                x[self.index[name]] = value
        x[self.zeta] = p.z0 - p.block.b_vector * p.v0
        return x

    def target_state(self) -> np.ndarray:
        """Return the rest state at the target."""
        x = np.zeros(self.n)
        x[self.index['x']] = self.problem.x0 + self.problem.distance
        if self.problem.zf is not None:
            x[self.zeta] = self.problem.zf  # at rest V = 0, so zeta = z
        return x


# --------------------------------------------------------------------------------------
# The grid of one horizon and its LP


@dataclass(frozen=True, eq=False)
class _Grid:
    """Steps of one horizon: durations, input variable per step (-1: held at 0)."""

    durations: np.ndarray
    input_index: np.ndarray
    n_inputs: int
    cruise: Tuple[int, int]  # the cruise's first and last knot (0, 0 = none)


def _windows(problem: _Problem, chain: _Chain, step: float) -> Tuple[int, int]:
    """
    Return the steps of the start and end windows of a move with a cruise.

    Each holds 1.25 slow periods (room to place the sway-cancelling action at any
    phase) plus the drive's own times: its ramps, five lags, and under a sway limit the
    quasi-static ramp ``Vmax / (omega^2 max_sway)``; the start also the time to take
    out an initial amplitude at the rate a speed swing of Vmax allows per half period.
    """
    p = problem
    period = 2.0 * math.pi / float(p.block.mode_frequencies_radps[0])
    ramp = 0.0
    if math.isfinite(p.accel):
        ramp += p.v_max / p.accel + (p.accel / p.jerk if math.isfinite(p.jerk) else 0.0)
    elif math.isfinite(p.jerk):
        ramp += 2.0 * math.sqrt(p.v_max / p.jerk)
    end = 1.25 * period + ramp + 5.0 * p.lag
    if math.isfinite(p.max_sway):
        end += p.v_max / (chain.omega ** 2 * p.max_sway)
    start = end + 0.5 * period * p.amplitude(p.z0) * chain.omega / p.v_max
    return math.ceil(start / step), math.ceil(end / step)


def _grid(horizon: float, step: float, windows: Optional[Tuple[int, int]], order: int,
          cruise_knots: Callable[[float], int]) -> _Grid:
    n_start, n_end = windows if windows else (0, 0)
    cruise = horizon - (n_start + n_end) * step
    if windows is None or cruise < step:
        n = max(_MIN_STEPS, math.ceil(horizon / step - 1e-9))
        return _Grid(np.full(n, horizon / n), np.arange(n), n, (0, 0))
    m = cruise_knots(cruise)
    durations = np.concatenate([np.full(n_start, step), np.full(m, cruise / m),
                                np.full(n_end, step)])
    free = np.ones(len(durations), dtype=bool)
    free[n_start:n_start + m] = False
    index = np.full(len(durations), -1)
    index[free] = np.arange(int(free.sum()))
    n_inputs = int(free.sum())
    if order == 0:
        # Without a ramp the cruise's speed is the input itself, one for all its steps.
        index[~free] = n_inputs
        n_inputs += 1
    return _Grid(durations, index, n_inputs, (n_start, n_start + m))


def _simulate(chain: _Chain, grid: _Grid, inputs: np.ndarray) -> np.ndarray:
    """Return the knot states (K + 1, n) from the initial state under step ``inputs``."""
    states = np.empty((len(grid.durations) + 1, chain.n))
    states[0] = chain.initial_state()
    for k, h in enumerate(grid.durations):
        phi, gamma = chain.step_map(h)
        states[k + 1] = phi @ states[k] + gamma * inputs[k]
    return states


def _outputs(chain: _Chain, states: np.ndarray, inputs: np.ndarray, output) -> np.ndarray:
    """Return an output ``c . X_k + d u_k`` at knots 0..K (u_K = 0: at rest after T)."""
    c, d = output
    u = np.append(inputs, 0.0)
    return states @ c + d * u


def _amplitudes(chain: _Chain, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """Return the sway amplitude (m) at knot states under the given step inputs."""
    s = states @ chain.sway[0] + chain.sway[1] * inputs
    rate = states @ chain.sway_rate[0] + chain.sway_rate[1] * inputs
    return np.hypot(s, rate / chain.omega)


class _Horizon:
    """LP feasibility of the move at a horizon, on the planner's grid (one LP each)."""

    def __init__(self, chain: _Chain, step: float, cruise: bool):
        self.chain = chain
        self.step = step
        p = chain.problem
        self.windows = _windows(p, chain, step) if cruise else None
        freqs = p.block.mode_frequencies_radps
        if math.isfinite(p.max_sway) and len(freqs) > 1:
            # Several modes beat on a cruise: the amplitude must be checked along it.
            check = 2.0 * math.pi / float(freqs[-1]) / 8.0
            self.cruise_knots = lambda t: max(1, math.ceil(t / check))
        else:
            self.cruise_knots = lambda t: 1
        self.lp_count = 0

    def grid(self, horizon: float) -> _Grid:
        return _grid(horizon, self.step, self.windows, self.chain.order, self.cruise_knots)

    def solve(self, horizon: float) -> Optional[Tuple[_Grid, np.ndarray, np.ndarray]]:
        """Return (grid, inputs, knot states) of a verified plan at ``horizon``, or None."""
        chain, p = self.chain, self.chain.problem
        grid = self.grid(horizon)
        lp = _DriveLP(chain, grid)
        k_end = len(grid.durations)
        first, last = grid.cruise
        if last > first and 'V' in chain.index:
            # The drive is steady on the cruise: V = r at its start.
            c = np.eye(chain.n)[chain.index['V']] - chain.ramp[0]
            lp.output_rows([first], c[None, :], -chain.ramp[1], True, 0.0, 0.0, p.v_max)
        if math.isfinite(p.max_sway):
            self._add_polygon(lp, k_end)
            lp.polygon = True
        if math.isfinite(p.rail[0]) or math.isfinite(p.rail[1]):
            ix = chain.index['x']
            knots = np.arange(1, k_end)
            lp.output_rows(knots, np.tile(np.eye(chain.n)[ix], (len(knots), 1)), 0.0, True,
                           p.rail[0], p.rail[1], chain.scale[ix])
        self.lp_count += 1
        inputs = lp.solve()
        if inputs is None:
            return None
        states = _simulate(chain, grid, inputs)
        return (grid, inputs, states) if self._verified(inputs, states) else None

    def _add_polygon(self, lp: '_DriveLP', k_end: int):
        """Add the inscribed polygon of the amplitude limit at every knot."""
        chain, p = self.chain, self.chain.problem
        angle = 2.0 * math.pi * np.arange(POLYGON_SIDES) / POLYGON_SIDES
        cos, sin = np.cos(angle)[:, None], np.sin(angle)[:, None] / chain.omega
        faces = cos * chain.sway[0] + sin * chain.sway_rate[0]
        jumps = (cos * chain.sway[1] + sin * chain.sway_rate[1]).ravel()
        bound = p.max_sway * math.cos(math.pi / POLYGON_SIDES)
        # Just after knots 1..K-1 (knot 0's state is given) and, where the sway rate
        # jumps with the input, just after knot 0 and just before knots 1..K.
        sides = [(np.arange(1, k_end), True)]
        if np.any(jumps != 0.0):
            sides = [(np.arange(0, k_end), True), (np.arange(1, k_end + 1), False)]
        for knots, after in sides:
            lp.output_rows(np.repeat(knots, POLYGON_SIDES), np.tile(faces, (len(knots), 1)),
                           np.tile(jumps, len(knots)), after, -np.inf, bound, p.max_sway)

    def _verified(self, inputs: np.ndarray, states: np.ndarray) -> bool:
        """Check a re-simulated plan in physical units (HiGHS works on scaled rows)."""
        chain, p = self.chain, self.chain.problem
        miss = np.abs(states[-1] - chain.target_state()) / chain.scale
        if np.max(miss) > ARRIVAL_TOL:
            return False
        slack = 1.0 + _LIMIT_TOL
        if np.max(np.abs(_outputs(chain, states, inputs, chain.ramp))) > p.v_max * slack:
            return False
        if chain.order == 2 and math.isfinite(p.accel) and \
                np.max(np.abs(states[:, chain.index['ar']])) > p.accel * slack:
            return False
        x = states[:, chain.index['x']]
        room = _LIMIT_TOL * chain.scale[chain.index['x']]
        if np.min(x) < p.rail[0] - room or np.max(x) > p.rail[1] + room:
            return False
        if math.isfinite(p.max_sway):
            # Knots 1..K, just after (input of the next step) and just before a jump.
            after = np.append(inputs, 0.0)[1:]
            worst = max(np.max(_amplitudes(chain, states[1:], after)),
                        np.max(_amplitudes(chain, states[1:], inputs)))
            if worst > p.max_sway * slack:
                return False
        return True


class _DriveLP:
    """
    The LP of one horizon, partially condensed.

    Variables ``v`` (each scaled to O(1)): the drive's own knots -- without a ramp the
    steps' r (one for a whole cruise); with a ramp r at the inner knots,
    ``u_k = (r_k+1 - r_k) / h_k``; with a jerk limit r and ar at the inner knots,
    ``u_k = (ar_k+1 - ar_k) / h_k`` and ``r_k+1 - r_k = h_k (ar_k + ar_k+1) / 2``
    (exact for a constant jerk) -- so the drive's limits are bounds and short rows;
    and the rest of the chain (lag, trolley, pendulum) at checkpoints every
    CHECKPOINT_STEPS knots.  The exact step maps carry each checkpoint to the next
    (equality rows) and to every knot between, so each state at each knot is an affine
    function ``X_k = M_k v + f_k`` of a few dozen variables, and a limit at every knot
    is a short row.
    """

    def __init__(self, chain: _Chain, grid: _Grid):
        self.chain, self.grid = chain, grid
        p = chain.problem
        h = grid.durations
        k_steps = len(h)
        n, order = chain.n, chain.order
        self.checkpoints = np.unique(np.append(np.arange(0, k_steps, CHECKPOINT_STEPS),
                                               k_steps))
        n_drive = grid.n_inputs if order == 0 else order * (k_steps - 1)
        plant = np.arange(order, n)
        n_inner = len(self.checkpoints) - 2
        self.n_var = n_drive + n_inner * len(plant)
        self.blocks = []
        self.polygon = False
        self.bounds = np.tile([-1.0, 1.0], (self.n_var, 1))
        self.bounds[n_drive:] = [-np.inf, np.inf]
        # The input map u = T v + u0, and the drive's states at the knots.
        drive_states = []
        if order == 0:
            self.t = sparse.csr_matrix((np.full(k_steps, p.v_max),
                                        (np.arange(k_steps), grid.input_index)),
                                       shape=(k_steps, self.n_var))
            self.u0 = np.zeros(k_steps)
        else:
            inner = k_steps - 1
            per_step = sparse.diags(1.0 / h)
            diff = sparse.diags([-1.0, 1.0], [0, 1], shape=(k_steps, k_steps + 1))
            r_knots = self._knots(0, p.v_max, p.r0)
            drive_states.append(r_knots)
            if order == 1:
                differenced = r_knots
            else:
                sa = chain.scale[chain.index['ar']]
                a_knots = self._knots(inner, sa, p.ar0)
                drive_states.append(a_knots)
                differenced = a_knots
                self.bounds[inner:n_drive] *= p.accel / sa if math.isfinite(p.accel) else np.inf
                first, last = grid.cruise
                # A steady cruise: ar = 0 at its knots.
                self.bounds[inner + max(first - 1, 0):inner + max(last - 1, 0)] = 0.0
                # The trapezoid rows, in units of Vmax.
                half = sparse.diags(0.5 * h / p.v_max)
                pair = sparse.diags([1.0, 1.0], [0, 1], shape=(k_steps, k_steps + 1))
                rhs = -(diff @ r_knots[1] / p.v_max - half @ pair @ a_knots[1])
                self._add(diff @ r_knots[0] / p.v_max - half @ pair @ a_knots[0], rhs, rhs)
            self.t = sparse.csr_matrix(per_step @ diff @ differenced[0])
            self.u0 = per_step @ diff @ differenced[1]
            # The input's limit on free steps; held at 0 on a cruise's.
            limit = np.where(grid.input_index >= 0, 1.0, 0.0)
            ub = chain.input_bound
            self._add(self.t / ub, -limit - self.u0 / ub, limit - self.u0 / ub)
        self._state_map(drive_states, plant, n_drive)

    def _knots(self, offset: int, scale: float, start: float):
        """Return (map from v, fixed part) of a drive quantity at knots 0..K (0 at K)."""
        k_steps = len(self.grid.durations)
        inner = np.arange(1, k_steps)
        knots = sparse.csr_matrix((np.full(k_steps - 1, scale), (inner, offset + inner - 1)),
                                  shape=(k_steps + 1, self.n_var))
        ends = np.zeros(k_steps + 1)
        ends[0] = start
        return knots, ends

    def _checkpoint_state(self, j: int, drive_states, plant, n_drive):
        """
        Return ((rows, cols, values), p): the chain's state at checkpoint j is P v + p.

        P in triplets: the drive's knot variables there, and this checkpoint's own
        variables for the lag, trolley and pendulum (fixed at the start and the end).
        """
        chain = self.chain
        knot = self.checkpoints[j]
        rows, cols, vals = [], [], []
        fixed = np.zeros(chain.n)
        for i, (knots, ends) in enumerate(drive_states):
            row = knots.getrow(knot)
            rows.append(np.full(row.nnz, i))
            cols.append(row.indices)
            vals.append(row.data)
            fixed[i] = ends[knot]
        if j == 0:
            fixed[plant] = chain.initial_state()[plant]
        elif knot == len(self.grid.durations):
            fixed[plant] = chain.target_state()[plant]
        else:
            rows.append(plant)
            cols.append(n_drive + (j - 1) * len(plant) + np.arange(len(plant)))
            vals.append(chain.scale[plant])
        triplets = tuple(np.concatenate(x) if x else np.zeros(0) for x in (rows, cols, vals))
        return (triplets[0].astype(int), triplets[1].astype(int), triplets[2]), fixed

    def _state_map(self, drive_states, plant, n_drive):
        """
        Build X_k = M_k v + f_k at every knot, and the rows tying the checkpoints.

        Each segment between checkpoints is worked out densely over the few variables
        it touches (its first checkpoint's and its steps' inputs').
        """
        chain, grid = self.chain, self.grid
        n = chain.n
        k_steps = len(grid.durations)
        entries, fixed, links, link_rhs = [], [], [], []
        start = self._checkpoint_state(0, drive_states, plant, n_drive)
        for j in range(len(self.checkpoints) - 1):
            c, e = self.checkpoints[j], self.checkpoints[j + 1]
            span = e - c
            # Local sensitivities: X_c+l = A_l X_c + B_l u_c..c+span-1.
            a = np.zeros((span + 1, n, n))
            b = np.zeros((span + 1, n, span))
            a[0] = np.eye(n)
            for step in range(span):
                phi, gamma = chain.step_map(grid.durations[c + step])
                a[step + 1] = phi @ a[step]
                b[step + 1] = phi @ b[step]
                b[step + 1][:, step] = gamma
            a, b = a.reshape(-1, n), b.reshape(-1, span)
            (p_rows, p_cols, p_vals), f_c = start
            steps = self.t[c:e].tocoo()
            cols = np.unique(np.concatenate([p_cols, steps.col]))
            p_local = np.zeros((n, len(cols)))
            np.add.at(p_local, (p_rows, np.searchsorted(cols, p_cols)), p_vals)
            t_local = np.zeros((span, len(cols)))
            np.add.at(t_local, (steps.row, np.searchsorted(cols, steps.col)), steps.data)
            m = a @ p_local + b @ t_local
            f = a @ f_c + b @ self.u0[c:e]
            keep = span * n if e < k_steps else (span + 1) * n
            r, q = np.nonzero(m[:keep])
            entries.append((c * n + r, cols[q], m[r, q]))
            fixed.append(f[:keep])
            # The end of this segment is the next checkpoint (in the lag, trolley and
            # pendulum states; the drive's agree by construction), in units of scale.
            start = self._checkpoint_state(j + 1, drive_states, plant, n_drive)
            (e_rows, e_cols, e_vals), f_e = start
            end = m[span * n + plant] / chain.scale[plant][:, None]
            r, q = np.nonzero(end)
            row0 = len(link_rhs) * len(plant)
            mine = np.isin(e_rows, plant)
            local = np.searchsorted(plant, e_rows[mine])
            links.append((np.concatenate([row0 + r, row0 + local]),
                          np.concatenate([cols[q], e_cols[mine]]),
                          np.concatenate([end[r, q], -e_vals[mine] / chain.scale[e_rows[mine]]])))
            link_rhs.append((f_e[plant] - f[span * n + plant]) / chain.scale[plant])
        rows, cols, vals = (np.concatenate(x) for x in zip(*links))
        rhs = np.concatenate(link_rhs)
        self._add(sparse.csr_matrix((vals, (rows, cols)), shape=(len(rhs), self.n_var)), rhs, rhs)
        rows, cols, vals = (np.concatenate(x) for x in zip(*entries))
        self.state_rows = sparse.csr_matrix((vals, (rows, cols)),
                                            shape=((k_steps + 1) * n, self.n_var))
        self.state_fixed = np.concatenate(fixed).reshape(k_steps + 1, n)

    def _add(self, matrix, lo, hi):
        m = matrix.shape[0]
        self.blocks.append((sparse.csr_matrix(matrix), np.broadcast_to(lo, (m,)),
                            np.broadcast_to(hi, (m,))))

    def output_rows(self, knots, c, d, after, lo, hi, scale):
        """
        Add rows ``lo <= c . X_knot + d u <= hi`` (one per entry; ``c`` (m, n)).

        ``u`` is the input of the step after the knot, or before it where ``after`` is
        False (it matters where r, or V, jumps).  Physical units; ``scale`` divides
        each row.
        """
        n = self.chain.n
        knots = np.asarray(knots, dtype=int)
        m = len(knots)
        c = np.asarray(c, dtype=float)
        pick = sparse.csr_matrix((c.ravel(), (np.repeat(np.arange(m), n),
                                              (knots[:, None] * n + np.arange(n)).ravel())),
                                 shape=(m, self.state_rows.shape[0]))
        rows = pick @ self.state_rows
        const = np.einsum('ij,ij->i', c, self.state_fixed[knots])
        d = np.broadcast_to(np.asarray(d, dtype=float), (m,))
        j = np.where(after, knots, knots - 1)
        jump = np.flatnonzero((d != 0.0) & (j >= 0) & (j < len(self.u0)))
        if len(jump):
            rows = rows + sparse.csr_matrix((d[jump], (jump, j[jump])),
                                            shape=(m, len(self.u0))) @ self.t
            const[jump] += d[jump] * self.u0[j[jump]]
        inv = 1.0 / np.broadcast_to(np.asarray(scale, dtype=float), (m,))
        self._add(sparse.diags(inv) @ rows, (lo - const) * inv, (hi - const) * inv)

    def solve(self) -> Optional[np.ndarray]:
        """Return the steps' inputs of a feasible point (clipped to their bounds), or None."""
        a = sparse.vstack([b[0] for b in self.blocks], format='csr')
        a.data[np.abs(a.data) < _NEGLIGIBLE] = 0.0
        a.eliminate_zeros()
        lo = np.concatenate([b[1] for b in self.blocks])
        hi = np.concatenate([b[2] for b in self.blocks])
        eq = lo == hi
        upper, lower = ~eq & np.isfinite(hi), ~eq & np.isfinite(lo)
        a_ub = sparse.vstack([a[upper], -a[lower]])
        b_ub = np.concatenate([hi[upper], -lo[lower]])
        methods = ('highs-ipm', 'highs-ds') if self.polygon else ('highs-ds', 'highs-ipm')
        for method in methods:
            res = linprog(np.zeros(self.n_var), A_ub=a_ub if a_ub.shape[0] else None,
                          b_ub=b_ub if a_ub.shape[0] else None, A_eq=a[eq], b_eq=lo[eq],
                          bounds=self.bounds, method=method, options=_HIGHS_OPTIONS)
            if res.status not in (1, 4):
                break
        if res.status != 0:
            return None
        v = np.clip(res.x, self.bounds[:, 0], self.bounds[:, 1])
        bound = self.chain.input_bound
        return np.clip(self.t @ v + self.u0, -bound, bound)


# --------------------------------------------------------------------------------------
# The plan and the planner


@dataclass(frozen=True, eq=False)
class RestToRestPlan:
    """
    A minimum-time move: its time, bracket, and the planned profile at the knots.

    Attributes
    ----------
    time_s : float
        Duration of the plan, s: a horizon found feasible, so an upper bound of the
        minimum time ``T*``.
    lower_bound_s : float
        Proven lower bound of ``T*``, s (:func:`rest_to_rest_lower_bound`).
    knot_times_s : ndarray
        Knot times, s, from 0 to ``time_s``.
    ramp_output_mps, ramp_rate_mps2, trolley_velocity_mps : ndarray
        r (m/s), ar (m/s^2) and V (m/s) at the knots; where a quantity jumps at a
        knot (no ramp: r; no ramp and no lag: V) its value just after the knot.
        Without a ramp, ar is 0 between the jumps.
    trolley_position_m, sway_m, sway_amplitude_m : ndarray
        x (m), the load's displacement s (m) and the sway amplitude (m) at the knots.
    step_s : float
        The plan step h, s (the cruise's steps are longer).
    cruise_s : float
        Length of the cruise, s (0: none).
    lp_solves : int
        LPs solved.
    planning_time_s : float
        Wall time of the planning, s (for reports; varies with the machine).

    """

    time_s: float
    lower_bound_s: float
    knot_times_s: np.ndarray = field(repr=False)
    ramp_output_mps: np.ndarray = field(repr=False)
    ramp_rate_mps2: np.ndarray = field(repr=False)
    trolley_velocity_mps: np.ndarray = field(repr=False)
    trolley_position_m: np.ndarray = field(repr=False)
    sway_m: np.ndarray = field(repr=False)
    sway_amplitude_m: np.ndarray = field(repr=False)
    step_s: float
    cruise_s: float
    lp_solves: int
    planning_time_s: float
    _chain: _Chain = field(repr=False)
    _inputs: np.ndarray = field(repr=False)
    _states: np.ndarray = field(repr=False)
    #: The last times asked for and their (states, inputs): a law asks the position and
    #: each row of the pendulum state at one instant, and each would be an exponential.
    #: (One tuple in a list, replaced whole: a reader in another thread sees a pair.)
    _last: list = field(default_factory=lambda: [(None, None)], repr=False)

    @property
    def bracket(self) -> Tuple[float, float]:
        """Return (lower, upper) bounds of the minimum time, s."""
        return self.lower_bound_s, self.time_s

    @property
    def input_kind(self) -> str:
        """Return what a step holds constant: 'jerk_mps3', 'accel_mps2' or 'ramp_mps'."""
        return ('ramp_mps', 'accel_mps2', 'jerk_mps3')[self._chain.order]

    @property
    def step_inputs(self) -> np.ndarray:
        """Return each step's held input (units: :attr:`input_kind`)."""
        return self._inputs.copy()

    def _output(self, t, output):
        """Return an output at times t (s), exact: the step's map from its knot."""
        c, d = output
        times = np.atleast_1d(np.asarray(t, dtype=float))
        key = times.tobytes()
        last_key, found = self._last[0]
        if last_key != key:
            found = self._states_at(times)
            self._last[0] = (key, found)
        states, inputs = found
        values = states @ c + d * inputs
        return float(values[0]) if np.ndim(t) == 0 else values

    def _states_at(self, times: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the chain's states and held inputs at the times (s), exact."""
        chain = self._chain
        # Before 0 the plan has not started (its first knot); from time_s on it is at rest.
        states = np.tile(chain.target_state(), (len(times), 1))
        inputs = np.zeros(len(times))
        states[times <= 0.0] = self._states[0]
        inside = (times > 0.0) & (times < self.time_s)
        if np.any(inside):
            k = np.searchsorted(self.knot_times_s, times[inside], side='right') - 1
            k = np.minimum(k, len(self._inputs) - 1)
            phi, gamma = chain.step_maps(times[inside] - self.knot_times_s[k])
            states[inside] = np.einsum('mij,mj->mi', phi, self._states[k]) + \
                gamma * self._inputs[k][:, None]
            inputs[inside] = self._inputs[k]
        if len(self._inputs):
            inputs[times <= 0.0] = self._inputs[0]
        return states, inputs

    def ramp_output_at(self, t):
        """Return the ramp-generator output r(t), m/s (t in s; scalar or array)."""
        return self._output(t, self._chain.ramp)

    def ramp_rate_at(self, t):
        """Return the ramp generator's rate dr/dt at t, m/s^2 (t in s; scalar or array)."""
        return self._output(t, self._chain.rate)

    def velocity_at(self, t):
        """Return the trolley velocity V(t), m/s (t in s; scalar or array)."""
        return self._output(t, self._chain.velocity)

    def position_at(self, t):
        """Return the trolley position x(t), m (t in s; scalar or array)."""
        c = np.zeros(self._chain.n)
        c[self._chain.index['x']] = 1.0
        return self._output(t, (c, 0.0))

    def sway_at(self, t):
        """Return the load's displacement s(t) from below the trolley, m."""
        return self._output(t, self._chain.sway)

    def pendulum_state_at(self, t: float) -> np.ndarray:
        """Return the pendulum block's state z(t) (its own coordinates) at a time t, s."""
        cz, dz = self._chain.pendulum
        return np.array([self._output(t, (row, d)) for row, d in zip(cz, dz)])


def _search(solve, lower: float, seed: float, tol: float, stride: float, what: str):
    """
    Return (horizon, solution): the shortest horizon found feasible, to ``tol``.

    Tries ``lower`` (proven: nothing shorter is feasible) first: where the bound is
    attained, as for a move of whole periods, the plan is exactly optimal.  Then
    gallops from ``seed`` -- down while feasible, up while not, from ``stride`` and
    doubling it -- and bisects.
    """
    found = {}

    def feasible(horizon):
        solution = solve(horizon)
        if solution is not None:
            found[horizon] = solution
        return solution is not None

    if lower > 0.0 and feasible(lower):
        return lower, found[lower]
    lo, hi = lower, max(seed, lower + tol)
    if feasible(hi):
        while hi - stride > lo:
            if not feasible(hi - stride):
                lo = hi - stride
                break
            hi, stride = hi - stride, 2.0 * stride
    else:
        lo = hi
        while True:
            hi = lo + stride
            if hi > MAX_HORIZON_S:
                raise ParameterError(f'no plan within {MAX_HORIZON_S:g} s: {what}')
            if feasible(hi):
                break
            lo, stride = hi, 2.0 * stride
    lo, hi = bisect_feasible(feasible, lo, hi, tol)
    return hi, found[hi]


def minimum_time_move(distance_m: float, v_max_mps: float, pendulum: PendulumBlock, *,
                      accel_limit_mps2: float = _DRIVE['accel_limit_mps2'].default,
                      jerk_limit_mps3: float = math.inf,
                      lag_s: float = _DRIVE['lag_s'].default,
                      initial: Optional[InitialState] = None,
                      max_sway_m: float = math.inf,
                      rail_min_m: Optional[float] = None,
                      rail_max_m: Optional[float] = None,
                      step_s: float = DEFAULT_STEP_S,
                      time_tol_s: float = _PARAMETERS['time_tol_s'].default,
                      horizon_hint_s: Optional[float] = None,
                      cruise: bool = True,
                      final_pendulum_state: Sequence[float] = ()) -> RestToRestPlan:
    """
    Return the fastest motion to rest at ``x0 + distance_m`` with the load at rest.

    Parameters
    ----------
    distance_m : float
        Signed travel D, m (the sign gives the direction).
    v_max_mps : float
        Velocity bound of the ramp output, m/s (> 0).
    pendulum : PendulumBlock
        The sway dynamics: ``single_pendulum(L)`` or ``hook_and_load(...)``.
    accel_limit_mps2, jerk_limit_mps3 : float
        Ramp-generator limits a (m/s^2) and j (m/s^3), > 0; ``math.inf`` = none.
    lag_s : float
        Speed-loop time constant, s (>= 0).
    initial : InitialState, optional
        Where the move starts (default: at rest at x0 = 0, no sway).
    max_sway_m : float
        Sway amplitude limit, m, honoured at every knot (inscribed 16-gon: motions
        whose amplitude stays below 0.981 of it are all admitted); ``math.inf`` = none.
    rail_min_m, rail_max_m : float, optional
        Rail ends, m: the trolley stays within them at every knot.
    step_s : float
        Plan step h, s, in [0.002, 0.5] (DEFAULT_STEP_S; REFERENCE_STEP_S for
        reference times).
    time_tol_s : float
        Bisection width, s, in [1e-4, 1].
    horizon_hint_s : float, optional
        First horizon tried, s (a previous plan's remaining time: a warm start).
    cruise : bool
        Plan long moves as two windows and a cruise (fast; see the module docstring);
        False: one uniform grid over the whole horizon (slow, for checks).
    final_pendulum_state : sequence of float
        The linear pendulum's state at the end, in the block's coordinates (default:
        at rest).  A small offset makes a non-linear pendulum arrive at rest (the law
        aims the linear model at minus its non-linear miss); the lower bound tried
        first is then that of the rest-to-rest move, a start and no longer a bound.

    Returns
    -------
    RestToRestPlan

    Raises ParameterError naming the argument and its allowed range: non-finite or
    out-of-range values, an initial state beyond the limits, a target off the rail, a
    ramp rate that carries r beyond ``v_max_mps`` before the jerk limit stops it, a
    sway limit below the initial amplitude (over the polygon's factor) or so small the
    trolley could not reach ``v_max_mps`` within MAX_SWAY_RAMP_S, or no plan within
    MAX_HORIZON_S.

    """
    started = time.perf_counter()
    problem = _check_problem(distance_m, v_max_mps, pendulum, accel_limit_mps2,
                             jerk_limit_mps3, lag_s, initial, max_sway_m, rail_min_m,
                             rail_max_m, final_pendulum_state)
    step = _check('step_s', step_s)
    tol = _check('time_tol_s', time_tol_s)
    hint = None if horizon_hint_s is None else _check('horizon_hint_s', horizon_hint_s)
    if not isinstance(cruise, bool):
        raise ParameterError(f'cruise must be true or false, got {cruise!r}')
    chain = _Chain(problem)
    lower = _lower_bound(problem)
    at_rest = problem.distance == 0.0 and problem.v0 == 0.0 and problem.r0 == 0.0 \
        and problem.ar0 == 0.0 and not np.any(problem.z0) and problem.zf is None
    if at_rest:
        states = chain.initial_state()[None, :]
        return _plan(chain, 0.0, 0.0, None, states, np.zeros(0), step, 0, started)
    horizon = _Horizon(chain, step, cruise)
    rail = 'the rail [rail_min_m, rail_max_m] = [%g, %g] m may be too short for the ' \
        'initial state' % problem.rail if any(map(math.isfinite, problem.rail)) else ''
    # The drive's lag costs about itself over the bound, a grid about a step.
    stride = max(2.0 * tol, problem.lag + 2.0 * step)
    seed = lower + stride
    lp_count = 0
    if hint is not None:
        # A warm start: the optimum is expected within a few tol of the hint.
        seed, stride = hint, 2.0 * tol
    elif math.isfinite(problem.max_sway):
        # The limit only lengthens a move: plan without it first.  A plan that keeps
        # within it anyway is the answer; otherwise its time plus about the
        # quasi-static ramp the limit imposes where the plan swings over it seeds the
        # search (the polygon's LPs are the expensive ones).
        free = _Horizon(_Chain(replace(problem, max_sway=math.inf)), step, cruise)
        free_time, solution = _search(free.solve, lower, seed, tol, stride,
                                      rail or 'the move is not reachable')
        lp_count += free.lp_count
        grid, inputs, states = solution
        if horizon._verified(inputs, states):
            return _plan(chain, free_time, lower, grid, states, inputs, step, lp_count,
                         started)
        swing = float(np.max(_amplitudes(chain, states, np.append(inputs, 0.0))))
        ramp = problem.v_max / (chain.omega ** 2 * problem.max_sway)
        excess = ramp * max(0.0, 1.0 - problem.max_sway / swing)
        seed, stride = free_time + excess, max(2.0 * tol, 0.25 * excess)
    causes = [f'max_sway_m = {problem.max_sway:g} m may be too small'] \
        if math.isfinite(problem.max_sway) else []
    limited = ' or '.join(causes + ([rail] if rail else [])) or 'the move is not reachable'
    time_s, (grid, inputs, states) = _search(horizon.solve, lower, seed, tol, stride, limited)
    return _plan(chain, time_s, lower, grid, states, inputs, step,
                 lp_count + horizon.lp_count, started)


def _plan(chain, time_s, lower, grid, states, inputs, step, lp_count,
          started) -> RestToRestPlan:
    durations = grid.durations if grid is not None else np.zeros(0)
    first, last = grid.cruise if grid is not None else (0, 0)
    cruise_s = float(np.sum(durations[first:last]))
    times = np.concatenate([[0.0], np.cumsum(durations)])
    if len(times) > 1:
        times[-1] = time_s  # drop the rounding of the sum
    right = np.append(inputs, 0.0)
    return RestToRestPlan(
        time_s=float(time_s), lower_bound_s=float(lower), knot_times_s=times,
        ramp_output_mps=_outputs(chain, states, inputs, chain.ramp),
        ramp_rate_mps2=_outputs(chain, states, inputs, chain.rate),
        trolley_velocity_mps=_outputs(chain, states, inputs, chain.velocity),
        trolley_position_m=states[:, chain.index['x']].copy(),
        sway_m=_outputs(chain, states, inputs, chain.sway),
        sway_amplitude_m=_amplitudes(chain, states, right),
        step_s=step, cruise_s=cruise_s, lp_solves=lp_count,
        planning_time_s=time.perf_counter() - started,
        _chain=chain, _inputs=inputs, _states=states)
