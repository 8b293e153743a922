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

The regression check before a new version goes on the crane: feed the measurements of
a bag sample by sample into a new :class:`~antisway_ros.core.law.AntiSwayController`,
with the targets of the bag at their receive times, and compare its commands with the
commands recorded in the run.

How the controller node is mirrored: it steps once per complete sample (a fresh
accepted reading on each of the four measurement topics) at the time the sample is
complete; a sample with a lost reading, a non-finite reading or a cable length
outside [cable_min_m, cable_max_m] is not stepped.  Here a sample is a
:func:`~antisway_ros.bag.reader.sample_sets` set, stepped at the log time of its last
message.  Not mirrored: the node's measurement timeout (fault and restart after
``measurement_timeout_s`` without readings) and parameter changes during the run.

Targets are taken before the first step after their receive time.  A target received
at the very time of a step, the rule on sim time, where a whole sample shares one
clock value, is taken at that step if the controller state recorded for it already
reports the target, else at the next step: in a lockstep run a target sent during
sample k reaches the controller after it stepped k, one sent before the run before
its first step (without a recorded controller state: at that step).

Recorded commands are paired with the steps by time: step k takes the first command
received at or after its own time and no later than the next step's time (inclusive,
since a recorder on sim time may stamp a command with the next sample's clock).
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import List, Sequence, Tuple, Union

import numpy as np

from .reader import read_bag, RecordedBag, sample_sets
from ..core.config import ControllerConfig
from ..core.errors import ParameterError
from ..core.law import AntiSwayController, STATE_FIELDS
from ..core.plant import Measurements
from ..interfaces import CONTROLLER_STATE, MEASUREMENT_TOPICS, TARGET_POSITION
from ..interfaces import VELOCITY_COMMAND

__all__ = ['ReplayReport', 'compare_commands', 'pair_commands', 'replay_offline',
           'REPLAY_TOPICS', 'target_steps']

#: Topics the offline replay reads.
REPLAY_TOPICS = MEASUREMENT_TOPICS + (TARGET_POSITION, VELOCITY_COMMAND)
#: Read too when the bag has it: when a target was taken, as the controller saw it.
_OPTIONAL_TOPICS = (CONTROLLER_STATE,)
_TARGET_FIELD = STATE_FIELDS.index('target_position_m')
#: Measurements field of each topic of MEASUREMENT_TOPICS, in order.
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
        Recorded command paired with each step, m/s (NaN: none recorded).
    skipped_samples : int
        Samples not stepped (lost, non-finite or implausible reading).
    tolerance_mps : float
        Largest |difference| that counts as equal, m/s.

    """

    time_s: np.ndarray
    replayed_mps: np.ndarray
    recorded_mps: np.ndarray
    skipped_samples: int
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
        head = (f'{self.steps} steps, {self.skipped_samples} samples skipped, '
                f'{self.missing_recorded} without recorded command')
        if self.missing_replayed:
            head += f', {self.missing_replayed} without replayed command'
        if self.identical:
            return f'{head}: commands identical (tolerance {self.tolerance_mps:g} m/s)'
        if self.difference_count == 0:
            return f'{head}: no compared command differs (tolerance {self.tolerance_mps:g} m/s)'
        return (f'{head}: {self.difference_count} commands differ, first at '
                f't = {self.first_difference_s:.3f} s, max |delta| = '
                f'{self.max_abs_difference_mps:g} m/s')


def _pair(steps_ns: Sequence[int], messages: Sequence[Tuple[int, object]]) -> np.ndarray:
    """Return the index of the message paired with each step (-1: none), see below."""
    paired = np.full(len(steps_ns), -1)
    next_message = 0
    for k, step_ns in enumerate(steps_ns):
        while next_message < len(messages) and messages[next_message][0] < step_ns:
            next_message += 1
        if next_message < len(messages) and (
                k + 1 == len(steps_ns) or messages[next_message][0] <= steps_ns[k + 1]):
            paired[k] = next_message
            next_message += 1
    return paired


def pair_commands(steps_ns: Sequence[int], commands: Sequence[Tuple[int, object]]) -> np.ndarray:
    """
    Return the command (m/s) paired with each step; NaN where none was recorded.

    ``steps_ns`` are the step times and ``commands`` the (log time ns, Float64) of a
    bag, both in time order.  Step k takes the first command not taken yet that was
    received at or after it and no later than step k+1.
    """
    values = np.array([msg.data for _, msg in commands] + [np.nan], dtype=float)
    return values[_pair(steps_ns, commands)]


def target_steps(bag: RecordedBag, steps_ns: Sequence[int]) -> List[int]:
    """
    Return for each target of ``bag``, in order, the index of the step that takes it.

    ``steps_ns`` are the times of the law's steps (ns, increasing); ``len(steps_ns)``
    means after the last step.  The rule is the module's: the first step after the
    target's receive time, or the step at that very time if the controller state
    recorded for it (when the bag was read with it) already reports the target.
    """
    states = bag.messages.get(CONTROLLER_STATE.name)
    state_at = _pair(steps_ns, states) if states is not None else np.full(len(steps_ns), -1)

    def reported(k: int, target_m: float) -> bool:
        if state_at[k] < 0:
            return True
        vector = states[state_at[k]][1].data
        return len(vector) == len(STATE_FIELDS) and vector[_TARGET_FIELD] == target_m

    taken, k = [], 0
    for log_time, msg in bag[TARGET_POSITION]:
        while k < len(steps_ns) and (steps_ns[k] < log_time or (
                steps_ns[k] == log_time and not reported(k, msg.data))):
            k += 1
        taken.append(k)
    return taken


def _sample_usable(values, config: ControllerConfig) -> bool:
    if not all(math.isfinite(v) for v in values):
        return False
    return config.cable_min_m <= values[_FIELDS.index('cable_length_m')] <= config.cable_max_m


def replay_offline(bag: Union[RecordedBag, str, Path], config: ControllerConfig, *,
                   tolerance_mps: float = 1e-9) -> ReplayReport:
    """
    Replay the measurements of ``bag`` through ``AntiSwayController(config)``.

    ``bag`` is a bag folder or a RecordedBag read with at least REPLAY_TOPICS (and the
    controller state, if the bag has it: see the module notes on targets).  A target
    the law refuses (outside the rails) is skipped, as the controller node does.
    Raises BagError for a bag that cannot be read or lacks a topic.
    """
    if not isinstance(bag, RecordedBag):
        bag = read_bag(bag, REPLAY_TOPICS, optional=_OPTIONAL_TOPICS)
    law = AntiSwayController(config)
    names = [spec.name for spec in MEASUREMENT_TOPICS]
    steps, samples, skipped = [], [], 0
    for sample in sample_sets(bag, MEASUREMENT_TOPICS):
        values = [sample.messages[n][1].data if n in sample.messages else math.nan
                  for n in names]
        if not sample.complete or not _sample_usable(values, config):
            skipped += 1
            continue
        steps.append(max(log_time for log_time, _ in sample.messages.values()))
        samples.append(Measurements(**dict(zip(_FIELDS, values))))
    targets = list(zip(target_steps(bag, steps), bag[TARGET_POSITION]))
    offline = []
    for k, (step_ns, measurements) in enumerate(zip(steps, samples)):
        while targets and targets[0][0] == k:
            _, (log_time, msg) = targets.pop(0)
            try:
                law.set_target(msg.data, log_time * 1e-9)
            except ParameterError:
                pass  # refused by the node as well: the previous target stands
        offline.append(law.step(measurements, step_ns * 1e-9).velocity_command_mps)
    recorded = pair_commands(steps, bag[VELOCITY_COMMAND])
    return ReplayReport(time_s=np.array(steps, dtype=float) * 1e-9,
                        replayed_mps=np.array(offline, dtype=float), recorded_mps=recorded,
                        skipped_samples=skipped, tolerance_mps=tolerance_mps)


def compare_commands(reference: Union[RecordedBag, str, Path],
                     replayed: Union[RecordedBag, str, Path], *,
                     tolerance_mps: float = 1e-9) -> ReplayReport:
    """
    Compare the commands a controller sent during a replay with the recorded ones.

    ``reference`` is the recorded run, ``replayed`` the bag of commands the replay
    node recorded (``record_commands``), stamped on the reference's clock.  Both are
    paired with the reference's complete samples.
    """
    if not isinstance(reference, RecordedBag):
        reference = read_bag(reference, REPLAY_TOPICS)
    if not isinstance(replayed, RecordedBag):
        replayed = read_bag(replayed, (VELOCITY_COMMAND,))
    sets = sample_sets(reference, MEASUREMENT_TOPICS)
    steps = [max(t for t, _ in s.messages.values()) for s in sets if s.complete]
    return ReplayReport(time_s=np.array(steps, dtype=float) * 1e-9,
                        replayed_mps=pair_commands(steps, replayed[VELOCITY_COMMAND]),
                        recorded_mps=pair_commands(steps, reference[VELOCITY_COMMAND]),
                        skipped_samples=len(sets) - len(steps), tolerance_mps=tolerance_mps)
