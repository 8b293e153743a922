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
State estimation for the law: the load velocity psi without a lagging differentiator.

The paper forms the load velocity as trolley velocity minus a differentiated angle
(Fig. 3, blocks AS, D, LVS).  A differentiator needs a filter on a noisy angle, and the
filter's lag shifts every switch.  Here the same signal comes from an observer of the
pendulum driven by the measured trolley velocity: it follows the modelled motion with
no steady lag, and its bandwidth (a multiple of the pendulum frequency) sets how much
angle noise reaches the switch decision.

Observer model (small angle, physical units)::

    theta'  = (v_load - V - L' theta) / L          v_load' = -g theta

with the measured trolley velocity V as input and the measured angle as output.
"""

import math
from typing import Tuple

__all__ = ['SwayObserver', 'CableLengthFilter']


class SwayObserver:
    """
    Luenberger observer of (sway angle rad, load velocity m/s), discretised per step.

    The poles are placed at ``bandwidth * sqrt(g/L)`` with damping 0.7 every step, so
    the observer keeps its character while the cable length changes.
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
        # Input V enters theta' as -V/L; its integral through F gives G = A^-1 (F - I) B.
        # A^-1 = [[0, -1/g], [L, -rate]] ... computed as the solution of A G = (F - I) B.
        b1 = -1.0 / length
        # (F - I) B = [(f11 - 1) b1, f21 b1];  solve [[a11, a12], [a21, 0]] G = that.
        r1, r2 = (f11 - 1.0) * b1, f21 * b1
        g1 = r2 / a21
        g2 = (r1 - a11 * g1) / a12
        return (f11, f12, f21, f22), (g1, g2)

    def update(self, theta_meas: float, v_mean: float, length: float, rate: float,
               dt: float) -> Tuple[float, float]:
        """
        Predict over dt, correct with the measured angle; return (theta rad, v_load m/s).

        ``v_mean`` is the trolley's mean velocity over the step, m/s: the speed changes
        within a sample (a drive that jumps its speed does so right after it), so the
        caller supplies the mean from its drive model rather than a sample.
        """
        if not self.initialised:
            self.reset(theta_meas, v_mean)
            return self.theta, self.v_load
        (f11, f12, f21, f22), (g1, g2) = self._transition(length, rate, dt)
        th = f11 * self.theta + f12 * self.v_load + g1 * v_mean
        vl = f21 * self.theta + f22 * self.v_load + g2 * v_mean
        if not math.isfinite(theta_meas):
            self.theta, self.v_load = th, vl
            return th, vl
        # Current-estimator gain placing the error poles of (I - K C) F.
        w = self.bandwidth * math.sqrt(self.g / length)
        zeta = self.DAMPING
        mag = math.exp(-zeta * w * dt)
        ang = w * math.sqrt(1.0 - zeta * zeta) * dt
        trace_d, det_d = 2.0 * mag * math.cos(ang), mag * mag
        det_f = f11 * f22 - f12 * f21
        k1 = 1.0 - det_d / det_f
        k2 = (f11 * (1.0 - k1) + f22 - trace_d) / f12
        innov = theta_meas - th
        self.theta, self.v_load = th + k1 * innov, vl + k2 * innov
        return self.theta, self.v_load

    def predict_only(self, v_mean: float, length: float, rate: float, dt: float):
        """Dead-reckon over dt when the angle sample is missing."""
        return self.update(math.nan, v_mean, length, rate, dt)


class CableLengthFilter:
    """
    Alpha-beta tracker of the cable length (m) and hoisting speed (m/s).

    The suspension-length sensor is noisy and the law needs dL/dt for the observer;
    a tracker with a fixed time constant gives both without a differentiator's noise.
    """

    def __init__(self, time_constant_s: float = 0.1):
        self.tc = time_constant_s
        self.length = math.nan
        self.rate = 0.0

    def update(self, measured_m: float, dt: float) -> Tuple[float, float]:
        """Fold one reading in; return (L m, dL/dt m/s)."""
        if math.isnan(self.length):
            self.length, self.rate = measured_m, 0.0
            return self.length, self.rate
        pred = self.length + self.rate * dt
        # Critically damped second-order tracker with natural frequency 1/tc.
        w = 1.0 / self.tc
        alpha = min(1.0, 2.0 * w * dt)
        beta = min(1.0, (w * dt) ** 2)
        err = measured_m - pred
        self.length = pred + alpha * err
        self.rate = self.rate + beta * err / dt
        return self.length, self.rate
