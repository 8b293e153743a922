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

Recorded commands are paired with the steps by time: step k takes the first command
received at or after its own time and no later than the next step's time (inclusive,
since a recorder on sim time may stamp a command with the next sample's clock).
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Union

import numpy as np

from .reader import read_bag, RecordedBag, sample_sets
from ..core.config import ControllerConfig
from ..core.errors import ParameterError
from ..core.law import AntiSwayController
from ..core.plant import Measurements
from ..interfaces import MEASUREMENT_TOPICS, TARGET_POSITION, VELOCITY_COMMAND

__all__ = ['ReplayReport', 'replay_offline', 'REPLAY_TOPICS']

#: Topics the offline replay reads.
REPLAY_TOPICS = MEASUREMENT_TOPICS + (TARGET_POSITION, VELOCITY_COMMAND)
#: Measurements field of each topic of MEASUREMENT_TOPICS, in order.
_FIELDS = ('sway_angle_rad', 'trolley_velocity_mps', 'trolley_position_m', 'cable_length_m')


@dataclass(frozen=True)
class ReplayReport:
    """
    Offline commands against the recorded ones.

    Attributes
    ----------
    time_s : ndarray
        Time of each law step, s (the bag's clock).
    offline_mps : ndarray
        Command of the fresh law at each step, m/s.
    recorded_mps : ndarray
        Recorded command paired with each step, m/s (NaN: none recorded).
    skipped_samples : int
        Samples not stepped (lost, non-finite or implausible reading).
    tolerance_mps : float
        Largest |difference| that counts as equal, m/s.

    """

    time_s: np.ndarray
    offline_mps: np.ndarray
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
    def _different(self) -> np.ndarray:
        compared = ~np.isnan(self.recorded_mps)
        difference = np.abs(self.offline_mps - np.where(compared, self.recorded_mps, 0.0))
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
        """Return the largest |offline - recorded| over the compared steps, m/s."""
        compared = ~np.isnan(self.recorded_mps)
        if not compared.any():
            return math.nan
        return float(np.max(np.abs(self.offline_mps[compared] - self.recorded_mps[compared])))

    @property
    def identical(self) -> bool:
        """Return True if every step had a recorded command equal to the offline one."""
        return self.steps > 0 and self.difference_count == 0 and self.missing_recorded == 0

    def summary(self) -> str:
        """Return a one-line account, for a command line."""
        head = (f'{self.steps} steps, {self.skipped_samples} samples skipped, '
                f'{self.missing_recorded} without recorded command')
        if self.difference_count == 0:
            return f'{head}: commands identical (tolerance {self.tolerance_mps:g} m/s)'
        return (f'{head}: {self.difference_count} commands differ, first at '
                f't = {self.first_difference_s:.3f} s, max |delta| = '
                f'{self.max_abs_difference_mps:g} m/s')


def _sample_usable(values, config: ControllerConfig) -> bool:
    if not all(math.isfinite(v) for v in values):
        return False
    return config.cable_min_m <= values[_FIELDS.index('cable_length_m')] <= config.cable_max_m


def replay_offline(bag: Union[RecordedBag, str, Path], config: ControllerConfig, *,
                   tolerance_mps: float = 1e-9) -> ReplayReport:
    """
    Replay the measurements of ``bag`` through ``AntiSwayController(config)``.

    ``bag`` is a bag folder or a RecordedBag read with at least REPLAY_TOPICS.  A target
    the law refuses (outside the rails) is skipped, as the controller node does.
    Raises BagError for a bag that cannot be read or lacks a topic.
    """
    if not isinstance(bag, RecordedBag):
        bag = read_bag(bag, REPLAY_TOPICS)
    law = AntiSwayController(config)
    targets = list(bag[TARGET_POSITION])
    commands = bag[VELOCITY_COMMAND]
    names = [spec.name for spec in MEASUREMENT_TOPICS]
    steps, offline, skipped = [], [], 0
    for sample in sample_sets(bag, MEASUREMENT_TOPICS):
        values = [sample.messages[n][1].data if n in sample.messages else math.nan
                  for n in names]
        if not sample.complete or not _sample_usable(values, config):
            skipped += 1
            continue
        step_ns = max(log_time for log_time, _ in sample.messages.values())
        while targets and targets[0][0] <= step_ns:
            log_time, msg = targets.pop(0)
            try:
                law.set_target(msg.data, log_time * 1e-9)
            except ParameterError:
                pass  # refused by the node as well: the previous target stands
        output = law.step(Measurements(**dict(zip(_FIELDS, values))), step_ns * 1e-9)
        steps.append(step_ns)
        offline.append(output.velocity_command_mps)
    recorded = np.full(len(steps), np.nan)
    next_command = 0
    for k, step_ns in enumerate(steps):
        while next_command < len(commands) and commands[next_command][0] < step_ns:
            next_command += 1
        if next_command < len(commands) and (
                k + 1 == len(steps) or commands[next_command][0] <= steps[k + 1]):
            recorded[k] = commands[next_command][1].data
            next_command += 1
    return ReplayReport(time_s=np.array(steps, dtype=float) * 1e-9,
                        offline_mps=np.array(offline, dtype=float), recorded_mps=recorded,
                        skipped_samples=skipped, tolerance_mps=tolerance_mps)
