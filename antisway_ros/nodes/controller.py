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
The anti-sway controller node: ``ros2 run antisway_ros controller``.

A thin adapter around :class:`antisway_ros.core.law.AntiSwayController`: it turns the
four sensor topics into :class:`~antisway_ros.core.plant.Measurements`, ROS parameters
into a :class:`~antisway_ros.core.config.ControllerConfig`, and the law's output into
the velocity command, the controller state, the mode and ``/diagnostics``.

Step trigger: the law is stepped once a fresh, accepted message has arrived on every
one of the four measurement topics since the last step (a complete sample), at the
node clock's time.  The simulated gantry publishes the four once per sample, so the
controller steps once per sample; with ``use_sim_time`` the run is deterministic.
A second reading on a topic before the sample is complete means the sample lost a
reading (dropped, or rejected): that sample is discarded and a new one starts with
this reading, so a stepped sample never mixes readings of two instants.  The four
sensors must therefore come at one common rate.

Bad input never reaches the law: a non-finite reading, or a cable length outside
[cable_min_m, cable_max_m], is dropped with a throttled warning and counted per topic;
its sample stays incomplete.  A topic with no accepted reading for
``measurement_timeout_s`` stops the drive (command 0, mode fault, ERROR diagnostic
naming the topic).  The next complete sample resumes control: the law is restarted
from the measured state and goes on to the target it had.

Every command comes with its decision record on ``antisway/state``
(:mod:`antisway_ros.decisions`): the law's state and the stamp of the sample it
decided on (the arrival time of the reading that completed it), the timeout's stop
included.
"""

import math
from typing import Dict, List, Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, String

from .ros_common import (declare_parameter_table, MEASUREMENT_FIELDS, qos_profile, run_node,
                         usage_text, validate_parameter_updates)
from .. import interfaces
from ..core.config import CONTROLLER_PARAMETERS, ControllerConfig
from ..core.errors import ParameterError
from ..core.law import AntiSwayController, ControlOutput, Mode
from ..core.params import ParamSpec
from ..core.plant import Measurements
from ..decisions import RECORD_FIELDS, state_record

__all__ = ['ControllerNode', 'NODE_PARAMETERS', 'PARAMETERS', 'main']

#: Parameters of the node itself (the law's are CONTROLLER_PARAMETERS).
NODE_PARAMETERS = (
    ParamSpec('diagnostics_rate_hz', 1.0, 'Rate of the status report on /diagnostics', 'Hz',
              0.0, 100.0, low_open=True, runtime=False),
)
PARAMETERS = CONTROLLER_PARAMETERS + NODE_PARAMETERS

_CABLE = MEASUREMENT_FIELDS.index('cable_length_m')
_WARN_PERIOD_S = 1.0

USAGE = usage_text(
    'controller', 'Time-optimal anti-sway controller of a gantry crane (node '
    'antisway_controller). Steps once per complete sensor sample.', PARAMETERS,
    subscribes=interfaces.MEASUREMENT_TOPICS + (interfaces.TARGET_POSITION,),
    publishes=(interfaces.VELOCITY_COMMAND, interfaces.CONTROLLER_STATE,
               interfaces.CONTROLLER_MODE, interfaces.DIAGNOSTICS))


def controller_config(values: Dict[str, object]) -> ControllerConfig:
    """Build the law's configuration from the node's parameter values (ParameterError)."""
    return ControllerConfig.from_mapping({s.name: values[s.name] for s in CONTROLLER_PARAMETERS})


class ControllerNode(Node):
    """
    ROS adapter of the anti-sway law (node name ``antisway_controller``).

    Keyword arguments go to :class:`rclpy.node.Node` (``context``,
    ``parameter_overrides``, ...).  Raises ParameterError when a parameter override is
    invalid.
    """

    def __init__(self, **kwargs):
        super().__init__('antisway_controller', **kwargs)
        values = declare_parameter_table(self, PARAMETERS)
        self._config = controller_config(values)
        self._timeout_ns = int(self._config.measurement_timeout_s * 1e9)
        self._law = AntiSwayController(self._config)
        validate_parameter_updates(self, PARAMETERS, controller_config, self._reconfigure)

        count = len(interfaces.MEASUREMENT_TOPICS)
        self._latest: List[float] = [math.nan] * count
        self._seen: List[bool] = [False] * count     # read (accepted or not) in this sample
        self._fresh: List[bool] = [False] * count    # accepted in this sample
        self._incomplete_samples = 0
        self._last_accepted_ns: List[Optional[int]] = [None] * count
        self._arrival_ns: List[int] = [0] * count    # clock time of each fresh reading
        self._last_step_ns: Optional[int] = None
        self._period_ns = math.nan                   # running estimate of the sample period
        self._rejected: List[int] = [0] * count
        self._rejected_reported = 0
        self._watch_since_ns: Optional[int] = None
        self._stale: tuple = ()
        self._target_m = math.nan
        self._mode: Optional[str] = None
        self._command_mps = 0.0
        self._steps = 0

        self._command_pub = self.create_publisher(
            Float64, interfaces.VELOCITY_COMMAND.name,
            qos_profile(interfaces.VELOCITY_COMMAND.qos))
        self._state_pub = self.create_publisher(
            Float64MultiArray, interfaces.CONTROLLER_STATE.name,
            qos_profile(interfaces.CONTROLLER_STATE.qos))
        self._mode_pub = self.create_publisher(
            String, interfaces.CONTROLLER_MODE.name, qos_profile(interfaces.CONTROLLER_MODE.qos))
        self._diagnostics_pub = self.create_publisher(
            DiagnosticArray, interfaces.DIAGNOSTICS.name, qos_profile(interfaces.DIAGNOSTICS.qos))

        self._target_sub = self.create_subscription(
            Float64, interfaces.TARGET_POSITION.name, self._on_target,
            qos_profile(interfaces.TARGET_POSITION.qos))
        self._topic_loggers = []
        self._measurement_subs = []
        for index, topic in enumerate(interfaces.MEASUREMENT_TOPICS):
            self._topic_loggers.append(self.get_logger().get_child(topic.name.split('/')[-1]))
            self._measurement_subs.append(self.create_subscription(
                Float64, topic.name,
                lambda msg, index=index: self._on_measurement(index, msg),
                qos_profile(topic.qos)))

        self._watchdog = self.create_timer(self._config.measurement_timeout_s / 4.0,
                                           self._check_staleness)
        self._diagnostics_timer = self.create_timer(1.0 / values['diagnostics_rate_hz'],
                                                    self._publish_diagnostics)
        self._publish_mode(Mode.IDLE.value)

    # -- read-only views (for tests and the demo) ---------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Return the configuration last applied (a running move keeps its own to its end)."""
        return self._config

    @property
    def target_position_m(self) -> float:
        """Return the accepted target, m (NaN before the first one)."""
        return self._target_m

    @property
    def mode(self) -> str:
        """Return the mode last published on the mode topic."""
        return self._mode

    @property
    def rejected_counts(self) -> Dict[str, int]:
        """Return the rejected readings per measurement topic name."""
        return {t.name: n for t, n in zip(interfaces.MEASUREMENT_TOPICS, self._rejected)}

    @property
    def stale_topics(self) -> tuple:
        """Return the names of the timed-out measurement topics (empty: all live)."""
        return self._stale

    # -- inputs ------------------------------------------------------------------------
    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_target(self, msg: Float64) -> None:
        t = self._now_ns() * 1e-9
        if self._set_law_target(msg.data, t):
            self.get_logger().info(f'target {self._target_m:g} m accepted at t = {t:.3f} s')

    def _set_law_target(self, position_m: float, t: float) -> bool:
        try:
            self._law.set_target(position_m, t)
        except ParameterError as err:
            self.get_logger().error(f'target {position_m!r} m refused: {err}; keeping the '
                                    f'previous target ({self._target_m:g} m)')
            return False
        self._target_m = float(position_m)
        return True

    def _measurement_problem(self, index: int, value: float) -> Optional[str]:
        if not math.isfinite(value):
            return f'non-finite reading {value!r}'
        if index == _CABLE:
            low, high = self._config.cable_min_m, self._config.cable_max_m
            if not low <= value <= high:
                return (f'cable length {value:g} m outside [{low:g}, {high:g}] m '
                        '(cable_min_m, cable_max_m)')
        return None

    def _new_sample(self) -> None:
        self._seen = [False] * len(self._seen)
        self._fresh = [False] * len(self._fresh)

    def _on_measurement(self, index: int, msg: Float64) -> None:
        if self._seen[index]:
            self._incomplete_samples += 1
            self._new_sample()
        self._seen[index] = True
        value = msg.data
        problem = self._measurement_problem(index, value)
        if problem is not None:
            self._rejected[index] += 1
            self._topic_loggers[index].warning(
                f'{interfaces.MEASUREMENT_TOPICS[index].name}: {problem} rejected '
                f'({self._rejected[index]} so far)', throttle_duration_sec=_WARN_PERIOD_S)
            return
        now = self._now_ns()
        self._latest[index] = value
        self._fresh[index] = True
        self._arrival_ns[index] = now
        self._last_accepted_ns[index] = now
        if all(self._fresh):
            # One sample's readings arrive together.  After a topic fell silent the
            # others' readings of an earlier sample may still be waiting: the returning
            # reading must not complete them, so readings older than half a sample
            # period are dropped and the sample waits for their fresh successors.
            if math.isfinite(self._period_ns):
                oldest_ok = now - 0.5 * self._period_ns
                old = [i for i in range(len(self._fresh)) if self._arrival_ns[i] < oldest_ok]
                if old:
                    for i in old:
                        self._fresh[i] = self._seen[i] = False
                    return
            self._step()

    # -- the law -----------------------------------------------------------------------
    def _step(self) -> None:
        now = self._now_ns()
        t = now * 1e-9
        if self._last_step_ns is not None and now > self._last_step_ns:
            interval = now - self._last_step_ns
            # A step after a gap says nothing about the period: keep the estimate.
            if math.isnan(self._period_ns):
                self._period_ns = float(interval)
            elif interval < 3.0 * self._period_ns:
                self._period_ns += 0.1 * (interval - self._period_ns)
        self._last_step_ns = now
        self._new_sample()
        if self._stale:
            self.get_logger().info(f'measurements back on every topic at t = {t:.3f} s; '
                                   'resuming control')
            self._stale = ()
            # The drive was stopped behind the law's back: restart it from the measured
            # state, on to the target it had.
            self._law.reset()
            if math.isfinite(self._target_m):
                self._set_law_target(self._target_m, t)
        sample = Measurements(**dict(zip(MEASUREMENT_FIELDS, self._latest)))
        output = self._law.step(sample, t)
        self._steps += 1
        # The sample's stamp: the arrival of the reading that completed it.
        self._publish_output(output, max(self._arrival_ns), now)

    def _publish_output(self, output: ControlOutput, sample_stamp_ns: int,
                        step_ns: int) -> None:
        self._command_mps = float(output.velocity_command_mps)
        self._command_pub.publish(Float64(data=self._command_mps))
        state = Float64MultiArray(data=state_record(output, sample_stamp_ns, step_ns))
        fields = len(RECORD_FIELDS)
        state.layout.dim = [MultiArrayDimension(label=','.join(RECORD_FIELDS), size=fields,
                                                stride=fields)]
        self._state_pub.publish(state)
        self._publish_mode(output.mode.value)

    def _publish_mode(self, mode: str) -> None:
        if mode != self._mode:
            self._mode = mode
            self._mode_pub.publish(String(data=mode))

    def _reconfigure(self, config: ControllerConfig) -> None:
        self._law.reconfigure(config)
        self._config = config
        self.get_logger().info('parameters updated: in force now when idle, else from the '
                               'end of the current move')

    # -- supervision -------------------------------------------------------------------
    def _check_staleness(self) -> None:
        now = self._now_ns()
        if self._watch_since_ns is None:
            # The first tick on a valid clock: topics never heard from are counted from here.
            self._watch_since_ns = now
        stale = tuple(
            topic.name for topic, last in zip(interfaces.MEASUREMENT_TOPICS,
                                              self._last_accepted_ns)
            if now - (self._watch_since_ns if last is None else last) > self._timeout_ns)
        if stale and stale != self._stale:
            newly_stale = not self._stale
            self._stale = stale
            self._new_sample()
            self.get_logger().error(f'no accepted measurement for more than '
                                    f'{self._timeout_ns * 1e-9:g} s on {", ".join(stale)}; '
                                    'drive stopped (fault)')
            if newly_stale:
                # Command 0 with its record, on the newest reading the node had.
                accepted = [ns for ns in self._last_accepted_ns if ns is not None]
                self._publish_output(ControlOutput(0.0, Mode.FAULT,
                                                   target_position_m=self._target_m),
                                     max(accepted) if accepted else now, now)

    def _publish_diagnostics(self) -> None:
        rejected_total = sum(self._rejected)
        new_rejections = rejected_total - self._rejected_reported
        self._rejected_reported = rejected_total
        if self._stale:
            level = DiagnosticStatus.ERROR
            message = 'stale measurements: ' + ', '.join(self._stale)
        elif self._mode == Mode.FAULT.value:
            level = DiagnosticStatus.ERROR
            message = 'law in fault: measurements missing, drive stopped'
        elif new_rejections:
            level = DiagnosticStatus.WARN
            message = f'{new_rejections} measurement(s) rejected since the last report'
        else:
            level = DiagnosticStatus.OK
            message = f'mode {self._mode}'
        values = [
            KeyValue(key='mode', value=str(self._mode)),
            KeyValue(key='target_position_m', value=f'{self._target_m:g}'),
            KeyValue(key='last_command_mps', value=f'{self._command_mps:g}'),
            KeyValue(key='steps', value=str(self._steps)),
            KeyValue(key='incomplete_samples', value=str(self._incomplete_samples)),
            KeyValue(key='stale_topics', value=','.join(self._stale)),
        ]
        values += [KeyValue(key=f'rejected {topic.name}', value=str(n))
                   for topic, n in zip(interfaces.MEASUREMENT_TOPICS, self._rejected)]
        status = DiagnosticStatus(level=level, name=f'{self.get_name()}: anti-sway law',
                                  hardware_id='gantry', message=message, values=values)
        report = DiagnosticArray(status=[status])
        report.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(report)


def main(args=None) -> int:
    """Run the controller node until Ctrl-C (``--help`` lists topics and parameters)."""
    return run_node(ControllerNode, USAGE, args)
