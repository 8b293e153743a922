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
The command stage: the last step of the law's data path, from a decision to a set-point.

* **Switch timing.**  A switch falls between two samples.  The drive's ramp generator
  turns a set-point into a speed at its limits, so a switch inside a sample cannot be
  commanded as +-Vmax: one intermediate set-point, the one that brings the ramp
  generator's output where the exactly timed switch would by the next sample, times it
  (only the switching sample carries it).
* **Rail guard.**  The trolley never passes the rail limits on its own motion: a
  command whose stopping point (holding it one more period, then braking with the
  drive) lies beyond a rail limit is replaced by 0.

Units: m, s, m/s.
"""

import math
from typing import Optional, Tuple

from .drive import Drive, DriveState

__all__ = ['timed_set_point', 'rail_guard']

#: Bisection steps of an S-curve drive's intermediate set-point.
_BISECTIONS = 20


def timed_set_point(drive: Drive, state: DriveState, old: float, new: float, fraction: float,
                    period_s: float) -> float:
    """
    Return the set-point for this sample that switches from ``old`` to ``new`` at ``fraction``.

    ``fraction`` of ``period_s`` into the sample; 0 (or no change) gives ``new``.  The
    ramp generator's output at the next sample matches the timed switch's (its path
    inside the sample differs by a second-order amount); with no ramp the speed does.
    On an S-curve drive the ramp generator's acceleration matches instead.
    """
    if new == old or not fraction:
        return new
    f = min(fraction, 1.0)
    mid = drive.advance(state, old, f * period_s)
    goal = drive.advance(mid, new, (1.0 - f) * period_s)
    if math.isinf(drive.accel):
        if drive.lag > 0.0:
            decay = math.exp(-period_s / drive.lag)
            return (goal[2] - state[2] * decay) / (1.0 - decay)
        return f * old + (1.0 - f) * new
    if math.isinf(drive.jerk) or drive.accel / drive.jerk < period_s:
        # A linear ramp (or an S-curve whose rounding is shorter than the sample)
        # reaches that output within the sample and holds it.
        return goal[0]
    # An S-curve: the switch's timing lives in the ramp generator's acceleration (its
    # output differs only by j dt^2), so the set-point is the one that gives the timed
    # switch's acceleration at the next sample; that grows with the set-point.
    lo, hi = min(old, new), max(old, new)
    rate = lambda c: drive.advance(state, c, period_s)[1]  # noqa: E731
    if not rate(lo) <= goal[1] <= rate(hi):
        return new if f <= 0.5 else old  # not reachable within the sample: the nearest
    for _ in range(_BISECTIONS):
        c = 0.5 * (lo + hi)
        if rate(c) < goal[1]:
            lo = c
        else:
            hi = c
    return 0.5 * (lo + hi)


def rail_guard(drive: Drive, state: DriveState, position_m: float, command_mps: float,
               period_s: float, rail: Tuple[float, float]) -> Tuple[float, Optional[str]]:
    """
    Return (command, reason): ``command_mps``, or 0 with the reason if it leaves the rail.

    The stopping point is where the trolley comes to rest if the command is held for
    one more period and then 0 is commanded.  A command toward the inside of the rail
    always passes (a trolley outside may come back).
    """
    if command_mps == 0.0:
        return command_mps, None
    after, travel = drive.advance_with_travel(state, command_mps, period_s)
    stop = position_m + travel - drive.deficit(after, 0.0)
    low, high = rail
    if (command_mps > 0.0 and stop > high) or (command_mps < 0.0 and stop < low):
        return 0.0, (f'rail guard: {command_mps:+.3g} m/s would stop at {stop:.3f} m, '
                     f'beyond the rail [{low:g}, {high:g}] m; commanded 0')
    return command_mps, None
