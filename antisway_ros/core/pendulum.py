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
The pendulum the law controls: a load on the cable, or a hook with the load rigged below it.

A crane that carries its load on slings below a hook is a double pendulum (THEORY.md
Sec. 7).  Its slow mode is what the paper's phase plane describes, with the frequency
``omega_1`` of the hook and load together: the law plans for a single pendulum of the
*equivalent length* ``L_eq = g / omega_1^2``, whose angle and input gain are those of the
slow mode.  The fast mode is left to the terminal regulator, which sees both.

Linear model (small angles, the cable angle theta1 measured; state ``z = (theta1,
theta2, theta1', theta2')``, or ``(theta, theta')`` without rigging)::

    z' = A z + b x''              the load's displacement s = sway_row . z

In modal coordinates ``z = Phi eta`` every mode obeys ``eta_i'' + omega_i^2 eta_i =
-beta_i x''`` and moves the load by ``c_i eta_i``; ``gamma_i = c_i beta_i`` is its gain
(1 for a single pendulum, 1.02-1.19 for the slow mode of the riggings of the
benchmark).  Units: m, s, rad.
"""

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np

from .rest_to_rest import hook_and_load, PendulumBlock, single_pendulum

__all__ = ['PendulumModel']


@dataclass(frozen=True)
class PendulumModel:
    """
    The linear pendulum for a cable length, with or without a rigged load.

    Build it with :meth:`build`.  Attributes: ``block`` (the linear model, as the
    minimum-time planner takes it), ``omegas`` (the modes' frequencies, rad/s, slow
    first), ``equivalent_length_m`` (``g / omega_1^2``).
    """

    block: PendulumBlock
    cable_length_m: float
    rigging_length_m: float
    g_mps2: float
    omegas: Tuple[float, ...]
    shapes: np.ndarray           # Phi, columns: the modes' position shapes
    gains: Tuple[float, ...]     # beta_i
    loads: Tuple[float, ...]     # c_i
    equivalent_length_m: float
    mass_ratio: float = 1.0      # load mass / hook mass (a rigged load only)

    @classmethod
    def build(cls, cable_length_m: float, rigging_length_m: float = 0.0,
              mass_ratio: float = 1.0, g_mps2: float = 9.80665) -> 'PendulumModel':
        """Return the model of a cable of ``cable_length_m`` (and a rigging, if > 0)."""
        if rigging_length_m > 0.0:
            block = hook_and_load(cable_length_m, rigging_length_m, mass_ratio, g_mps2)
        else:
            block = single_pendulum(cable_length_m, g_mps2)
        n = len(block.b_vector) // 2
        # Position part: q'' = -W q + f x'': the modes diagonalise W.
        w = -block.a_matrix[n:, :n]
        f = block.b_vector[n:]
        w2, shapes = np.linalg.eig(w)
        order = np.argsort(w2.real)
        w2, shapes = w2.real[order], shapes.real[:, order]
        gains = -np.linalg.solve(shapes, f)
        loads = block.sway_row[:n] @ shapes
        omegas = tuple(float(math.sqrt(v)) for v in w2)
        return cls(block, cable_length_m, rigging_length_m, g_mps2, omegas, shapes,
                   tuple(float(v) for v in gains), tuple(float(v) for v in loads),
                   g_mps2 / omegas[0] ** 2, mass_ratio if rigging_length_m > 0.0 else 1.0)

    @property
    def rigged(self) -> bool:
        """Return True for a hook with a rigged load (two modes)."""
        return len(self.omegas) > 1

    @property
    def slow_gain(self) -> float:
        """Return gamma_1, the slow mode's gain from trolley acceleration to the load."""
        return self.gains[0] * self.loads[0]

    def modal(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the modal coordinates (eta, eta') of a state z."""
        n = len(self.omegas)
        eta = np.linalg.solve(self.shapes, z[:n])
        rate = np.linalg.solve(self.shapes, z[n:])
        return eta, rate

    def equivalent(self, z: np.ndarray) -> Tuple[float, float]:
        """
        Return (theta rad, theta' rad/s) of the slow mode as a unit-gain single pendulum.

        Of length ``equivalent_length_m``: the pendulum the phase plane plans for.
        """
        eta, rate = self.modal(z)
        scale = self.loads[0] / (self.slow_gain * self.equivalent_length_m)
        return float(eta[0] * scale), float(rate[0] * scale)

    def sway_m(self, z: np.ndarray) -> float:
        """Return the load's displacement from the point below the trolley, m."""
        return float(self.block.sway_row @ z)

    def sway_rate_mps(self, z: np.ndarray) -> float:
        """Return the rate of that displacement, m/s."""
        return float(self.block.sway_rate_row @ z)

    def amplitude_m(self, z: np.ndarray) -> float:
        """Return the sway amplitude of the load, m: the sum of the modes' (a bound of |s|)."""
        eta, rate = self.modal(z)
        return float(sum(abs(c) * math.hypot(e, r / w)
                         for c, e, r, w in zip(self.loads, eta, rate, self.omegas)))
