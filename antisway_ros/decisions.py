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
Decision records: what the controller decided, and on which sample, one per law step.

The controller publishes one record per step on ``antisway/state``
(``std_msgs/Float64MultiArray``), in :data:`RECORD_FIELDS` order: the law's
``STATE_FIELDS`` (mode code, phase point, switch line, braking point, target, velocity
level, command), then the stamp of the sample the step decided on, as
``builtin_interfaces/Time`` splits it (``sample_stamp_sec``, ``sample_stamp_nanosec``:
whole numbers, exact in a float64), and ``step_delay_s``, the step's time on the
control clock minus that stamp (s).  The sample's stamp is its newest reading's stamp:
a sensor's header stamp, or the reading's arrival time on the node clock for an
unstamped topic (sim time: the sample's ``/clock``).  A stop the node makes outside a
law step (a measurement timeout) is a record as well, stamped with the newest reading
it had, so every command published comes with its record.

This module is the one reader of those records: the recorder keeps them as they come,
and ``analyze``, the offline replay, the replay node and the demo pair measurements and
decisions through :class:`Decisions` by stamp, with no guess about which readings
belong together.  No ROS import.
"""

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from .core.errors import BagError
from .core.law import ControlOutput, Mode, STATE_FIELDS
from .core.metrics import RunSeries

__all__ = ['RECORD_FIELDS', 'Decisions', 'state_record', 'run_series_from']

#: Values of a decision record, in order (the ``antisway/state`` layout).
RECORD_FIELDS = STATE_FIELDS + ('sample_stamp_sec', 'sample_stamp_nanosec', 'step_delay_s')
_MODES = tuple(Mode)
_SEC, _NANOSEC, _DELAY = (RECORD_FIELDS.index(name) for name in RECORD_FIELDS[-3:])
#: Joint names of the true-state message and the RunSeries arrays they fill.
_JOINTS = (('trolley', 'trolley_position_m', 'trolley_velocity_mps'),
           ('hoist', 'cable_length_m', 'cable_rate_mps'),
           ('sway', 'sway_angle_rad', 'sway_rate_radps'))


def state_record(output: ControlOutput, sample_stamp_ns: int, step_time_ns: int) -> list:
    """
    Return the record of one step (floats in RECORD_FIELDS order).

    ``sample_stamp_ns`` is the stamp of the sample the step decided on and
    ``step_time_ns`` the step's time on the control clock (ns, integers).
    """
    sec, nanosec = divmod(int(sample_stamp_ns), 1_000_000_000)
    delay_s = (int(step_time_ns) - int(sample_stamp_ns)) * 1e-9
    return [float(v) for v in output.state_vector()] + [float(sec), float(nanosec), delay_s]


def _stamp_ns(message) -> int:
    stamp = message.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass(frozen=True)
class Decisions:
    """
    The decision records of a run, in the order they were published.

    Attributes
    ----------
    values : ndarray, shape (n, len(RECORD_FIELDS))
        The records.
    stamp_ns : ndarray of int64
        Stamp of the sample each step decided on, ns (non-decreasing).
    step_ns : ndarray of int64
        Time of each step on the control clock, ns.

    """

    values: np.ndarray
    stamp_ns: np.ndarray
    step_ns: np.ndarray

    @classmethod
    def from_messages(cls, messages: Sequence[object], where: str = '') -> 'Decisions':
        """
        Read the records from ``antisway/state`` messages (anything with ``.data``).

        Raises BagError naming ``where`` and the message for a record of the wrong
        length (a recording from before the records had sample stamps), a mode code
        that names no mode, a stamp that is not a whole number of ns or goes back.
        """
        prefix = f'{where}: ' if where else ''
        rows = []
        for j, msg in enumerate(messages):
            data = [float(v) for v in msg.data]
            if len(data) != len(RECORD_FIELDS):
                raise BagError(f'{prefix}antisway/state message {j} has {len(data)} values, '
                               f'expected {len(RECORD_FIELDS)} ({", ".join(RECORD_FIELDS)}); '
                               'a recording without sample stamps is from an older '
                               'controller: record it again')
            code = data[0]
            if not (code.is_integer() and 0 <= code < len(_MODES)):
                raise BagError(f'{prefix}antisway/state message {j} has mode_code {code!r}, '
                               f'expected a whole number in 0..{len(_MODES) - 1} '
                               f'({", ".join(m.value for m in _MODES)})')
            sec, nanosec = data[_SEC], data[_NANOSEC]
            if not (sec.is_integer() and nanosec.is_integer() and sec >= 0
                    and 0 <= nanosec < 1e9 and math.isfinite(data[_DELAY])):
                raise BagError(f'{prefix}antisway/state message {j} has sample stamp '
                               f'({sec!r} s, {nanosec!r} ns) and step delay '
                               f'{data[_DELAY]!r} s: not a time')
            rows.append(data)
        values = np.array(rows, dtype=float).reshape(len(rows), len(RECORD_FIELDS))
        stamp_ns = (values[:, _SEC].astype(np.int64) * 1_000_000_000
                    + values[:, _NANOSEC].astype(np.int64))
        back = np.nonzero(np.diff(stamp_ns) < 0)[0]
        if len(back):
            raise BagError(f'{prefix}antisway/state message {back[0] + 1} decided on a sample '
                           'older than the one before it (two runs in one recording?)')
        step_ns = stamp_ns + np.round(values[:, _DELAY] * 1e9).astype(np.int64)
        return cls(values=values, stamp_ns=stamp_ns, step_ns=step_ns)

    def __len__(self) -> int:
        """Return the number of records."""
        return len(self.stamp_ns)

    def field(self, name: str) -> np.ndarray:
        """Return one field of every record (a RECORD_FIELDS name)."""
        return self.values[:, RECORD_FIELDS.index(name)]

    @property
    def modes(self) -> np.ndarray:
        """Return the mode name of every record."""
        return np.array([_MODES[int(code)].value for code in self.field('mode_code')],
                        dtype=str)

    def rows(self, stamps_ns: np.ndarray) -> np.ndarray:
        """
        Return for each record the sample it was made on, as an index into ``stamps_ns``.

        ``stamps_ns`` are the stamps of the run's samples (the simulator's true states,
        increasing).  A record belongs to the latest sample stamped at or before its own
        sample stamp: equal when the readings carry the sensor's stamp (or arrive on
        the sample's sim clock), a transport latency later when stamped by arrival,
        never earlier (-1: before the first sample).
        """
        return np.searchsorted(np.asarray(stamps_ns, dtype=np.int64), self.stamp_ns,
                               side='right') - 1

    def held_at(self, stamps_ns: np.ndarray) -> np.ndarray:
        """
        Return for each sample the last record made on it or an earlier one (-1: none).

        That record's command is what the drive holds from that sample on.
        """
        return np.searchsorted(self.rows(stamps_ns), np.arange(len(stamps_ns)),
                               side='right') - 1

    def on(self, stamps_ns: np.ndarray) -> np.ndarray:
        """Return for each sample the last record made on exactly it (-1: none)."""
        held = self.held_at(stamps_ns)
        rows = self.rows(stamps_ns)
        exact = held >= 0
        exact[exact] = rows[held[exact]] == np.nonzero(exact)[0]
        return np.where(exact, held, -1)


def run_series_from(true_states: Sequence[object], decisions: Decisions, *,
                    v_max_mps: float, g_mps2: float, where: str = '') -> RunSeries:
    """
    Return the RunSeries of a run: one row per true-state message, decisions by stamp.

    ``true_states`` are ``sensor_msgs/JointState`` messages (joints trolley, hoist,
    sway; rclpy or rosbags objects) of increasing header stamps.  Each decision was
    made on the latest sample stamped at or before its sample stamp
    (:meth:`Decisions.rows`); row k takes the command, mode and target of the last
    decision made on sample k or before (command 0, mode '' and target NaN before the
    first), and the phase point, switch line and braking point of a decision made on
    sample k itself (NaN when it was not decided on).  Raises BagError naming ``where``
    for malformed true states.
    """
    prefix = f'{where}: ' if where else ''
    n = len(true_states)
    columns = {name: np.empty(n) for _, *names in _JOINTS for name in names}
    for k, msg in enumerate(true_states):
        names = list(msg.name)
        if not len(msg.position) == len(msg.velocity) == len(names):
            raise BagError(f'{prefix}gantry/true_state message {k} has {len(names)} joint '
                           f'names but {len(msg.position)} positions and '
                           f'{len(msg.velocity)} velocities')
        for joint, position_name, velocity_name in _JOINTS:
            if joint not in names:
                raise BagError(f'{prefix}gantry/true_state message {k} has no joint '
                               f'{joint!r} (joints: {", ".join(names)})')
            index = names.index(joint)
            columns[position_name][k] = msg.position[index]
            columns[velocity_name][k] = msg.velocity[index]
    stamps = np.array([_stamp_ns(msg) for msg in true_states], dtype=np.int64)
    backwards = np.nonzero(np.diff(stamps) <= 0)[0]
    if len(backwards):
        raise BagError(f'{prefix}gantry/true_state stamps do not increase at message '
                       f'{backwards[0] + 1} (two runs in one recording?)')
    held, on = decisions.held_at(stamps), decisions.on(stamps)

    def take(values, index, fill):
        if len(values) == 0:
            return np.array([fill] * n)
        return np.where(index >= 0, values[np.maximum(index, 0)], fill)

    return RunSeries(
        t=np.array([msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                    for msg in true_states]), **columns,
        command_mps=take(decisions.field('velocity_command_mps'), held, 0.0),
        mode=take(decisions.modes, held, ''),
        target_position_m=take(decisions.field('target_position_m'), held, math.nan),
        g_mps2=g_mps2, v_max_mps=v_max_mps,
        **{name: take(decisions.field(name), on, math.nan)
           for name in ('psi', 'phi', 'switch_line_phi', 'braking_point_m')})
