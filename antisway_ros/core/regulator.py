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
The terminal regulator: bounded state feedback that brings the load in when a plan missed.

A time-optimal plan that misses its target (a drive or a pendulum unlike the model) is
not repeated open loop: the load is brought in by a linear state feedback, saturated at
the regulator's speed, with no give-up.

Design (LQR).  The states are the trolley's position error ``e`` (m), its velocity
``V`` (a first-order lag ``T`` behind the command ``c``) and the pendulum's state ``z``
(:class:`~antisway_ros.core.pendulum.PendulumModel`: one mode, or both of a hook with a
rigged load)::

    e' = V,    V' = (c - V) / T,    z' = A z + b V'

The cost weighs the load's position error ``e + s`` (s the load's displacement below
the trolley), the load's velocity ``V + s'``, the sway ``s`` and the command, each made
dimensionless with the slow mode's frequency ``omega`` (lengths in ``1 / omega``
velocity units): ``J = int q_l (omega (e + s))^2 + q_v (V + s')^2 + q_s (omega s)^2 +
r c^2``.  For a single pendulum only ``omega T`` enters, so the gains are the same at
every cable length in these units: one design scheduled on the length by construction,
and every closed loop of the family is stable with the LQR's margins (gain margin
infinite, phase margin 60 degrees).  The lag in the design is at least two control
periods, what sampling adds.  The command saturates at ``limit_mps``, chosen below what
the drive's acceleration and jerk limits can follow at the pendulum's frequency, so the
drive's own limits do not turn the loop into a relay.  Units: m, s.
"""

import math
from typing import Dict, Tuple

import numpy as np
from scipy.linalg import solve_continuous_are

from .pendulum import PendulumModel

__all__ = ['TerminalRegulator', 'regulator_gains', 'WEIGHTS', 'MIN_LAG_S', 'FAST_MODE_WEIGHT']

#: LQR weights (q_l, q_v, q_s, r): measured to damp every closed loop of the family to
#: at least 0.6 for drive lags to 0.3 s (0.4 at a 1 s lag on a 2 m cable), with the
#: slowest pole near half the pendulum frequency (test/test_regulator.py).
WEIGHTS = (2.0, 4.0, 4.0, 0.5)
#: Shortest lag the design assumes, s: the sampling's own delay.
MIN_LAG_S = 0.02
#: Weight of each faster mode's energy (a hook with a rigged load), in the load's
#: displacement: with only the load's sway weighed, the hook's quick swing keeps a
#: damping of 0.005-0.10 (measured over the riggings 0.5-3 m, mass ratios 1-10); this
#: weight gives 0.008-0.18 with the same gains (100 gave 0.05-0.4, but with gains up to
#: twice as high its commands followed the estimate's noise and swung the hook).
FAST_MODE_WEIGHT = 4.0

#: Spacing of the cable lengths the gains are solved for, in log(length): 1 %.  A
#: Riccati solve costs a millisecond or more; hoisting through the regulation would
#: need one every control step, and the gains change little over 1 % of length.
LENGTH_GRID = 0.01

_GAINS: Dict[Tuple, np.ndarray] = {}


def regulator_gains(model: PendulumModel, lag_s: float) -> np.ndarray:
    """
    Return the LQR gains k over (e, V, z) for a pendulum model and a drive lag (s).

    The command is ``c = -k . (e, V, z)``.  Solved for the nearest cable length of a
    1 % grid (:data:`LENGTH_GRID`; the state z means the same at any length) and the
    lag to 1 ms, and cached.
    """
    lag = max(round(lag_s, 3), MIN_LAG_S)
    grid = round(math.log(model.cable_length_m) / LENGTH_GRID)
    key = (grid, model.rigging_length_m, model.mass_ratio, model.g_mps2, lag)
    gains = _GAINS.get(key)
    if gains is not None:
        return gains
    model = PendulumModel.build(math.exp(grid * LENGTH_GRID), model.rigging_length_m,
                                model.mass_ratio, model.g_mps2)
    block = model.block
    n = len(block.b_vector)
    omega = model.omegas[0]
    a = np.zeros((n + 2, n + 2))
    b = np.zeros(n + 2)
    a[0, 1] = 1.0
    a[1, 1] = -1.0 / lag
    b[1] = 1.0 / lag
    a[2:, 2:] = block.a_matrix
    a[2:, 1] = -block.b_vector / lag     # z' = A z + b V', V' = (c - V) / T
    b[2:] = block.b_vector / lag
    sway = np.concatenate([[0.0, 0.0], block.sway_row])
    sway_rate = np.concatenate([[0.0, 0.0], block.sway_rate_row])
    error = np.zeros(n + 2)
    error[0] = 1.0
    speed = np.zeros(n + 2)
    speed[1] = 1.0
    q_l, q_v, q_s, r = WEIGHTS
    rows = [omega * (error + sway), speed + sway_rate, omega * sway]
    weights = [q_l, q_v, q_s]
    k = n // 2
    modal = np.linalg.inv(model.shapes)   # eta = modal @ angles (and the same for rates)
    for i in range(1, k):
        position = np.zeros(n + 2)
        position[2:2 + k] = modal[i] * model.loads[i] * model.omegas[i]
        rate = np.zeros(n + 2)
        rate[2 + k:] = modal[i] * model.loads[i]
        rows += [position, rate]
        weights += [FAST_MODE_WEIGHT, FAST_MODE_WEIGHT]
    rows = np.array(rows)
    q = rows.T @ np.diag(weights) @ rows + 1e-9 * np.eye(n + 2)
    p = solve_continuous_are(a, b[:, None], q, np.array([[r]]))
    gains = (b @ p) / r
    if len(_GAINS) > 256:
        _GAINS.clear()
    _GAINS[key] = gains
    return gains


class TerminalRegulator:
    """
    The regulator for one crane configuration (see the module docstring).

    Parameters
    ----------
    g_mps2 : float
        Gravity.
    v_max_mps : float
        The law's velocity level; the regulator never commands more.

    """

    def __init__(self, g_mps2: float, v_max_mps: float):
        self.g = g_mps2
        self.v_max = v_max_mps

    def limit_mps(self, omega_radps: float, accel_mps2: float, jerk_mps3: float) -> float:
        """
        Return the regulator's speed limit, m/s.

        At the pendulum's frequency a command of amplitude A changes at A omega: half the
        drive's acceleration limit keeps its ramp linear.  An S-curve takes
        ``2 sqrt(2 A / j)`` to swing the speed by 2 A, a delay that grows with the swing
        and can turn a loop through it unstable: A is kept to where that takes at most
        tau0 / 4, ``A <= j tau0^2 / 128``.
        """
        omega = omega_radps
        return min(self.v_max, 0.5 * accel_mps2 / omega, jerk_mps3 / (128.0 * omega ** 2))

    def command(self, error_m: float, velocity_mps: float, model: PendulumModel,
                pendulum_state, lag_s: float, limit_mps: float) -> float:
        """
        Return the velocity command, m/s, for the state now.

        ``error_m`` is trolley position minus target; ``pendulum_state`` the model's
        state (angles rad, rates rad/s).
        """
        k = regulator_gains(model, lag_s)
        # A position error the limit cannot take in one swing is cut to what uses half
        # the limit: the sway terms keep the other half, so a load far from the target
        # is still damped while the trolley creeps toward it (a saturated sum would
        # hold one speed and leave the sway alone).
        if k[0] != 0.0:
            reach = 0.5 * limit_mps / abs(float(k[0]))
            error_m = min(max(error_m, -reach), reach)
        state = np.concatenate([[error_m, velocity_mps], np.asarray(pendulum_state)])
        mu = -float(k @ state)
        return min(max(mu, -limit_mps), limit_mps)
