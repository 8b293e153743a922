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
The time-optimal anti-sway control law (paper Sec. 2, Fig. 3), as a plain object.

(API skeleton: implementation in progress.)
"""

from dataclasses import dataclass
import enum
import math

from .config import ControllerConfig
from .plant import Measurements

__all__ = ['Mode', 'ControlOutput', 'STATE_FIELDS', 'AntiSwayController', 'Measurements']


class Mode(str, enum.Enum):
    """Operating mode of the law, in the paper's vocabulary."""

    IDLE = 'idle'            # no target: drive stopped
    START = 'start'          # start with stopping oscillations
    CRUISE = 'cruise'        # motion without oscillation at +-v_level
    BRAKING = 'braking'      # braking with stopping oscillation at the end point
    SETTLED = 'settled'      # at the target inside the dead zone, drive stopped
    FAULT = 'fault'          # measurements missing too long: drive stopped

    @property
    def code(self) -> int:
        """Stable numeric code for the state vector (idle 0 ... fault 5)."""
        return list(Mode).index(self)


#: Order of the values in the controller-state vector (the ``antisway/state`` topic).
STATE_FIELDS = ('mode_code', 'psi', 'phi', 'switch_line_phi', 'braking_point_m',
                'target_position_m', 'velocity_level_mps', 'velocity_command_mps')


@dataclass(frozen=True)
class ControlOutput:
    """
    One step of the law: the command and why.

    Attributes
    ----------
    velocity_command_mps : float
        Signed velocity level, m/s: +-v_level or 0.  Never NaN.
    mode : Mode
    psi, phi : float
        Phase point used for the decision (dimensionless, move frame: + = toward target).
    switch_line_phi : float
        Ordinate of the active switch line at psi (NaN when no line is active).
    braking_point_m : float
        Trolley position at which braking starts (NaN when not known).
    target_position_m : float
        Current target, m (NaN when idle).
    velocity_level_mps : float
        Velocity level of the current move, m/s (Vmax, lower for a short move).
    """

    velocity_command_mps: float
    mode: Mode
    psi: float = math.nan
    phi: float = math.nan
    switch_line_phi: float = math.nan
    braking_point_m: float = math.nan
    target_position_m: float = math.nan
    velocity_level_mps: float = math.nan

    def state_vector(self) -> tuple:
        """Values in STATE_FIELDS order (floats), for the state topic and bags."""
        return (float(self.mode.code), self.psi, self.phi, self.switch_line_phi,
                self.braking_point_m, self.target_position_m, self.velocity_level_mps,
                self.velocity_command_mps)


class AntiSwayController:
    """
    The law: ``set_target(x)``, then ``step(measurements, t)`` every sample.

    The same object runs in the ROS node, in the simulator and in a bag replay.
    """

    def __init__(self, config: ControllerConfig = ControllerConfig()):
        self.config = config

    def set_target(self, position_m: float, t: float) -> None:
        """Accept a new target (m); raises ParameterError outside the rails or non-finite."""
        raise NotImplementedError

    def step(self, measurements: Measurements, t: float) -> ControlOutput:
        """Advance to time t (s) with one sensor sample; return the command."""
        raise NotImplementedError
