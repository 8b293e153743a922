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
The ideal relay in the dimensionless phase plane: the paper's law on the linear model.

This is the textbook system of THEORY.md Sec. 2 (``psi' = phi, phi' = u - psi``, ideal
drive, continuous time) with the relay of a switch line.  It is used to check the
lines' optimality (against :mod:`antisway_ros.core.minimum_time`, an independent
method) and to benchmark the piecewise-linear lines.  Integration is exact: with u
constant over a step the phase point rotates rigidly about (u, 0).
"""

import cmath
from dataclasses import dataclass
import math

from .errors import ParameterError
from .switch_lines import SwitchLine

__all__ = ['RelayRun', 'relay_transfer']


@dataclass(frozen=True)
class RelayRun:
    """Result of a relay run: time to the target (tau0; NaN if not reached) and switches."""

    time: float
    switches: int
    reached: bool


def relay_transfer(line: SwitchLine, psi0: float, phi0: float, *, step: float = 1e-4,
                   tolerance: float = 1e-3, max_time: float = 50.0) -> RelayRun:
    """
    Run the relay of ``line`` from (psi0, phi0) until the phase point reaches the target.

    Time in tau0.  The target is the line's (start: (1, 0), braking: (0, 0)); it counts as
    reached within ``tolerance`` (phase-plane radius).  A relay that slides along a
    line that is not a trajectory chatters at the step; that is the behaviour measured.
    """
    for name, value in (('psi0', psi0), ('phi0', phi0), ('step', step),
                        ('tolerance', tolerance), ('max_time', max_time)):
        if not math.isfinite(value):
            raise ParameterError(f'{name} must be finite, got {value!r}')
    if step <= 0 or tolerance <= 0 or max_time <= 0:
        raise ParameterError('step, tolerance and max_time must be > 0')
    target = complex(*line.target)
    z = complex(psi0, phi0)
    rot = cmath.exp(-1j * step)
    u = line.relay(z.real, z.imag)
    switches, t = 0, 0.0
    n = int(math.ceil(max_time / step))
    for _ in range(n):
        if abs(z - target) <= tolerance:
            return RelayRun(t, switches, True)
        v = line.relay(z.real, z.imag)
        if v != u:
            switches += 1
            u = v
        z = u + (z - u) * rot
        t += step
    return RelayRun(math.nan, switches, False)
