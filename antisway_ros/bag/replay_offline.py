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
Offline replay: a recorded run's measurements through a fresh control law, no ROS.

The regression check before a new version goes on the crane: step a new
:class:`~antisway_ros.core.law.AntiSwayController` once per decision the controller
recorded, on the sample that decision was made on, with the targets of the bag at their
receive times, and compare its commands with the recorded ones.

The steps are the decision records of ``antisway/state``
(:mod:`antisway_ros.decisions`): step j runs at the record's step time (its sample's
stamp plus its step delay) on the last reading of each measurement topic received at
or before the sample's stamp, stamped with its receive time, as the controller stamps
the readings of unstamped topics.  Nothing is reconstructed: which samples were
stepped, and on which readings, is in the records.  The controller's stop after its
measurement timeout is a record too; it is replayed as a step, where the law's own
sample gate decides.  Not mirrored: the node's restart after that timeout and parameter
changes during the run.

Targets are taken before the first step after their receive time.  A target received
at the very time of a step, the rule on sim time, where a whole sample shares one
clock value, is taken at that step if its record already reports the target, else at
the next step: in a lockstep run a target sent during sample k reaches the controller
after it stepped k.

The recorded command of a step is the one in its record; a replay to a controller node
(``compare_commands``) is paired with the recording by the records' sample stamps.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import List, Union

import numpy as np

from .reader import read_bag, RecordedBag
from ..core.config import ControllerConfig
from ..core.errors import ParameterError
from ..core.law import AntiSwayController
from ..core.sample import Reading, Sample
from ..decisions import Decisions
from ..interfaces import CONTROLLER_STATE, MEASUREMENT_TOPICS, TARGET_POSITION

__all__ = ['ReplayReport', 'compare_commands', 'replay_offline', 'REPLAY_TOPICS',
           'target_steps', 'recorded_samples']

#: Topics the offline replay reads: the measurements, targets and decision records.
REPLAY_TOPICS = MEASUREMENT_TOPICS + (TARGET_POSITION, CONTROLLER_STATE)
#: Sample field of each topic of MEASUREMENT_TOPICS, in order.
_FIELDS = ('sway_angle_rad', 'trolley_velocity_mps', 'trolley_position_m', 'cable_length_m')


@dataclass(frozen=True)
class ReplayReport:
    """
    Replayed commands against the recorded ones, step by step.

    Attributes
    ----------
    time_s : ndarray
        Time of each law step, s (the bag's clock).
    replayed_mps : ndarray
        Command of the replay under test at each step, m/s: of the fresh law offline
        (``replay_offline``), or received from a controller (``compare_commands``).
    recorded_mps : ndarray
        Recorded command of each step, m/s (NaN: none recorded).
    tolerance_mps : float
        Largest |difference| that counts as equal, m/s.

    """

    time_s: np.ndarray
    replayed_mps: np.ndarray
    recorded_mps: np.ndarray
    tolerance_mps: float

    @property
    def steps(self) -> int:
        """Return the number of law steps replayed."""
        return len(self.time_s)

    @property
    def missing_recorded(self) -> int:
        """Return the number of steps with no recorded command to compare."""
        return int(np.count_nonzero(np.isnan(self.recorded_mps)))

    @property
    def missing_replayed(self) -> int:
        """Return the number of steps the replay gave no command for."""
        return int(np.count_nonzero(np.isnan(self.replayed_mps)))

    @property
    def _compared(self) -> np.ndarray:
        return ~np.isnan(self.recorded_mps) & ~np.isnan(self.replayed_mps)

    @property
    def _different(self) -> np.ndarray:
        compared = self._compared
        difference = np.abs(np.where(compared, self.replayed_mps - self.recorded_mps, 0.0))
        return compared & (difference > self.tolerance_mps)

    @property
    def difference_count(self) -> int:
        """Return the number of compared steps whose commands differ."""
        return int(np.count_nonzero(self._different))

    @property
    def first_difference_s(self) -> float:
        """Return the time of the first differing step, s (NaN: none)."""
        different = self._different
        return float(self.time_s[np.argmax(different)]) if different.any() else math.nan

    @property
    def max_abs_difference_mps(self) -> float:
        """Return the largest |replayed - recorded| over the compared steps, m/s."""
        compared = self._compared
        if not compared.any():
            return math.nan
        return float(np.max(np.abs(self.replayed_mps[compared] - self.recorded_mps[compared])))

    @property
    def identical(self) -> bool:
        """Return True if every step had a recorded command equal to the replayed one."""
        return (self.steps > 0 and self.difference_count == 0 and self.missing_recorded == 0
                and self.missing_replayed == 0)

    def summary(self) -> str:
        """Return a one-line account, for a command line."""
        head = f'{self.steps} steps, {self.missing_recorded} without recorded command'
        if self.missing_replayed:
            head += f', {self.missing_replayed} without replayed command'
        if self.identical:
            return f'{head}: commands identical (tolerance {self.tolerance_mps:g} m/s)'
        if self.difference_count == 0:
            return f'{head}: no compared command differs (tolerance {self.tolerance_mps:g} m/s)'
        return (f'{head}: {self.difference_count} commands differ, first at '
                f't = {self.first_difference_s:.3f} s, max |delta| = '
                f'{self.max_abs_difference_mps:g} m/s')


def _decisions(bag: RecordedBag) -> Decisions:
    return Decisions.from_messages([msg for _, msg in bag[CONTROLLER_STATE]],
                                   where=str(bag.path))


def target_steps(bag: RecordedBag, decisions: Decisions) -> List[int]:
    """
    Return for each target of ``bag``, in order, the index of the step that takes it.

    The steps are the ``decisions`` of the bag; ``len(decisions)`` means after the last
    one.  The rule is the module's: the first step after the target's receive time, or
    the step at that very time if its record already reports the target.
    """
    step_ns, targets = decisions.step_ns, decisions.field('target_position_m')
    taken, k = [], 0
    for log_time, msg in bag[TARGET_POSITION]:
        while k < len(step_ns) and (step_ns[k] < log_time or (
                step_ns[k] == log_time and targets[k] != msg.data)):
            k += 1
        taken.append(k)
    return taken


def recorded_samples(bag: RecordedBag, decisions: Decisions) -> List[Sample]:
    """
    Return the sample each decision was made on, from the bag's measurements.

    For every measurement topic the last reading received at or before the decision's
    sample stamp, stamped with its receive time (None before the topic's first).
    """
    columns = []
    for spec in MEASUREMENT_TOPICS:
        messages = bag[spec]
        times = np.array([t for t, _ in messages], dtype=np.int64)
        index = np.searchsorted(times, decisions.stamp_ns, side='right') - 1
        columns.append([Reading(float(messages[i][1].data), int(times[i]) * 1e-9)
                        if i >= 0 else None for i in index])
    return [Sample(**dict(zip(_FIELDS, readings))) for readings in zip(*columns)]


def replay_offline(bag: Union[RecordedBag, str, Path], config: ControllerConfig, *,
                   tolerance_mps: float = 1e-9) -> ReplayReport:
    """
    Replay the measurements of ``bag`` through ``AntiSwayController(config)``.

    ``bag`` is a bag folder or a RecordedBag read with at least REPLAY_TOPICS.  A target
    the law refuses (outside the rails) is skipped, as the controller node does.
    Raises BagError for a bag that cannot be read, lacks a topic or has a malformed
    record.
    """
    if not isinstance(bag, RecordedBag):
        bag = read_bag(bag, REPLAY_TOPICS)
    decisions = _decisions(bag)
    law = AntiSwayController(config)
    targets = list(zip(target_steps(bag, decisions), bag[TARGET_POSITION]))
    offline = []
    for k, (step_ns, sample) in enumerate(zip(decisions.step_ns,
                                              recorded_samples(bag, decisions))):
        while targets and targets[0][0] == k:
            _, (log_time, msg) = targets.pop(0)
            try:
                law.set_target(msg.data, log_time * 1e-9)
            except ParameterError:
                pass  # refused by the node as well: the previous target stands
        offline.append(law.step(sample, int(step_ns) * 1e-9).velocity_command_mps)
    return ReplayReport(time_s=decisions.step_ns * 1e-9,
                        replayed_mps=np.array(offline, dtype=float),
                        recorded_mps=decisions.field('velocity_command_mps').copy(),
                        tolerance_mps=tolerance_mps)


def compare_commands(reference: Union[RecordedBag, str, Path],
                     replayed: Union[RecordedBag, str, Path], *,
                     tolerance_mps: float = 1e-9) -> ReplayReport:
    """
    Compare the decisions a controller made during a replay with the recorded ones.

    ``reference`` is the recorded run, ``replayed`` the bag the replay node recorded
    (``record_commands``: the controller's decision records).  Each recorded decision is
    paired with the replayed decision on the sample of the same stamp (NaN: none).
    """
    if not isinstance(reference, RecordedBag):
        reference = read_bag(reference, (CONTROLLER_STATE,))
    if not isinstance(replayed, RecordedBag):
        replayed = read_bag(replayed, (CONTROLLER_STATE,))
    recorded, answers = _decisions(reference), _decisions(replayed)
    paired = answers.on(recorded.stamp_ns)
    commands = answers.field('velocity_command_mps')
    replayed_mps = np.where(paired >= 0, commands[np.maximum(paired, 0)] if len(commands)
                            else math.nan, math.nan)
    return ReplayReport(time_s=recorded.step_ns * 1e-9, replayed_mps=replayed_mps,
                        recorded_mps=recorded.field('velocity_command_mps').copy(),
                        tolerance_mps=tolerance_mps)
