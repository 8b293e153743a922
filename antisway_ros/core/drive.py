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
The trolley drive: a ramp generator (acceleration limit) followed by a first-order lag.

A real drive cannot jump its speed.  The velocity command ``c`` passes through the
drive's ramp generator, whose output ``r`` moves toward ``c`` at the acceleration
limit ``a``, and the speed loop follows ``r`` with a first-order lag ``T``::

    dr/dt = a sign(c - r)  until r = c,        T dV/dt = r - V      (V = r if T = 0)

The functions here are unit-agnostic (velocity, time and acceleration in any one
consistent set): the simulator calls them in m, s; the control law calls them in the
phase-plane units of :mod:`antisway_ros.core.model` (velocity level, tau0).
"""

from dataclasses import dataclass
import math
from typing import List, Tuple

from .params import check_value, ParamSpec

__all__ = ['DRIVE_PARAMETERS', 'DriveModel', 'ramp_pieces', 'hold', 'hold_deficit',
           'hold_response']


DRIVE_PARAMETERS = (
    ParamSpec('lag_s', 0.05, 'Speed-loop time constant', 's', 0.0, 2.0),
    ParamSpec('accel_limit_mps2', 3.0, 'Ramp-generator acceleration limit (.inf = ideal)',
              'm/s^2', 0.0, 1.0e6, low_open=True, allow_inf=True),
    ParamSpec('velocity_limit_mps', 5.0, 'Largest speed the drive accepts', 'm/s', 0.0, 100.0,
              low_open=True, allow_inf=True),
)


@dataclass(frozen=True)
class DriveModel:
    """
    Drive parameters.

    Attributes
    ----------
    lag_s : float
        Time constant of the speed loop, s (>= 0; 0 = follows the ramp exactly).
    accel_limit_mps2 : float
        Acceleration limit of the ramp generator, m/s^2 (> 0; ``math.inf`` = ideal).
    velocity_limit_mps : float
        Largest speed the drive accepts, m/s (> 0); commands beyond it are clamped.

    """

    lag_s: float = 0.05
    accel_limit_mps2: float = 3.0
    velocity_limit_mps: float = 5.0

    def __post_init__(self):
        for spec in DRIVE_PARAMETERS:
            object.__setattr__(self, spec.name, check_value(spec, getattr(self, spec.name),
                                                            where='drive.'))

    @property
    def ideal(self) -> bool:
        """Return True for a drive that follows the command instantly."""
        return self.lag_s == 0.0 and math.isinf(self.accel_limit_mps2)

    def scaled(self, time_unit: float, velocity_unit: float) -> Tuple[float, float]:
        """Return (acceleration limit, lag) in units of ``velocity_unit / time_unit``."""
        return (self.accel_limit_mps2 * time_unit / velocity_unit, self.lag_s / time_unit)


def ramp_pieces(accel: float, ref: float, command: float,
                duration: float) -> List[Tuple[float, float]]:
    """
    Split ``duration`` into pieces of constant ramp rate.

    Returns [(piece duration, dr/dt), ...] (one or two pieces): the ramp moves ``ref``
    toward ``command`` at ``accel`` and stops there.  The simulator integrates each
    piece separately, so its integrator never steps across the kink.
    """
    gap = command - ref
    if gap == 0.0 or duration <= 0.0:
        return [(duration, 0.0)]
    if math.isinf(accel):
        return [(duration, 0.0)]
    t_reach = abs(gap) / accel
    rate = math.copysign(accel, gap)
    if t_reach >= duration:
        return [(duration, rate)]
    return [(t_reach, rate), (duration - t_reach, 0.0)]


def hold(accel: float, lag: float, ref: float, vel: float, command: float,
         duration: float) -> Tuple[float, float]:
    """
    Return (ref, vel) after holding ``command`` for ``duration`` (exact, closed form).

    An infinite ``accel`` makes the ramp generator jump to the command.
    """
    if math.isinf(accel):
        ref = command
    pieces = ramp_pieces(accel, ref, command, duration)
    for dt, rate in pieces:
        r_end = ref + rate * dt
        if lag == 0.0:
            vel = r_end
        else:
            # Exact solution of T v' = r0 + k s - v over the piece.
            decay = math.exp(-dt / lag)
            vel = r_end - rate * lag + (vel - ref + rate * lag) * decay
        ref = r_end
    if len(pieces) == 2:
        ref = command  # the ramp reached the command; drop the rounding residue
    return ref, vel


def hold_deficit(accel: float, lag: float, ref: float, vel: float, command: float) -> float:
    """
    Return the integral of (command - V) from now on, holding ``command`` forever.

    This is the travel the trolley still owes the command, in velocity x time units:
    the ramp's triangle plus the lag's ``T (command - V)``.
    """
    gap = command - ref
    ramp = 0.0 if math.isinf(accel) else gap * abs(gap) / (2.0 * accel)
    return ramp + lag * (command - vel)


def hold_response(accel: float, lag: float, ref: float, vel: float, command: float) -> complex:
    """
    Return I = integral of dV/dt exp(j s) ds over the future, holding ``command``.

    Time in units of the pendulum's time unit tau0 (the oscillator has unit
    frequency).  In the phase plane, the state relative to the circle centre,
    ``Z = (psi - u) + j phi``, rotates as ``Z(t) = exp(-j t) (Z(0) - I(t))``;
    once the drive has settled at ``command`` the phase point is the one an ideal drive
    would give from the *equivalent state* ``command + Z(0) - I``.  Closed form (the
    Laplace transform of dV/dt at s = -j)::

        I = [(r - V) + (c - r) g(tau_r)] / (1 - j T),   g(tau) = j (1 - e^{j tau}) / tau

    with ``tau_r = |c - r| / a`` the remaining ramp time (``g(0) = 1``).
    """
    gap = command - ref
    tau_r = 0.0 if math.isinf(accel) else abs(gap) / accel
    if tau_r < 1e-9:
        g = 1.0 + 0.5j * tau_r
    else:
        g = 1j * (1.0 - complex(math.cos(tau_r), math.sin(tau_r))) / tau_r
    return ((ref - vel) + gap * g) / complex(1.0, -lag)
