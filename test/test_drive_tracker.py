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
The drive tracker's renewal of its committed drive, spread over control steps.

A regulator changes its command every sample, so the tracker keeps hundreds of command
segments; renewing the drive re-runs all of them (about 5 us each).  Two trackers get
the same commands and speeds of a drive slower than their data sheet: one renews in
one go (the share per step set beyond the history), the other in shares while the
commands go on.  The shared one must take several steps, re-run at most its share per
step, and end on the same states bit for bit.
"""

import math

from antisway_ros.core import drive_tracker
from antisway_ros.core.drive import Drive, DriveModel
from antisway_ros.core.drive_tracker import DriveTracker

PERIOD_S = 0.01
OMEGA = math.sqrt(9.80665 / 10.0)


def _feed(trackers, true_drive, t, command, state):
    """Send one sample's command to every tracker; return the true drive's next state."""
    for tracker in trackers:
        tracker.set_command(t, command)
        tracker.measure(t, state[2])
        tracker.update(t)
    return true_drive.advance(state, command, PERIOD_S)


def test_a_renewal_over_a_regulators_history_is_spread_and_exact(monkeypatch):
    sheet = DriveModel(lag_s=0.05, accel_limit_mps2=3.0)
    shared, whole = DriveTracker(sheet), DriveTracker(sheet)
    for tracker in (shared, whole):
        tracker.reset(0.0, 0.0)
    true_drive = Drive(1.5, math.inf, 0.15)
    state, t = (0.0, 0.0, 0.0), 0.0
    # A step of the level the identification learns from, then 3 s of a regulator.
    for k in range(400):
        t = k * PERIOD_S
        state = _feed((shared, whole), true_drive, t, 1.0 if t >= 0.5 else 0.0, state)
    for k in range(400, 700):
        t = k * PERIOD_S
        state = _feed((shared, whole), true_drive, t, 1.0 + 0.2 * math.sin(3.0 * t), state)
    assert shared.estimate() == whole.estimate()

    advances = []
    original = Drive.advance

    def counted(self, *args):
        advances.append(1)
        return original(self, *args)

    monkeypatch.setattr(Drive, 'advance', counted)
    with monkeypatch.context() as m:
        m.setattr(drive_tracker, '_REBUILD_PER_STEP', 10 ** 9)
        assert whole.commit(OMEGA, 1.0, strict=False)
    assert len(advances) > 250
    assert whole.drive.accel < 2.5      # learned: the sheet's 3 m/s^2 is wrong
    calls = 0
    for k in range(700, 720):
        t = k * PERIOD_S
        advances.clear()
        calls += 1
        done = shared.commit(OMEGA, 1.0, strict=False)
        assert len(advances) <= drive_tracker._REBUILD_PER_STEP
        if done:
            break
        # Commands go on meanwhile (the speeds are left out: the two trackers' models
        # differ until the renewal ends, and so would the speed corrections).
        for tracker in (shared, whole):
            tracker.set_command(t, 1.0 + 0.2 * math.sin(3.0 * t))
    assert done and calls > 1
    assert shared.drive.accel == whole.drive.accel
    for j in range(300):
        at = t - j * PERIOD_S
        assert shared.state_at(at) == whole.state_at(at)
