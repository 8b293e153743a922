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
The estimator: the crane's state now, from readings of their own ages.

The second step of the law's data path.  From the gated readings (each with the time it
was taken) and the commands the law sent, it gives the state at the control instant:

* **Drive** — :class:`~antisway_ros.core.drive_tracker.DriveTracker`: the modelled drive
  state (r, r', V), corrected by the measured speed, and the identified drive.
* **Trolley position** — the last position reading carried forward by the drive model's
  travel since it was taken.
* **Cable length** — an alpha-beta tracker of length and hoisting speed, carried forward
  from its reading's time.
* **Sway** — a Luenberger observer of (sway angle, load velocity) driven by the trolley's
  modelled motion.  It fuses each angle reading *at the time it was taken* and predicts
  from there to now over the trolley motion since (a late camera-type sensor is then no
  later than a prompt one, only noisier).  Its poles sit at ``bandwidth * sqrt(g/L)``,
  so the paper's load velocity ``psi = V - phi'`` comes without a lagging differentiator.

Observer model (small angle, physical units)::

    theta'  = (v_load - V - L' theta) / L          v_load' = -g theta

with the trolley velocity V as input and the measured angle as output.  Units: m, s, rad.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Optional, Tuple

import numpy as np
from scipy.linalg import expm, solve_discrete_are

from .drive import DriveModel, DriveState
from .drive_tracker import DriveEstimate, DriveTracker
from .pendulum import PendulumModel
from .sample_gate import GatedReading

__all__ = ['Estimate', 'Estimator', 'SwayObserver', 'BlockObserver', 'CableLengthFilter']


class SwayObserver:
    """
    Luenberger observer of (sway angle rad, load velocity m/s), discretised per step.

    The poles are placed at ``bandwidth * sqrt(g/L)`` with damping 0.7 for each update,
    so the observer keeps its character while the cable length changes.
    """

    DAMPING = 0.7

    def __init__(self, g_mps2: float, bandwidth: float):
        self.g = g_mps2
        self.bandwidth = bandwidth
        self.theta = 0.0
        self.v_load = 0.0
        self.initialised = False

    def reset(self, theta_rad: float, trolley_velocity_mps: float) -> None:
        """Start from a measured angle with the load assumed moving with the trolley."""
        self.theta = theta_rad
        self.v_load = trolley_velocity_mps
        self.initialised = True

    def _transition(self, length: float, rate: float, dt: float):
        """Return (F, G) of the exact discretisation for constant L, L' and V over dt."""
        # A = [[-rate/L, 1/L], [-g, 0]]; closed-form 2x2 matrix exponential.
        a11, a12, a21 = -rate / length, 1.0 / length, -self.g
        half_tr = 0.5 * a11
        det = -a12 * a21
        q2 = half_tr * half_tr - det
        if q2 < 0.0:
            q = math.sqrt(-q2)
            c, s_over_q = math.cos(q * dt), math.sin(q * dt) / q
        else:
            q = math.sqrt(q2)
            c, s_over_q = math.cosh(q * dt), (math.sinh(q * dt) / q if q > 0 else dt)
        e = math.exp(half_tr * dt)
        f11 = e * (c + s_over_q * (a11 - half_tr))
        f12 = e * s_over_q * a12
        f21 = e * s_over_q * a21
        f22 = e * (c - s_over_q * half_tr)
        # Input V enters theta' as -V/L; G = A^-1 (F - I) B, from A G = (F - I) B.
        b1 = -1.0 / length
        r1, r2 = (f11 - 1.0) * b1, f21 * b1
        g1 = r2 / a21
        g2 = (r1 - a11 * g1) / a12
        return (f11, f12, f21, f22), (g1, g2)

    def predict(self, state: Tuple[float, float], v_mean: float, length: float, rate: float,
                dt: float, accel: float = 0.0) -> Tuple[float, float]:
        """
        Return (theta, v_load) after dt with the trolley at mean velocity v_mean (m/s).

        ``accel`` is the trolley's mean acceleration over dt (m/s^2), for the
        pendulum's non-linear terms.
        """
        if dt <= 0.0:
            return state
        (f11, f12, f21, f22), (g1, g2) = self._transition(length, rate, dt)
        th, vl = state
        # The pendulum's own non-linearity on top of the exact linear step (explicit, its
        # terms are of second and third order).  With L theta'' = -x'' cos - g sin and
        # v_load = V + L theta' cos, exactly
        #     v_load' = x'' sin^2 - g sin cos - L theta'^2 sin,
        #     theta'  = (v_load - V) / (L cos)
        # against the linear -g theta and (v_load - V) / L.  At 0.15 rad of sway the
        # linear model's load velocity is cm/s off within a second: a plan would land so.
        s_th, c_th = math.sin(th), math.cos(th)
        omega_sway = (vl - v_mean) / (length * c_th)
        d_vl = dt * (accel * s_th * s_th - self.g * (s_th * c_th - th)
                     - length * omega_sway ** 2 * s_th)
        d_th = dt * (vl - v_mean) / length * (1.0 / c_th - 1.0)
        return (f11 * th + f12 * vl + g1 * v_mean + d_th,
                f21 * th + f22 * vl + g2 * v_mean + d_vl)

    def correct(self, predicted: Tuple[float, float], theta_meas: float, length: float,
                rate: float, dt: float) -> Tuple[float, float]:
        """Return the state corrected by an angle reading, dt after the previous one."""
        if dt <= 0.0:
            dt = 1e-3
        (f11, f12, f21, f22), _ = self._transition(length, rate, dt)
        # Current-estimator gain placing the error poles of (I - K C) F.
        w = self.bandwidth * math.sqrt(self.g / length)
        zeta = self.DAMPING
        mag = math.exp(-zeta * w * dt)
        ang = w * math.sqrt(1.0 - zeta * zeta) * dt
        trace_d, det_d = 2.0 * mag * math.cos(ang), mag * mag
        det_f = f11 * f22 - f12 * f21
        k1 = 1.0 - det_d / det_f
        k2 = (f11 * (1.0 - k1) + f22 - trace_d) / f12
        innov = theta_meas - predicted[0]
        return predicted[0] + k1 * innov, predicted[1] + k2 * innov


class BlockObserver:
    """
    Observer of a hook with a rigged load (both modes), from the cable angle.

    The linear model of :class:`~antisway_ros.core.pendulum.PendulumModel` in the
    coordinates ``w = z - b V`` (V the trolley velocity), in which the trolley's mean
    velocity over a step is the input and the zero-order-hold step is exact:
    ``w+ = F w + (F - I) b V``.  The cable angle ``theta1`` is the first state.  The
    correction is the steady-state Kalman gain for an unknown trolley acceleration of
    ACCEL_NOISE_MPS2 and an angle noise of ANGLE_NOISE_RAD, per cable length and step.
    The state handed around is ``w`` (a tuple); :meth:`state` returns z.
    """

    ACCEL_NOISE_MPS2 = 0.05
    ANGLE_NOISE_RAD = 0.001

    def __init__(self, g_mps2: float, rigging_length_m: float, mass_ratio: float):
        self.g = g_mps2
        self.rigging = rigging_length_m
        self.ratio = mass_ratio
        self._cache: Dict[Tuple[float, float], tuple] = {}
        self.solves = 0  # Riccati solves so far (the estimator's costly job)

    def model(self, length: float) -> PendulumModel:
        """Return the pendulum model for a cable length, m (cached per mm)."""
        key = (round(length, 3), -1.0)
        entry = self._cache.get(key)
        if entry is None:
            entry = (PendulumModel.build(key[0], self.rigging, self.ratio, self.g),)
            self._cache[key] = entry
        return entry[0]

    def _step(self, length: float, dt: float):
        key = (round(length, 3), round(dt, 4))
        entry = self._cache.get(key)
        if entry is None:
            block = self.model(length).block
            f = expm(block.a_matrix * key[1])
            g_in = (f - np.eye(len(f))) @ block.b_vector
            entry = (f, g_in, self._gain(length, key[1]))
            self._cache[key] = entry
        return entry

    def _gain(self, length: float, dt: float) -> np.ndarray:
        """
        Return the steady-state Kalman gain, per 1 % of cable length and per step.

        The model is exact per mm (above); the gain, a Riccati solution, changes little
        with the length: solved on a 1 % grid, it is not solved again in every step of
        a hoist.
        """
        grid = round(math.log(length) / _GAIN_GRID)
        key = ('gain', grid, dt)
        gain = self._cache.get(key)
        if gain is None:
            f, c, q, r = self.filter_equation(math.exp(grid * _GAIN_GRID), dt)
            p = filter_riccati(f, c, q, r)
            self.solves += 1
            gain = p @ c / float(c @ p @ c + r)
            self._cache[key] = gain
        return gain

    def filter_equation(self, length: float, dt: float) -> tuple:
        """
        Return the Kalman filter's (F, c, Q, r) for a cable length (m) and a step (s).

        F the exact step of the linear model, c the cable angle's output row, Q the
        process noise of an unknown trolley acceleration (ACCEL_NOISE_MPS2, white over
        the step) and r the angle reading's variance (ANGLE_NOISE_RAD squared), rad^2.
        """
        block = self.model(length).block
        f = expm(block.a_matrix * dt)
        c = np.zeros(len(f))
        c[0] = 1.0
        q = (self.ACCEL_NOISE_MPS2 ** 2 * dt) * np.outer(block.b_vector, block.b_vector)
        q += 1e-12 * np.eye(len(f))
        return f, c, q, self.ANGLE_NOISE_RAD ** 2

    def reset_state(self, theta_rad: float, length: float, velocity_mps: float) -> tuple:
        """Return the state of a load hanging still in line with the cable at theta_rad."""
        block = self.model(length).block
        n = len(block.b_vector) // 2
        z = np.concatenate([np.full(n, theta_rad), np.zeros(n)])
        return tuple(z - block.b_vector * velocity_mps)

    def predict(self, state, v_mean: float, length: float, rate: float, dt: float,
                accel: float = 0.0):
        """Return the state after dt with the trolley at mean velocity v_mean (m/s)."""
        if dt <= 0.0:
            return state
        f, g_in, _ = self._step(length, dt)
        return tuple(f @ np.asarray(state) + g_in * v_mean)

    def correct(self, predicted, theta_meas: float, length: float, rate: float, dt: float):
        """Return the state corrected by a cable-angle reading."""
        _, _, gain = self._step(length, max(dt, 1e-3))
        w = np.asarray(predicted)
        return tuple(w + gain * (theta_meas - w[0]))

    def state(self, w, length: float, velocity_mps: float) -> np.ndarray:
        """Return z (angles and rates) from the observer's state w."""
        return np.asarray(w) + self.model(length).block.b_vector * velocity_mps


#: Step of the rigged observer's gain schedule, in log of the cable length (1 %).
_GAIN_GRID = 0.01


def filter_riccati(f: np.ndarray, c: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """
    Return the stabilising solution P of the filter Riccati equation of one step.

    ``P = F P F' - F P c (c' P c + r)^-1 c' P F' + Q`` for the step matrix ``f`` (n x n),
    the output row ``c`` (n), the process noise ``q`` (n x n) and the reading's noise
    variance ``r``: the prediction covariance of the steady-state Kalman filter.  From
    the stable invariant subspace of the symplectic pencil's matrix (F is a matrix
    exponential, so invertible): for the hook and load's four states that is one 8 x 8
    eigenproblem, a tenth of a millisecond, where scipy's general QZ solver takes six
    tenths in a control step that also builds the models.  Should the split into n
    stable and n unstable eigenvalues fail (a mode neither excited nor seen, which the
    rigged pendulum's model never has), scipy's solver answers.
    """
    n = len(f)
    a_inv_t = np.linalg.inv(f)          # (F')^-T = F^-1
    g = np.outer(c, c) / r
    z = np.block([[f.T + g @ a_inv_t @ q, -g @ a_inv_t], [-a_inv_t @ q, a_inv_t]])
    values, vectors = np.linalg.eig(z)
    stable = np.abs(values) < 1.0
    if np.count_nonzero(stable) == n:
        basis = vectors[:, stable]
        p = np.linalg.solve(basis[:n].T, basis[n:].T).T.real
        if np.all(np.isfinite(p)):
            return 0.5 * (p + p.T)
    return solve_discrete_are(f.T, c[:, None], q, np.array([[r]]))


class CableLengthFilter:
    """
    Alpha-beta tracker of the cable length (m) and hoisting speed (m/s).

    The suspension-length sensor is noisy and the law needs dL/dt for the observer and
    the braking plan; a tracker with a fixed time constant gives both without a
    differentiator's noise, but a hoist that starts or stops changes the rate at once,
    and the tracker takes about a second to follow (the braking planned meanwhile for a
    hoist that had stopped).  So it detects the manoeuvre, as target trackers do: two
    innovations in a row of one sign beyond :data:`MANOEUVRE_SIGMAS` times their own
    running deviation (learned while nothing happens, at least :data:`MIN_SIGMA_M`; the
    first :data:`WARM_UP` only teach it) make the time constant :data:`MANOEUVRE_FACTOR`
    times shorter for the next ``tc`` seconds (for 100 Hz readings with 5 mm of noise,
    the rate is within 0.05 m/s of a stopped hoist's 0.4 s after it stopped, against
    1.4 s).
    """

    #: Innovations beyond this many deviations, twice running, are a manoeuvre.
    MANOEUVRE_SIGMAS = 4.0
    #: The time constant is this many times shorter while the manoeuvre is followed.
    MANOEUVRE_FACTOR = 4.0
    #: Floor of the innovations' deviation, m (a sensor better than this is not assumed).
    MIN_SIGMA_M = 0.001
    #: Innovations whose mean square is the deviation's first estimate (none is judged).
    WARM_UP = 8

    def __init__(self, time_constant_s: float = 0.3):
        self.tc = time_constant_s
        self.length = math.nan
        self.rate = 0.0
        self.t = math.nan
        self._variance = math.nan   # of the innovations while nothing happens, m^2
        self._innovations = 0
        self._last_sign = 0.0       # sign of the last innovation beyond the threshold
        self._fast_until = -math.inf
        self.manoeuvres = 0

    def update(self, measured_m: float, t: float) -> Tuple[float, float]:
        """Fold in a reading taken at time t (s); return (L m, dL/dt m/s) at t."""
        if math.isnan(self.length):
            self.length, self.rate, self.t = measured_m, 0.0, t
            return self.length, self.rate
        dt = t - self.t
        if dt <= 0.0:
            return self.length, self.rate
        pred = self.length + self.rate * dt
        err = measured_m - pred
        tc = self.tc / self.MANOEUVRE_FACTOR if t < self._fast_until else self.tc
        if self._manoeuvre(err):
            tc = self.tc / self.MANOEUVRE_FACTOR
            self._fast_until = t + self.tc
            self.manoeuvres += 1
        # Critically damped second-order tracker with natural frequency 1/tc.
        w = 1.0 / tc
        alpha = min(1.0, 2.0 * w * dt)
        beta = min(1.0, (w * dt) ** 2)
        self.length = pred + alpha * err
        self.rate = self.rate + beta * err / dt
        self.t = t
        return self.length, self.rate

    def _manoeuvre(self, err: float) -> bool:
        """Return whether this innovation, with the last, says the hoist changed speed."""
        self._innovations += 1
        if self._innovations <= self.WARM_UP:
            # The deviation's first estimate: the mean square of the first innovations.
            previous = 0.0 if math.isnan(self._variance) else self._variance
            self._variance = previous + (err * err - previous) / self._innovations
            return False
        sigma = max(math.sqrt(self._variance), self.MIN_SIGMA_M)
        if abs(err) <= self.MANOEUVRE_SIGMAS * sigma:
            self._last_sign = 0.0
            # The deviation is learned from the quiet innovations only (about 50 of them).
            self._variance += 0.02 * (err * err - self._variance)
            return False
        sign = math.copysign(1.0, err)
        second = sign == self._last_sign
        self._last_sign = 0.0 if second else sign
        return second

    def at(self, t: float) -> float:
        """Return the length carried forward to time t (s), m."""
        return self.length + self.rate * max(0.0, t - self.t)


@dataclass(frozen=True)
class Estimate:
    """
    The crane's state at one control instant ``t`` (s).

    Attributes
    ----------
    position_m, velocity_mps : float
        Trolley position and velocity.
    drive : tuple
        Modelled drive state (ramp output r m/s, its rate m/s^2, velocity V m/s).
    theta_rad, load_velocity_mps : float
        Sway angle and load velocity of the pendulum the phase plane plans for: the
        load on its cable, or a rigged load's slow mode as a single pendulum of
        ``pendulum_length_m`` (:mod:`antisway_ros.core.pendulum`).
    cable_length_m, cable_rate_mps : float
        Cable length (measured, pivot to load or hook) and its rate.
    pendulum_length_m : float
        Length of that pendulum, m (the cable length without rigging).
    sway_m, sway_amplitude_m : float
        The load's displacement from below the trolley and its sway amplitude, m (both
        modes of a rigged load).
    pendulum : PendulumModel
        The linear pendulum model; ``pendulum_state`` its state (angles rad, rates rad/s).
    drive_estimate : DriveEstimate
        The identified drive.
    g_mps2 : float
        Gravity.

    """

    t: float
    position_m: float
    velocity_mps: float
    drive: DriveState
    theta_rad: float
    load_velocity_mps: float
    cable_length_m: float
    cable_rate_mps: float
    pendulum_length_m: float
    sway_m: float
    sway_amplitude_m: float
    pendulum: PendulumModel
    pendulum_state: Tuple[float, ...]
    drive_estimate: DriveEstimate
    g_mps2: float

    @property
    def omega_radps(self) -> float:
        """Return the frequency of the pendulum the phase plane plans for, rad/s."""
        return math.sqrt(self.g_mps2 / self.pendulum_length_m)


class Estimator:
    """
    The state now from readings of their own ages (see the module docstring).

    ``estimate(readings, t)`` once per control step, after which ``set_command`` tells
    it what the law commanded from t on.
    """

    def __init__(self, g_mps2: float, bandwidth: float, drive: DriveModel,
                 identify: bool = True, rigging_length_m: float = 0.0,
                 rigging_mass_ratio: float = 1.0):
        self.g = g_mps2
        self.rigged = rigging_length_m > 0.0
        self.observer = (BlockObserver(g_mps2, rigging_length_m, rigging_mass_ratio)
                         if self.rigged else SwayObserver(g_mps2, bandwidth))
        self._single = {}
        self.tracker = DriveTracker(drive, identify)
        self.restart()

    def restart(self) -> None:
        """Forget the crane's state (the drive's learned parameters stay)."""
        self.cable = CableLengthFilter()
        self._base: Optional[Tuple[float, Tuple[float, float]]] = None  # (time, state)
        self._inputs: List[Tuple[float, float, float]] = []  # (t, L, L') per step
        self._position: Optional[Tuple[float, float]] = None  # (value, time)
        self._started = False
        self._solved = False
        self._seen: Dict[str, float] = {}

    @property
    def started(self) -> bool:
        """Return True once every required measurement has been read."""
        return self._started

    def set_command(self, t: float, command_mps: float) -> None:
        """Record that the law commands ``command_mps`` from time t (s) on."""
        self.tracker.set_command(t, command_mps)

    @property
    def worked(self) -> bool:
        """Return True if the last estimate did a costly job (a drive fit, a Riccati solve)."""
        return self.tracker.worked or self._solved

    def estimate(self, readings: Dict[str, GatedReading], t: float) -> Estimate:
        """Fold in the new readings and return the state at time t (s)."""
        solves = getattr(self.observer, 'solves', 0)
        try:
            return self._estimate(readings, t)
        finally:
            self._solved = getattr(self.observer, 'solves', 0) != solves

    def _estimate(self, readings: Dict[str, GatedReading], t: float) -> Estimate:
        cable = readings['cable_length_m']
        angle = readings['sway_angle_rad']
        velocity = readings['trolley_velocity_mps']
        position = readings['trolley_position_m']
        if not self._started:
            # The first readings: the drive as measured and settled, the load at rest.
            self.tracker.reset(velocity.measured_s, velocity.value)
            self.cable.update(cable.value, cable.measured_s)
            if self.rigged:
                state = self.observer.reset_state(angle.value, cable.value, velocity.value)
            else:
                self.observer.reset(angle.value, velocity.value)
                state = (angle.value, velocity.value)
            self._base = (angle.measured_s, state)
            self._started = True
        else:
            if cable.new:
                self.cable.update(cable.value, cable.measured_s)
            if velocity.new:
                self.tracker.measure(velocity.measured_s, velocity.value)
        if position.new or self._position is None:
            self._position = (position.value, position.measured_s)
        length, rate = self.cable.at(t), self.cable.rate
        self._inputs.append((t, length, rate))
        if angle.new and angle.measured_s > self._base[0]:
            self._fuse(angle.value, angle.measured_s)
        self._trim()
        self.tracker.update(t)
        state = self._predict_to(t)
        drive_state = self.tracker.state_at(t)
        velocity_now = drive_state[2]
        x0, tx = self._position
        x = x0 + self.tracker.travel(tx, t) if t > tx else x0
        if self.rigged:
            model = self.observer.model(length)
            z = self.observer.state(state, length, velocity_now)
            theta, theta_rate = model.equivalent(z)
            pendulum_length = model.equivalent_length_m
            v_load = velocity_now + pendulum_length * theta_rate
            sway, amplitude = model.sway_m(z), model.amplitude_m(z)
        else:
            model = self._single_model(length)
            theta, v_load = state
            pendulum_length = length
            sway = length * math.sin(theta)
            omega = math.sqrt(self.g / length)
            amplitude = math.hypot(sway, (v_load - velocity_now) / omega)
            z = np.array([theta, (v_load - velocity_now) / (length * math.cos(theta))])
        return Estimate(t, x, velocity_now, drive_state, theta, v_load, length, rate,
                        pendulum_length, sway, amplitude, model, tuple(z),
                        self.tracker.estimate(), self.g)

    def _single_model(self, length: float) -> PendulumModel:
        key = round(length, 3)
        model = self._single.get(key)
        if model is None:
            if len(self._single) > 64:
                self._single.clear()
            model = self._single[key] = PendulumModel.build(key, g_mps2=self.g)
        return model

    # -- the sway observer on its own time base -----------------------------------------
    def _segments(self, t0: float, t1: float):
        """Yield (dt, mean trolley velocity, L, L', mean acceleration) pieces from t0 to t1."""
        inputs = self._inputs
        edges = [t0] + [ti for ti, _, _ in inputs if t0 < ti < t1] + [t1]
        for a, b in zip(edges, edges[1:]):
            if b <= a:
                continue
            length, rate = self._cable_at(0.5 * (a + b))
            accel = (self.tracker.state_at(b)[2] - self.tracker.state_at(a)[2]) / (b - a)
            yield b - a, self.tracker.travel(a, b) / (b - a), length, rate, accel

    def _cable_at(self, t: float) -> Tuple[float, float]:
        for ti, length, rate in reversed(self._inputs):
            if ti <= t:
                return length + rate * (t - ti), rate
        _, length, rate = self._inputs[0]
        return length, rate

    def _fuse(self, theta: float, t_meas: float) -> None:
        t_base, state = self._base
        length, rate = self._cable_at(t_meas)
        for dt, v_mean, seg_len, seg_rate, accel in self._segments(t_base, t_meas):
            state = self.observer.predict(state, v_mean, seg_len, seg_rate, dt, accel)
        state = self.observer.correct(state, theta, length, rate, t_meas - t_base)
        self._base = (t_meas, state)

    def _predict_to(self, t: float) -> Tuple[float, float]:
        t_base, state = self._base
        for dt, v_mean, seg_len, seg_rate, accel in self._segments(t_base, t):
            state = self.observer.predict(state, v_mean, seg_len, seg_rate, dt, accel)
        return state

    def _trim(self) -> None:
        # Keep the inputs back to the observer's base time (a late reading needs them).
        t_base = self._base[0]
        inputs = self._inputs
        while len(inputs) > 2 and inputs[1][0] <= t_base:
            inputs.pop(0)
