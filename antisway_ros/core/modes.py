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
The mode machine: the law's modes, the events between them, and what one step returns.

Modes, in the paper's vocabulary (Sec. 2): **start** with stopping oscillations,
motion without oscillation (**cruise**), **braking** with stopping oscillation at the
end point; then **regulating** (the terminal regulator brings in what a plan missed),
**settled** at the target, **idle** without one, **fault** with the drive stopped.

Every change of mode goes through :meth:`ModeMachine.transition`, the one table of
(mode, event) -> mode; an event the table does not list for a mode is a programming
error, not a silent no-op.  Each mode entered with an expected duration gets a
watchdog: far beyond it the law falls back to the regulator and says why.
"""

from dataclasses import dataclass
import enum
import math
from typing import Dict, Optional, Tuple

__all__ = ['Mode', 'ControlOutput', 'Health', 'OK', 'WARN', 'ERROR', 'STATE_FIELDS',
           'ModeMachine', 'WATCHDOG_FACTOR', 'WATCHDOG_SLACK_S']

#: A mode lasting this many times its expected duration, plus WATCHDOG_SLACK_S, has failed.
WATCHDOG_FACTOR = 2.0
WATCHDOG_SLACK_S = 2.0

#: Health levels, as diagnostic_msgs/DiagnosticStatus numbers them.
OK, WARN, ERROR = 0, 1, 2


class Mode(str, enum.Enum):
    """Operating mode of the law."""

    IDLE = 'idle'              # no target: drive stopped
    START = 'start'            # start with stopping oscillations
    CRUISE = 'cruise'          # motion without oscillation at +-v_level
    BRAKING = 'braking'        # braking with stopping oscillation at the end point
    SETTLED = 'settled'        # at the target inside the dead zone, drive stopped
    FAULT = 'fault'            # drive stopped until the fault is reset
    REGULATING = 'regulating'  # the terminal regulator brings the load in
    PLANNED = 'planned'        # moving on a planned minimum-time motion

    @property
    def code(self) -> int:
        """Stable numeric code for the state vector (idle 0 ... regulating 6, planned 7)."""
        return list(Mode).index(self)


#: Order of the law's values in the controller-state vector (the ``antisway/state`` topic).
STATE_FIELDS = ('mode_code', 'psi', 'phi', 'switch_line_phi', 'braking_point_m',
                'target_position_m', 'velocity_level_mps', 'velocity_command_mps')


@dataclass(frozen=True)
class ControlOutput:
    """
    One step of the law: the command and why.

    Attributes
    ----------
    velocity_command_mps : float
        Signed velocity set-point, m/s: +-v_level or 0 (one intermediate set-point in a
        switching sample; a continuous value while regulating).  Never NaN.
    mode : Mode
    psi, phi : float
        The phase point the decision used (dimensionless, move frame: + = toward the
        target): with drive compensation the drive-equivalent point, else the measured one.
    switch_line_phi : float
        Ordinate of the active mode's switch line at psi (NaN when no line is active).
    braking_point_m : float
        Trolley position at which braking starts, m (NaN when not known).
    target_position_m : float
        Current target, m (NaN when idle).
    velocity_level_mps : float
        Velocity level of the current move, m/s (Vmax, lower for a short move).
    fault : str
        Why the drive is stopped, in mode fault ('' otherwise).

    """

    velocity_command_mps: float
    mode: Mode
    psi: float = math.nan
    phi: float = math.nan
    switch_line_phi: float = math.nan
    braking_point_m: float = math.nan
    target_position_m: float = math.nan
    velocity_level_mps: float = math.nan
    fault: str = ''

    def state_vector(self) -> tuple:
        """Values in STATE_FIELDS order (floats), for the state topic and bags."""
        return (float(self.mode.code), self.psi, self.phi, self.switch_line_phi,
                self.braking_point_m, self.target_position_m, self.velocity_level_mps,
                self.velocity_command_mps)


@dataclass(frozen=True)
class Health:
    """The law's status: level (OK, WARN, ERROR), a one-line message, key values."""

    level: int
    message: str
    values: Tuple[Tuple[str, str], ...] = ()


# (mode, event) -> next mode.  Events:
#   target     a move begins (or a correcting move)     stop       brake to rest, go idle
#   latched    the start reached cruise                  brake      the braking point is due
#   stopped    at rest inside the dead zone              regulate   a plan missed, or the
#   rested     braked to rest for a stop or a new target            load drifted: regulate
#   watchdog   a mode far over its expected time         fault      drive stopped (latched)
#   cleared    a fault reset (or resumed)              planned    a minimum-time plan takes over
_TABLE: Dict[Tuple[Mode, str], Mode] = {}
for _mode in Mode:
    _TABLE[(_mode, 'fault')] = Mode.FAULT
for _mode in (Mode.IDLE, Mode.SETTLED, Mode.REGULATING, Mode.BRAKING, Mode.PLANNED):
    _TABLE[(_mode, 'target')] = Mode.START  # (from braking: a correcting move at rest)
for _mode in (Mode.START, Mode.CRUISE, Mode.BRAKING, Mode.REGULATING, Mode.PLANNED):
    _TABLE[(_mode, 'stop')] = Mode.BRAKING
    _TABLE[(_mode, 'watchdog')] = Mode.REGULATING
for _mode in (Mode.IDLE, Mode.START, Mode.CRUISE, Mode.BRAKING, Mode.SETTLED, Mode.PLANNED):
    _TABLE[(_mode, 'regulate')] = Mode.REGULATING
for _mode in (Mode.IDLE, Mode.SETTLED):
    _TABLE[(_mode, 'stop')] = Mode.IDLE
_TABLE.update({
    (Mode.START, 'latched'): Mode.CRUISE,
    (Mode.START, 'planned'): Mode.PLANNED,
    (Mode.CRUISE, 'planned'): Mode.PLANNED,
    (Mode.PLANNED, 'stopped'): Mode.SETTLED,
    (Mode.START, 'brake'): Mode.BRAKING,
    (Mode.CRUISE, 'brake'): Mode.BRAKING,
    (Mode.BRAKING, 'stopped'): Mode.SETTLED,
    (Mode.REGULATING, 'stopped'): Mode.SETTLED,
    (Mode.BRAKING, 'rested'): Mode.IDLE,
    (Mode.REGULATING, 'rested'): Mode.IDLE,
    (Mode.FAULT, 'cleared'): Mode.IDLE,
})


class ModeMachine:
    """
    The law's mode, the time it was entered, and its watchdog.

    ``transition(event, t, expected_s)`` is the only way the mode changes; the
    watchdog of a mode entered with an ``expected_s`` fires once ``t`` is beyond
    WATCHDOG_FACTOR times it plus WATCHDOG_SLACK_S.
    """

    def __init__(self):
        self.mode = Mode.IDLE
        self.since_s = math.nan
        self.expected_s = math.inf
        self.last_event = ''

    def transition(self, event: str, t: float, expected_s: float = math.inf) -> Mode:
        """Apply an event at time t (s); return the new mode."""
        try:
            new = _TABLE[(self.mode, event)]
        except KeyError:
            raise AssertionError(f'no transition for event {event!r} in mode '
                                 f'{self.mode.value}') from None
        self.mode, self.since_s, self.expected_s = new, t, expected_s
        self.last_event = event
        return new

    def overdue(self, t: float) -> Optional[str]:
        """Return why the mode has overrun its expected duration, or None."""
        if not math.isfinite(self.expected_s):
            return None
        spent = t - self.since_s
        if spent > WATCHDOG_FACTOR * self.expected_s + WATCHDOG_SLACK_S:
            return (f'{self.mode.value} took {spent:.1f} s, {self.expected_s:.1f} s planned: '
                    'falling back to the terminal regulator')
        return None

    def set_expected(self, expected_s: float) -> None:
        """Set the current mode's expected duration, s (from its plan)."""
        self.expected_s = expected_s
