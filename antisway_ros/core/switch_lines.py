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
Switch lines in the phase plane (psi, phi) and the relay that reads them.

The relay law of the paper (Sec. 2): the drive runs at ``+v_level`` when the phase
point is on or under the switch line (``phi_f(psi) - phi >= 0``), else at ``-v_level``.

Exact lines (THEORY.md Sec. 4)
------------------------------
Minimum-time control of ``psi' = phi, phi' = u - psi``, ``|u| <= 1`` is bang-bang with
arcs of at most half a period.  Integrating back from the target along the last arc and
reflecting alternately about the circle centres (+1, 0) and (-1, 0) gives a chain of
semicircles of radius ``H`` whose joints are spaced ``2 H`` apart on the psi axis:

* braking (target (0, 0)): ``H = 1``; upper semicircles centred at psi = -1, -3, ...
  for psi <= 0, lower ones centred at psi = 1, 3, ... for psi >= 0;
* start (target (1, 0)): ``H = 2``; upper semicircles centred at psi = -1, -5, ... for
  psi <= 1, lower ones centred at psi = 3, 7, ... for psi >= 1.

A line may be drawn with a radius ``R >= H`` on the same centres: the drive-aware
braking line of :mod:`antisway_ros.core.planner` is such a line (its last arcs end
slightly off the axis because the drive's final stop takes less time than a reversal).

Piecewise-linear lines (the paper's implementation, Sec. 1, Fig. 2)
------------------------------------------------------------------
``phi_f = clip(-k (psi - psi_T), -R, R)``: horizontal parts at ``|phi| = R`` (2 for the
start, 1 for braking; in physical units ``|L theta| = 2 Vmax sqrt(L/g)`` and
``Vmax sqrt(L/g)``) and an inclined central part through the target.  The central slope
``k`` is chosen so that the line passes through the exact line's switch point of the
nominal manoeuvre (start from rest, braking from cruise): those two manoeuvres are then
exactly time-optimal, and the line errs only away from them (BENCHMARKS.md measures how
much).  The nominal switch points are (3/4, sqrt(15)/4) for the start, so
``k = sqrt(15)``, and (3/4, -sqrt(15)/4) for braking, so ``k = sqrt(15)/3``.
"""

from dataclasses import dataclass
import math

import numpy as np

from .errors import ParameterError

__all__ = ['LINE_KINDS', 'MODES', 'SwitchLine', 'nominal_switch_point']

LINE_KINDS = ('exact', 'piecewise_linear')
MODES = ('start', 'braking')

# Target psi and joint half-spacing H of each mode's exact chain (THEORY.md Sec. 4).
_GEOMETRY = {'start': (1.0, 2.0), 'braking': (0.0, 1.0)}


def nominal_switch_point(mode: str, radius: float = None) -> tuple:
    """
    Return the switch point (psi, phi) of the nominal manoeuvre on the exact line.

    Start: from rest (0, 0) the u = +1 circle about (1, 0) meets the last arc (circle of
    radius R about (-1, 0)).  Braking: from cruise (1, 0) the u = -1 circle about (-1, 0)
    (radius 2) meets the last arc (circle of radius R about (1, 0)).  Both are the
    intersection of a circle of radius 1 or 2 with one of radius R, centres 2 apart.
    """
    psi_t, half = _mode_geometry(mode)
    r = half if radius is None else radius
    if mode == 'start':
        # |z - 1| = 1 and |z + 1| = r  ->  4 psi = r^2 - 1 ... solved for psi.
        psi = (r * r - 1.0) / 4.0
        phi = math.sqrt(max(0.0, 1.0 - (psi - 1.0) ** 2))
        return psi, phi
    psi = 1.0 - r * r / 4.0
    phi = -math.sqrt(max(0.0, 4.0 - (psi + 1.0) ** 2))
    return psi, phi


def _mode_geometry(mode: str):
    try:
        return _GEOMETRY[mode]
    except KeyError:
        raise ParameterError(f'switch-line mode must be one of {", ".join(MODES)}, '
                             f'got {mode!r}') from None


@dataclass(frozen=True)
class SwitchLine:
    """
    One switch line of a kind ('exact', 'piecewise_linear') for a mode.

    ``mode`` is 'start' or 'braking'; ``radius`` defaults to the ideal H of the mode.

    Phase-plane units (dimensionless).  Evaluate with :meth:`phi_f`, decide with
    :meth:`relay`.
    """

    kind: str
    mode: str
    radius: float = math.nan

    def __post_init__(self):
        if self.kind not in LINE_KINDS:
            raise ParameterError(f'switch_line must be one of {", ".join(LINE_KINDS)}, '
                                 f'got {self.kind!r}')
        psi_t, half = _mode_geometry(self.mode)
        r = half if math.isnan(self.radius) else float(self.radius)
        if not (math.isfinite(r) and half <= r <= 2.0 * half):
            raise ParameterError(f'switch-line radius must be in [{half:g}, {2 * half:g}] for '
                                 f'{self.mode}, got {self.radius!r}')
        object.__setattr__(self, 'radius', r)
        psi_s, phi_s = nominal_switch_point(self.mode, r)
        object.__setattr__(self, '_slope', -phi_s / (psi_s - psi_t))

    @property
    def target(self) -> tuple:
        """Target point (psi, phi) of the mode."""
        return (_GEOMETRY[self.mode][0], 0.0)

    @property
    def slope(self) -> float:
        """Central slope k of the piecewise-linear line (through the nominal switch point)."""
        return self._slope

    def phi_f(self, psi):
        """Return the line's ordinate phi_f at psi (scalar or array, dimensionless)."""
        psi_t, half = _GEOMETRY[self.mode]
        p = np.asarray(psi, dtype=float)
        if self.kind == 'piecewise_linear':
            out = np.clip(-self._slope * (p - psi_t), -self.radius, self.radius)
        else:
            # Distance past the nearest joint to the target side, folded into one
            # semicircle: joints every 2H from the target, centres half way between.
            d = p - psi_t
            s = np.mod(np.abs(d), 2.0 * half) - half
            mag = np.sqrt(np.maximum(self.radius ** 2 - s * s, 0.0))
            out = np.where(d <= 0.0, mag, -mag)
        return float(out) if np.ndim(out) == 0 else out

    def relay(self, psi: float, phi: float) -> float:
        """Return +1.0 on or under the line, -1.0 above it (the paper's comparator)."""
        return 1.0 if self.phi_f(psi) - phi >= 0.0 else -1.0
