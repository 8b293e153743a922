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
The paper's law as published (``drive_compensation: false``), kept for comparison.

The ideal relay on the measured phase point, as if the drive followed the command
instantly; the braking point computed in advance assuming no sway at it (THEORY.md
Sec. 4: ``x_f = x_target - 0.8128 Vmax tau0``); a dead zone around the end point.  On a
real drive the relay limit-cycles around the switch line (BENCHMARKS.md measures it):
that is the result this class exists to show.
"""

import math

from .planner import PhasePlane, PhaseState
from .switch_lines import SwitchLine
from .three_phase import Decision, Move, ThreePhase

__all__ = ['PaperRelay']


class PaperRelay(ThreePhase):
    """The paper's relay: same interface as :class:`ThreePhase`, no drive model."""

    def phase_state(self, move: Move, plane: PhasePlane, est, held_mps: float,
                    pendulum_length_m=None) -> PhaseState:
        """Return the measured phase point as an ideal drive's state (no equivalent state)."""
        s, v = move.direction, move.level_mps
        length = est.pendulum_length_m if pendulum_length_m is None else pendulum_length_m
        psi = s * est.load_velocity_mps / v
        phi = -s * est.theta_rad * math.sqrt(self.config.g_mps2 * length) / v
        level = s * held_mps / v
        return PhaseState(complex(psi - level, phi), level, (level, 0.0, level))

    def prepare(self, est) -> None:
        """Solve nothing ahead: the paper's relay plans nothing."""

    def decision_point(self, st: PhaseState, plane: PhasePlane) -> complex:
        """Return the measured phase point."""
        return st.point

    def line(self, mode: str, plane: PhasePlane):
        """Return the ideal switch line of a mode."""
        return SwitchLine(self.config.switch_line, mode)

    def braking_travel(self, move: Move, st: PhaseState, plane: PhasePlane) -> float:
        """Return the braking distance computed in advance, no sway assumed (v_level tau0)."""
        return math.acos(0.25) - math.acos(0.875)

    def velocity_level(self, distance_m: float, est) -> float:
        """Return Vmax, or the level at which the ideal start and braking just fit."""
        tau0 = math.sqrt(est.pendulum_length_m / self.config.g_mps2)
        need = 2.0 * (math.acos(0.25) - math.acos(0.875)) * tau0
        return min(self.config.v_max_mps, distance_m / need)

    def decide_start(self, move: Move, st: PhaseState, plane: PhasePlane,
                     step: float) -> Decision:
        """Within the cruise tolerance of (1, 0), on whichever arc, the start is over."""
        if abs(st.point - 1.0) <= self.config.cruise_tolerance:
            return Decision(1.0, 0.0, landed=True)
        line = self.line('start', plane)
        return Decision(line.relay(st.point.real, st.point.imag), 0.0,
                        line_phi=line.phi_f(st.point.real))

    def decide_braking(self, move: Move, st: PhaseState, plane: PhasePlane,
                       step: float) -> Decision:
        """Stop the drive once the load is nearly at rest: the paper's dead zone."""
        radius = max(self.config.dead_zone_sway_m / (move.level_mps * plane.tau0_s),
                     1.5 * step)
        if st.level != 0.0 and abs(st.point) <= radius:
            return Decision(0.0, 0.0, landed=True)
        line = self.line('braking', plane)
        return Decision(line.relay(st.point.real, st.point.imag), 0.0,
                        line_phi=line.phi_f(st.point.real))
