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
Controller configuration: the parameter table and the validated snapshot built from it.

The ROS controller node declares exactly these parameters (same names, defaults,
ranges and descriptions).
"""

from dataclasses import asdict, dataclass, replace
import math
from typing import Any, Mapping

from .errors import ParameterError
from .params import check_mapping, ParamSpec

__all__ = ['CONTROLLER_PARAMETERS', 'ControllerConfig', 'STRATEGIES', 'SWITCH_LINE_KINDS']

SWITCH_LINE_KINDS = ('exact', 'piecewise_linear')
#: Motion strategies: the paper's three phases, or the planned minimum-time motion.
STRATEGIES = ('three_phase', 'minimum_time')

CONTROLLER_PARAMETERS = (
    ParamSpec('v_max_mps', 1.0, 'Velocity level Vmax of the trolley drive; the command is '
              '+-Vmax or 0 (a short move uses a lower level; with subsample_switching a '
              'switching sample carries one intermediate set-point)', 'm/s', 0.0, 10.0,
              low_open=True),
    ParamSpec('g_mps2', 9.80665, 'Gravity', 'm/s^2', 0.0, 30.0, low_open=True),
    ParamSpec('switch_line', 'exact', 'Switch lines: exact semicircle chains or the '
              "paper's piecewise-linear approximation", choices=SWITCH_LINE_KINDS),
    ParamSpec('drive_compensation', True, "Predict the drive's ramp and lag (lines computed "
              "for the drive); false = the paper's ideal relay"),
    ParamSpec('drive_lag_s', 0.05, 'Time constant of the drive speed loop (used by the '
              'compensation)', 's', 0.0, 2.0),
    ParamSpec('drive_accel_limit_mps2', 3.0, "Acceleration limit of the drive's ramp "
              'generator (used by the compensation)', 'm/s^2', 0.0, 1.0e6, low_open=True),
    ParamSpec('subsample_switching', True, 'Time each switch inside its sample with one '
              'intermediate set-point (else switches fall on the nearest sample)'),
    ParamSpec('rail_min_m', 0.0, 'Lowest reachable trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('rail_max_m', 100.0, 'Highest reachable trolley position', 'm', -1.0e4, 1.0e4),
    ParamSpec('cable_min_m', 0.5, 'Shortest plausible cable length; shorter readings are '
              'rejected', 'm', 0.0, 1000.0, low_open=True),
    ParamSpec('cable_max_m', 50.0, 'Longest plausible cable length; longer readings are '
              'rejected', 'm', 0.0, 1000.0, low_open=True),
    ParamSpec('cruise_tolerance', 0.03, 'Phase-plane radius around (1, 0) at which the start '
              'latches into cruise (motion without oscillation)', '', 0.0, 0.5),
    ParamSpec('dead_zone_position_m', 0.005, 'Dead zone at the end point: a target this '
              'close needs no move; a trolley settled more than twice this far from the '
              'target makes a correcting move', 'm', 0.0, 1.0),
    ParamSpec('dead_zone_sway_m', 0.01, "Dead zone at the end point of the paper's relay "
              '(drive_compensation false): braking stops the drive once the load is this '
              'close to rest (sway amplitude)', 'm', 0.0, 1.0),
    ParamSpec('observer_bandwidth', 2.0, 'Sway observer poles as a multiple of the '
              "pendulum's natural frequency sqrt(g/L)", '', 0.2, 20.0),
    ParamSpec('drive_jerk_limit_mps3', math.inf, "Jerk limit of the drive's ramp generator "
              '(S-curve drives; .inf = linear ramp)', 'm/s^3', 0.0, 1.0e6, low_open=True,
              allow_inf=True),
    ParamSpec('drive_identification', True, 'Identify the drive (acceleration, jerk, lag) '
              'online from commanded against measured velocity, starting from the drive_* '
              'values; false = plan with the drive_* values as they are'),
    ParamSpec('measurement_timeout_s', 0.2, 'A measurement with no accepted reading for '
              'this long (or for 3 of its own periods, if longer), beyond its latency, is a '
              'fault: the drive is stopped', 's', 0.0, 10.0, low_open=True, runtime=False),
    ParamSpec('angle_latency_s', 0.0, 'Latency of the sway-angle readings (subtracted from '
              'their stamps; 0 when the sensor stamps its readings)', 's', 0.0, 1.0),
    ParamSpec('latency_identification', True, 'Identify latencies of the angle and the '
              'position readings beyond angle_latency_s / position_latency_s from the first '
              "move (the angle against the pendulum's known answer to the trolley's "
              'motion, the position against the integrated speed); false = trust the '
              'configured latencies'),
    ParamSpec('velocity_latency_s', 0.0, 'Latency of the trolley-velocity readings', 's',
              0.0, 1.0),
    ParamSpec('position_latency_s', 0.0, 'Latency of the trolley-position readings', 's',
              0.0, 1.0),
    ParamSpec('cable_latency_s', 0.0, 'Latency of the cable-length readings', 's', 0.0, 1.0),
    ParamSpec('max_sway_angle_rad', 0.6, 'Largest plausible sway angle; a reading beyond it '
              'is rejected', 'rad', 0.0, 1.5, low_open=True),
    ParamSpec('position_margin_m', 0.5, 'Plausible trolley positions: the rail '
              '[rail_min_m, rail_max_m] widened by this', 'm', 0.0, 100.0),
    ParamSpec('max_hoist_speed_mps', 2.0, 'Fastest plausible change of the cable length', 'm/s',
              0.0, 100.0, low_open=True),
    ParamSpec('rigging_length_m', 0.0, 'Length from the hook to the centre of mass of a load '
              'rigged below it (0: the load hangs on the cable); the cable-length reading is '
              'then taken to the hook', 'm', 0.0, 20.0),
    ParamSpec('rigging_mass_ratio', 5.0, 'Mass of the rigged load over the mass of the hook '
              '(with rigging_length_m)', '', 0.1, 1000.0),
    ParamSpec('strategy', 'three_phase', "Motion: the paper's three phases (start with "
              'stopping oscillations, motion without oscillation, braking), or the fastest '
              'rest-to-rest motion on the drive model under max_sway_m (planned per target, '
              're-planned on drift)', choices=STRATEGIES),
    ParamSpec('max_sway_m', math.inf, 'Largest sway amplitude allowed during a minimum_time '
              'move (.inf = no limit)', 'm', 0.0, 1.0e3, low_open=True, allow_inf=True),
    ParamSpec('auto_resume', False, 'After a fault clears, resume the move by itself (for '
              'simulation); false = the drive stays stopped until reset_fault'),
)


@dataclass(frozen=True)
class ControllerConfig:
    """
    A validated snapshot of the controller parameters (see CONTROLLER_PARAMETERS).

    Build it with ``ControllerConfig.from_mapping({...})`` or ``ControllerConfig()``
    for the defaults; every construction path validates.
    """

    v_max_mps: float = 1.0
    g_mps2: float = 9.80665
    switch_line: str = 'exact'
    drive_compensation: bool = True
    drive_lag_s: float = 0.05
    drive_accel_limit_mps2: float = 3.0
    subsample_switching: bool = True
    rail_min_m: float = 0.0
    rail_max_m: float = 100.0
    cable_min_m: float = 0.5
    cable_max_m: float = 50.0
    cruise_tolerance: float = 0.03
    dead_zone_position_m: float = 0.005
    dead_zone_sway_m: float = 0.01
    observer_bandwidth: float = 2.0
    drive_jerk_limit_mps3: float = math.inf
    drive_identification: bool = True
    measurement_timeout_s: float = 0.2
    angle_latency_s: float = 0.0
    latency_identification: bool = True
    velocity_latency_s: float = 0.0
    position_latency_s: float = 0.0
    cable_latency_s: float = 0.0
    max_sway_angle_rad: float = 0.6
    position_margin_m: float = 0.5
    max_hoist_speed_mps: float = 2.0
    rigging_length_m: float = 0.0
    rigging_mass_ratio: float = 5.0
    strategy: str = 'three_phase'
    max_sway_m: float = math.inf
    auto_resume: bool = False

    def __post_init__(self):
        values = check_mapping(CONTROLLER_PARAMETERS, asdict(self), where='controller.')
        for name, value in values.items():
            object.__setattr__(self, name, value)
        if self.rail_min_m >= self.rail_max_m:
            raise ParameterError(f'controller.rail_min_m ({self.rail_min_m:g} m) must be below '
                                 f'controller.rail_max_m ({self.rail_max_m:g} m)')
        if self.cable_min_m >= self.cable_max_m:
            raise ParameterError(f'controller.cable_min_m ({self.cable_min_m:g} m) must be '
                                 f'below controller.cable_max_m ({self.cable_max_m:g} m)')

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> 'ControllerConfig':
        """Validate a mapping of overrides (unknown names are an error)."""
        return cls(**check_mapping(CONTROLLER_PARAMETERS, dict(values), where='controller.'))

    def replaced(self, **changes) -> 'ControllerConfig':
        """Return a validated copy with some parameters changed."""
        return replace(self, **changes)

    def checked_target(self, position_m) -> float:
        """
        Return a target position (m) as float, or raise ParameterError with the reason.

        A target must be a finite number within [rail_min_m, rail_max_m].
        """
        try:
            x = float(position_m)
        except (TypeError, ValueError):
            raise ParameterError(f'target position must be a number, got {position_m!r}') from None
        if not math.isfinite(x):
            raise ParameterError(f'target position must be finite, got {position_m!r}')
        if not self.rail_min_m <= x <= self.rail_max_m:
            raise ParameterError(f'target position {x:g} m is outside the rail limits '
                                 f'[{self.rail_min_m:g}, {self.rail_max_m:g}] m')
        return x

    def as_dict(self) -> dict:
        """Return the parameters as a plain dict."""
        return asdict(self)
