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
"""Decision records: their layout, exact stamps, and the pairing rule, without ROS."""

from dataclasses import dataclass
import math

from antisway_ros.core.errors import BagError
from antisway_ros.core.law import ControlOutput, Mode, STATE_FIELDS
from antisway_ros.decisions import Decisions, RECORD_FIELDS, state_record
import numpy as np
import pytest

PERIOD_NS = 10_000_000


@dataclass
class Message:
    data: list


def record(stamp_ns, command=0.5, mode=Mode.CRUISE, delay_ns=0):
    out = ControlOutput(command, mode, psi=0.1, phi=-0.2, target_position_m=20.0)
    return Message(state_record(out, stamp_ns, stamp_ns + delay_ns))


def test_the_layout_is_the_laws_state_then_the_sample_stamp():
    assert RECORD_FIELDS[:len(STATE_FIELDS)] == STATE_FIELDS
    assert RECORD_FIELDS[len(STATE_FIELDS):] == ('sample_stamp_sec', 'sample_stamp_nanosec',
                                                 'step_delay_s')


def test_a_wall_clock_stamp_comes_back_to_the_nanosecond():
    # 2027 in ns since the epoch: as one float of seconds it would be off by ~100 ns.
    stamp = 1_797_906_831_786_825_026
    assert round(stamp * 1e-9 * 1e9) != stamp
    decisions = Decisions.from_messages([record(stamp, delay_ns=1_234_567)])
    assert int(decisions.stamp_ns[0]) == stamp
    assert int(decisions.step_ns[0]) == stamp + 1_234_567
    assert decisions.field('velocity_command_mps')[0] == 0.5
    assert list(decisions.modes) == ['cruise']


def test_a_decision_belongs_to_the_latest_sample_at_or_before_its_stamp():
    samples = np.arange(6) * PERIOD_NS
    # On sample 0 exactly, sample 1 stamped 7 ms late (on arrival), none on sample 2,
    # two on sample 3 (a step and a stop), one on sample 5.
    stamps = [0, PERIOD_NS + 7_000_000, 3 * PERIOD_NS, 3 * PERIOD_NS + 1, 5 * PERIOD_NS]
    decisions = Decisions.from_messages([record(s, command=float(k))
                                         for k, s in enumerate(stamps)])
    np.testing.assert_array_equal(decisions.rows(samples), [0, 1, 3, 3, 5])
    np.testing.assert_array_equal(decisions.held_at(samples), [0, 1, 1, 3, 3, 4])
    np.testing.assert_array_equal(decisions.on(samples), [0, 1, -1, 3, -1, 4])


def test_before_the_first_decision_nothing_is_held():
    decisions = Decisions.from_messages([record(2 * PERIOD_NS)])
    samples = np.arange(4) * PERIOD_NS
    np.testing.assert_array_equal(decisions.held_at(samples), [-1, -1, 0, 0])
    np.testing.assert_array_equal(decisions.on(samples), [-1, -1, 0, -1])


def test_a_record_without_a_sample_stamp_is_refused_as_from_an_older_controller():
    old = Message(list(ControlOutput(0.0, Mode.IDLE).state_vector()))
    with pytest.raises(BagError, match=r'run.bag: antisway/state message 0 has 8 values, '
                       r'expected 11 .*older controller'):
        Decisions.from_messages([old], where='run.bag')


@pytest.mark.parametrize('change, problem', [
    ({'mode_code': 2.5}, 'mode_code 2.5'),
    ({'sample_stamp_nanosec': 1.5}, 'not a time'),
    ({'sample_stamp_nanosec': 1e9}, 'not a time'),
    ({'sample_stamp_sec': -1.0}, 'not a time'),
    ({'step_delay_s': math.nan}, 'not a time'),
])
def test_a_malformed_record_is_named(change, problem):
    msg = record(PERIOD_NS)
    for name, value in change.items():
        msg.data[RECORD_FIELDS.index(name)] = value
    with pytest.raises(BagError, match=problem):
        Decisions.from_messages([record(0), msg])


def test_decisions_on_older_samples_than_before_are_refused():
    with pytest.raises(BagError, match='message 1 decided on a sample older'):
        Decisions.from_messages([record(2 * PERIOD_NS), record(PERIOD_NS)])
