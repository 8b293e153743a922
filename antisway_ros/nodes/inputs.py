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
The controller's input adapters: sensor messages in, stamped readings out.

Two adapters, chosen by the controller's ``input`` parameter:

* :class:`TopicsInput` (``input: topics``): the four ``std_msgs/Float64`` topics of
  :data:`antisway_ros.interfaces.MEASUREMENT_TOPICS`; they carry no stamp, so a
  reading is stamped with the node clock's time of its arrival.
* :class:`JointStateInput` (``input: joint_state``): one ``sensor_msgs/JointState``
  topic as ros2_control's joint_state_broadcaster publishes it; the header stamp is
  the time the readings were taken.  Trolley joint: position (m) and velocity (m/s);
  hoist joint: position -> cable length ``offset + scale * position`` (m); sway joint:
  position (rad) and, when given, velocity (rad/s).  A zero stamp (a sensor without a
  clock) is replaced by the arrival time.

Both keep, per measurement, the latest reading and when readings arrive (the
:class:`ArrivalTracker`), which the control clock uses on sim time to take each
reading due at a tick before it steps (see :mod:`antisway_ros.nodes.controller`).
The adapters check nothing: the law's sample gate judges every reading once.
"""

import math
from typing import Callable, Dict, Optional, Sequence, Tuple

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from .ros_common import MEASUREMENT_FIELDS, qos_profile
from .. import interfaces
from ..core.sample import Reading, Sample

__all__ = ['ArrivalTracker', 'TopicsInput', 'JointStateInput', 'INPUT_KINDS']

#: Values of the controller's ``input`` parameter.
INPUT_KINDS = ('topics', 'joint_state')
#: Weight of a new interval in the running estimate of an input's period.
_PERIOD_GAIN = 0.2


class ArrivalTracker:
    """
    When the readings of each input stream arrive, on the node clock (ns).

    A stream's period is estimated from consecutive arrivals.  A stream is *due* at
    time ``now`` when its next reading is expected by then (last arrival plus one
    period, within ``tolerance_ns``) or when it has not delivered yet.  While its
    period is unknown (one reading so far) it is due if that reading came at or before
    the previous tick ``previous_ns`` (a stream as fast as the control clock would have
    delivered again), unless :meth:`give_up` said it is slower: then it is not waited
    for until its period is known.
    """

    def __init__(self, names: Sequence[str]):
        self._last: Dict[str, Optional[int]] = {name: None for name in names}
        self._period: Dict[str, float] = {name: math.nan for name in names}
        self.count = 0   # messages received, all streams
        self._slow = set()

    def arrived(self, name: str, now_ns: int) -> None:
        """Note a reading of ``name`` arriving at ``now_ns``."""
        self.count += 1
        last = self._last[name]
        if last is not None and now_ns > last:
            interval = float(now_ns - last)
            period = self._period[name]
            self._period[name] = (interval if math.isnan(period)
                                  else period + _PERIOD_GAIN * (interval - period))
        self._last[name] = now_ns

    def due(self, now_ns: int, previous_ns: Optional[int],
            tolerance_ns: float) -> Tuple[str, ...]:
        """Return the streams whose next reading is expected by ``now_ns`` and not in yet."""
        due = []
        for name, last in self._last.items():
            period = self._period[name]
            if last is None:
                due.append(name)
            elif math.isnan(period):
                if (name not in self._slow and previous_ns is not None
                        and last <= previous_ns):
                    due.append(name)
            elif last < now_ns and last + period <= now_ns + tolerance_ns:
                due.append(name)
        return tuple(due)

    def give_up(self, names: Sequence[str]) -> None:
        """Stop waiting for streams of unknown period that did not come when due."""
        self._slow.update(name for name in names if math.isnan(self._period[name]))

    def rate_hz(self, name: str) -> float:
        """Return the measured arrival rate of a stream, Hz (NaN: not known yet)."""
        period = self._period[name]
        return 1e9 / period if period > 0.0 else math.nan


class _Input:
    """The part both adapters share: the latest reading of each measurement."""

    def __init__(self, node: Node, streams: Sequence[str], on_reading: Callable[[], None]):
        self._node = node
        self._latest: Dict[str, Reading] = {}
        self._on_reading = on_reading
        self.arrivals = ArrivalTracker(streams)

    def _now_ns(self) -> int:
        return self._node.get_clock().now().nanoseconds

    def sample(self) -> Sample:
        """Return the latest reading of each measurement (None where none came yet)."""
        return Sample(**self._latest)

    def _put(self, stream: str, readings: Dict[str, Reading], now_ns: int) -> None:
        self._latest.update(readings)
        self.arrivals.arrived(stream, now_ns)
        self._on_reading()


class TopicsInput(_Input):
    """Four Float64 topics, stamped by arrival (see the module docstring)."""

    def __init__(self, node: Node, on_reading: Callable[[], None]):
        names = [t.name for t in interfaces.MEASUREMENT_TOPICS]
        super().__init__(node, names, on_reading)
        self.subscriptions = [
            node.create_subscription(
                Float64, topic.name,
                lambda msg, topic=topic.name, field=field: self._on_reading_msg(
                    topic, field, msg),
                qos_profile(topic.qos))
            for topic, field in zip(interfaces.MEASUREMENT_TOPICS, MEASUREMENT_FIELDS)]

    @property
    def streams(self) -> Tuple[str, ...]:
        """Return the input streams: the topic names, in the documented order."""
        return tuple(t.name for t in interfaces.MEASUREMENT_TOPICS)

    def _on_reading_msg(self, topic: str, field: str, msg: Float64) -> None:
        now = self._now_ns()
        self._put(topic, {field: Reading(float(msg.data), now * 1e-9)}, now)


class JointStateInput(_Input):
    """
    One JointState topic (see the module docstring).

    ``joints`` maps the roles ``trolley``, ``hoist``, ``sway`` to joint names;
    ``cable_offset_m`` and ``cable_scale`` turn the hoist joint's position into the
    cable length, m.
    """

    def __init__(self, node: Node, on_reading: Callable[[], None], *, topic: str,
                 joints: Dict[str, str], cable_offset_m: float, cable_scale: float):
        super().__init__(node, [topic], on_reading)
        self._topic = topic
        self._joints = dict(joints)
        self._offset, self._scale = cable_offset_m, cable_scale
        self._missing_reported = False
        self.subscriptions = [node.create_subscription(
            JointState, topic, self._on_joint_state, qos_profile(interfaces.SENSOR_QOS))]

    @property
    def streams(self) -> Tuple[str, ...]:
        """Return the input streams: the one JointState topic."""
        return (self._topic,)

    def readings(self, msg: JointState, stamp_s: float) -> Dict[str, Reading]:
        """Return the readings a JointState message holds (joints it lacks give none)."""
        index = {name: k for k, name in enumerate(msg.name)}

        def value(role: str, series) -> Optional[float]:
            k = index.get(self._joints[role])
            if k is None or k >= len(series):
                return None
            return float(series[k])

        out = {}
        for field, role, series, convert in (
                ('trolley_position_m', 'trolley', msg.position, None),
                ('trolley_velocity_mps', 'trolley', msg.velocity, None),
                ('cable_length_m', 'hoist', msg.position,
                 lambda p: self._offset + self._scale * p),
                ('sway_angle_rad', 'sway', msg.position, None),
                ('sway_rate_radps', 'sway', msg.velocity, None)):
            v = value(role, series)
            if v is None or (field == 'sway_rate_radps' and math.isnan(v)):
                continue  # no sway rate from this sensor: the law estimates it
            out[field] = Reading(convert(v) if convert else v, stamp_s)
        return out

    def _on_joint_state(self, msg: JointState) -> None:
        now = self._now_ns()
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        readings = self.readings(msg, (stamp_ns if stamp_ns else now) * 1e-9)
        lacking = [role for role, name in self._joints.items() if name not in msg.name]
        if lacking and not self._missing_reported:
            self._missing_reported = True
            self._node.get_logger().error(
                f'{self._topic}: no joint {", ".join(self._joints[r] for r in lacking)} '
                f'(parameters {", ".join(r + "_joint" for r in lacking)}); joints in the '
                f'message: {", ".join(msg.name) or "none"}')
        self._put(self._topic, readings, now)
