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
Metrics of a run, computed from the true plant state (the same from a live run or a bag).

Definitions (all from the time series; units in the names):

* **transfer_time_s** — from the first target to the moment after which the trolley
  stays within ``position_tolerance_m`` of the target, practically at rest
  (|V| <= 1 % of Vmax) and the sway amplitude stays within ``sway_tolerance_m``; NaN if
  the run never settles.
* **start_phase_s**, **cruise_phase_s**, **braking_phase_s** — time spent in each mode.
* **max_sway_m** — largest load displacement from below the trolley, ``|L sin(theta)|``
  (hook + load: ``|L1 sin(theta1) + L2 sin(theta2)|``), from the target's arrival to
  the end.
* **residual_sway_m** — sway amplitude after the stop: the largest amplitude (see
  :func:`sway_amplitude`; the pendulum's energy as a load displacement, or the sum of
  the modal amplitudes of hook + load) once the trolley is at rest for good (command 0
  and |V| <= 0.1 % of Vmax to the end; a slow drive is still stopping for a while after
  its last command); NaN if it never comes to rest.
* **position_error_m** — |trolley position - target| at the end of the run.
* **switch_count** — reversals of the command sign (+v to -v or back).
* **three_phase_time_s** — THEORY.md's time of the paper's 3-phase motion (start,
  sway-free cruise, braking), ``D/Vmax + 2.0215 tau0``: a reference, *not* a lower
  bound (a velocity-bounded motion may beat it by letting the load swing during the
  move; the true minimum rest-to-rest time is
  :func:`antisway_ros.core.rest_to_rest.minimum_time_move`); **excess_over_three_phase**
  the transfer time over it, minus 1; **zv_time_s** ``D/Vmax + pi tau0`` for comparison.
"""

from dataclasses import asdict, dataclass, field
import math
from typing import Dict, Sequence, Tuple

import numpy as np

from .params import ParamSpec

__all__ = ['RunSeries', 'Metrics', 'compute_metrics', 'sway_amplitude', 'modal_displacements',
           'true_phase_point',
           'POSITION_TOLERANCE',
           'SWAY_TOLERANCE',
           'THREE_PHASE_EXTRA', 'HALF_MOVE_TRAVEL']

#: The settling tolerances that define transfer_time_s (scenario files: ``tolerances``).
POSITION_TOLERANCE = ParamSpec('position_tolerance_m', 0.01, 'Settled: trolley within this of '
                               'the target', 'm', 0.0, 10.0, low_open=True)
SWAY_TOLERANCE = ParamSpec('sway_tolerance_m', 0.02, 'Settled: sway amplitude below this', 'm',
                           0.0, 10.0, low_open=True)
#: Extra time of the 3-phase motion over D/Vmax, in tau0 (THEORY.md Sec. 4):
#: 2 (acos(1/4) + acos(7/8) - (acos(1/4) - acos(7/8))) = 4 acos(7/8).
THREE_PHASE_EXTRA = 4.0 * math.acos(7.0 / 8.0)
#: Trolley travel of the start (and of the braking), in Vmax tau0.
HALF_MOVE_TRAVEL = math.acos(0.25) - math.acos(0.875)


@dataclass
class RunSeries:
    """
    Time series of one run, sampled at the control rate.

    Arrays share the length of ``t`` (s).  The plant arrays are the true state (m,
    m/s, rad, rad/s); ``command_mps`` is the command held from t[k] to t[k+1];
    ``mode`` holds the law's mode names; ``target_position_m`` is NaN before the first
    target.  The controller-state arrays (phase point, line, braking point) may be NaN.
    A crane with hook + load has ``rigging_length_m`` L2 > 0 and ``rigging_mass_ratio``
    m2 / m1, the rigging angle theta2 and its rate in ``rigging_angle_rad`` /
    ``rigging_rate_radps``; the sway and cable arrays are then the cable's (theta1,
    L1).  Without rigging L2 = 0 and the rigging arrays are NaN.
    """

    t: np.ndarray
    trolley_position_m: np.ndarray
    trolley_velocity_mps: np.ndarray
    sway_angle_rad: np.ndarray
    sway_rate_radps: np.ndarray
    cable_length_m: np.ndarray
    cable_rate_mps: np.ndarray
    command_mps: np.ndarray
    mode: np.ndarray
    target_position_m: np.ndarray
    g_mps2: float
    v_max_mps: float
    psi: np.ndarray = field(default=None)
    phi: np.ndarray = field(default=None)
    switch_line_phi: np.ndarray = field(default=None)
    braking_point_m: np.ndarray = field(default=None)
    rigging_angle_rad: np.ndarray = field(default=None)
    rigging_rate_radps: np.ndarray = field(default=None)
    rigging_length_m: float = 0.0
    rigging_mass_ratio: float = math.nan

    def __post_init__(self):
        n = len(self.t)
        for name in ('psi', 'phi', 'switch_line_phi', 'braking_point_m', 'rigging_angle_rad',
                     'rigging_rate_radps'):
            if getattr(self, name) is None:
                setattr(self, name, np.full(n, np.nan))
        for name, value in self.__dict__.items():
            if isinstance(value, np.ndarray) and len(value) != n:
                raise ValueError(f'RunSeries.{name} has {len(value)} samples, t has {n}')

    @property
    def has_rigging(self) -> bool:
        """Return True for a crane with hook + load (a double pendulum)."""
        return self.rigging_length_m > 0.0

    @property
    def load_displacement_m(self) -> np.ndarray:
        """Horizontal load position relative to the trolley, m."""
        d = self.cable_length_m * np.sin(self.sway_angle_rad)
        if self.has_rigging:
            d = d + self.rigging_length_m * np.sin(self.rigging_angle_rad)
        return d

    @property
    def load_position_m(self) -> np.ndarray:
        """Horizontal load position, m."""
        return self.trolley_position_m + self.load_displacement_m


def true_phase_point(series: RunSeries) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (psi, phi) of the true state: the law's phase point, computed from the plant.

    In the move frame (the direction from the trolley to the target) and in units of
    ``v_max_mps``: psi the load's horizontal velocity, phi = -theta sqrt(g L) (THEORY
    section 1), so a planned motion, which decides on no switch line, can be drawn in
    the same plane.  NaN before the first target.
    """
    target = series.target_position_m
    has_target = np.isfinite(target)
    direction = np.full(len(series.t), np.nan)
    if has_target.any():
        first = int(np.argmax(has_target))
        sign = 1.0 if target[first] >= series.trolley_position_m[first] else -1.0
        direction[has_target] = sign
    theta, length = series.sway_angle_rad, series.cable_length_m
    load_velocity = (series.trolley_velocity_mps
                     + length * series.sway_rate_radps * np.cos(theta)
                     + series.cable_rate_mps * np.sin(theta))
    psi = direction * load_velocity / series.v_max_mps
    phi = -direction * theta * np.sqrt(series.g_mps2 * length) / series.v_max_mps
    return psi, phi


def modal_displacements(series: RunSeries) -> tuple:
    """
    Return hook + load's two modes as load displacements, m: ((D1, D1'), (D2, D2'), w).

    Linearised at the present L1 (THEORY section 7): the modes' frequencies w = (w1,
    w2), rad/s, solve ``L1 L2 w^4 - (1 + mu) g (L1 + L2) w^2 + (1 + mu) g^2 = 0``
    (mu = m2 / m1), and with ``lam = w^2`` mode i has the shape ``theta1 : theta2 =
    (g - lam_i L2) : lam_i L1``, which moves the load by ``g L1`` relative to the
    trolley.  Written in those shapes, the load displacement ``L1 theta1 + L2 theta2``
    is ``D1 + D2`` with::

        D1 = (lam2 L1 theta1 - (g - lam2 L2) theta2) / (lam2 - lam1)
        D2 = ((g - lam1 L2) theta2 - lam1 L1 theta1) / (lam2 - lam1)

    and each Di swings freely at wi.  The rates Di' follow from theta1', theta2'.
    """
    g, l2, mu = series.g_mps2, series.rigging_length_m, series.rigging_mass_ratio
    l1 = series.cable_length_m
    th1, th2 = series.sway_angle_rad, series.rigging_angle_rad
    om1, om2 = series.sway_rate_radps, series.rigging_rate_radps
    b = (1.0 + mu) * g * (l1 + l2)
    root = np.sqrt(b * b - 4.0 * l1 * l2 * (1.0 + mu) * g * g)
    lam1 = 2.0 * (1.0 + mu) * g * g / (b + root)      # the smaller root, without cancellation
    lam2 = (b + root) / (2.0 * l1 * l2)
    gap = lam2 - lam1

    def d1(a1, a2):
        return (lam2 * l1 * a1 - (g - lam2 * l2) * a2) / gap

    def d2(a1, a2):
        return ((g - lam1 * l2) * a2 - lam1 * l1 * a1) / gap
    return ((d1(th1, th2), d1(om1, om2)), (d2(th1, th2), d2(om1, om2)),
            (np.sqrt(lam1), np.sqrt(lam2)))


def sway_amplitude(series: RunSeries) -> np.ndarray:
    """
    Return the sway amplitude A(t), m, as a displacement of the load from the trolley.

    Load on the cable: the pendulum's exact energy expressed as the displacement of a
    linear swing, ``sqrt(2 E) / omega``.  Hook + load: the sum of the amplitudes
    ``sqrt(Di^2 + (Di' / wi)^2)`` of the two modes of :func:`modal_displacements`
    (linearised).  The load's displacement is their sum, so this is an upper bound of
    it, reached when the two swings are in phase; a free swing of either mode alone
    reaches it every period.
    """
    length = series.cable_length_m
    if series.has_rigging:
        (a, a_rate), (b, b_rate), (w1, w2) = modal_displacements(series)
        return np.hypot(a, a_rate / w1) + np.hypot(b, b_rate / w2)
    omega = np.sqrt(series.g_mps2 / length)
    # Exact energy of the pendulum, expressed as the displacement of a linear swing.
    energy = (0.5 * (length * series.sway_rate_radps) ** 2
              + series.g_mps2 * length * (1.0 - np.cos(series.sway_angle_rad)))
    return np.sqrt(2.0 * energy) / omega


@dataclass(frozen=True)
class Metrics:
    """Run metrics; see the module docstring for the definitions."""

    distance_m: float
    transfer_time_s: float
    start_phase_s: float
    cruise_phase_s: float
    braking_phase_s: float
    max_sway_m: float
    residual_sway_m: float
    position_error_m: float
    switch_count: int
    three_phase_time_s: float
    zv_time_s: float
    excess_over_three_phase: float
    settled: bool

    def as_dict(self) -> Dict[str, float]:
        """Return the metrics as a plain dict (JSON-ready)."""
        return asdict(self)


def _mode_time(series: RunSeries, name: str) -> float:
    dt = np.diff(series.t, append=series.t[-1])
    return float(np.sum(dt[series.mode == name]))


def compute_metrics(series: RunSeries,
                    position_tolerance_m: float = POSITION_TOLERANCE.default,
                    sway_tolerance_m: float = SWAY_TOLERANCE.default) -> Metrics:
    """Compute the metrics of a run (see the module docstring)."""
    t = np.asarray(series.t, dtype=float)
    has_target = np.isfinite(series.target_position_m)
    if not has_target.any():
        raise ValueError('the run has no target: nothing to measure')
    k0 = int(np.argmax(has_target))
    t0 = t[k0]
    target = float(series.target_position_m[-1])
    x = series.trolley_position_m
    distance = abs(target - x[k0])
    amp = sway_amplitude(series)
    still = np.abs(series.trolley_velocity_mps) <= 0.01 * series.v_max_mps
    ok = (np.abs(x - target) <= position_tolerance_m) & (amp <= sway_tolerance_m) & still
    ok[:k0] = False
    # Settled from the first sample after which every sample is ok.
    bad = np.nonzero(~ok)[0]
    if len(bad) == 0:
        k_set = k0
    else:
        k_set = int(bad[-1]) + 1
    settled = k_set < len(t)
    transfer = float(t[k_set] - t0) if settled else math.nan
    at_rest = (series.command_mps == 0.0) & (
        np.abs(series.trolley_velocity_mps) <= 0.001 * series.v_max_mps)
    moving = np.nonzero(~at_rest)[0]
    k_rest = 0 if len(moving) == 0 else int(moving[-1]) + 1
    residual = float(np.max(amp[k_rest:])) if k_rest < len(t) else math.nan
    signs = np.sign(series.command_mps[series.command_mps != 0.0])
    switches = int(np.count_nonzero(np.diff(signs) != 0)) if len(signs) > 1 else 0
    tau0 = math.sqrt(series.cable_length_m[k0] / series.g_mps2)
    three_phase = distance / series.v_max_mps + THREE_PHASE_EXTRA * tau0
    return Metrics(
        distance_m=distance,
        transfer_time_s=transfer,
        start_phase_s=_mode_time(series, 'start'),
        cruise_phase_s=_mode_time(series, 'cruise'),
        braking_phase_s=_mode_time(series, 'braking'),
        max_sway_m=float(np.max(np.abs(series.load_displacement_m[k0:]))),
        residual_sway_m=residual,
        position_error_m=float(abs(x[-1] - target)),
        switch_count=switches,
        three_phase_time_s=three_phase,
        zv_time_s=distance / series.v_max_mps + math.pi * tau0,
        excess_over_three_phase=(transfer / three_phase - 1.0 if settled and three_phase > 0
                                 else math.nan),
        settled=bool(settled),
    )


def stack(rows: Sequence[dict], g_mps2: float, v_max_mps: float, *,
          rigging_length_m: float = 0.0, rigging_mass_ratio: float = math.nan) -> RunSeries:
    """
    Build a RunSeries from per-sample dicts with the RunSeries array names as keys.

    The rigging arrays are optional keys (NaN when absent).
    """
    names = ('t', 'trolley_position_m', 'trolley_velocity_mps', 'sway_angle_rad',
             'sway_rate_radps', 'cable_length_m', 'cable_rate_mps', 'command_mps', 'mode',
             'target_position_m', 'psi', 'phi', 'switch_line_phi', 'braking_point_m')
    cols = {n: np.array([r[n] for r in rows]) for n in names}
    for name in ('rigging_angle_rad', 'rigging_rate_radps'):
        cols[name] = np.array([r.get(name, math.nan) for r in rows], dtype=float)
    return RunSeries(g_mps2=g_mps2, v_max_mps=v_max_mps, rigging_length_m=rigging_length_m,
                     rigging_mass_ratio=rigging_mass_ratio, **cols)
