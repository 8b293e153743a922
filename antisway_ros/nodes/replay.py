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
Replay a recorded run's measurements and targets to a controller.

``ros2 run antisway_ros replay BAG [--ros-args -p rate:=2.0]``

* Wall time (default): every message at its recorded time, the intervals divided by
  ``rate``.
* Sim time (``publish_clock:=true``): ``/clock`` carries the recorded times and the
  samples go out as fast as possible; the controller must run with ``use_sim_time``.
  With ``lockstep`` (the default) the next sample waits until the controller has
  answered a sample the recorded controller decided on (its decision record on
  ``antisway/state`` says which), as with the simulated gantry; after
  ``lockstep_timeout_s`` of wall time without an answer the replay goes on.

The measurements received at one recorded time go out together.  A target goes out
just before the sample whose step took it in the recorded run (on sim time a target
received during sample k was taken at step k+1; see
:func:`antisway_ros.bag.replay_offline.target_steps`).  The recorded bytes are
published as they are.  With ``record_commands:=DIR`` the commands and decision
records received back are written into a bag there, stamped with the playback time
(the recording's clock), for ``antisway_ros.bag.replay_offline.compare_commands``,
which pairs them with the recording by the records' sample stamps.
The node finishes after the last sample; ``main`` then exits.

``replay BAG --offline [--params-file FILE | --scenario FILE] [--tolerance MPS]``
starts no ROS at all: it runs :func:`antisway_ros.bag.replay_offline.replay_offline`,
the bag's measurements through the control law configured by a controller parameter
file (the ``antisway_controller`` or ``/**`` section) or a scenario's controller
section (default: the defaults), prints the comparison with the recorded commands and
exits 0 when they are identical, 1 when not, 2 on bad input.
"""

import argparse
from dataclasses import dataclass, replace
import math
import sys
from typing import List, Optional, Tuple

from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
import yaml

from .ros_common import declare_parameter_table, EXIT_CONFIG_ERROR, message_class
from .ros_common import qos_profile, run_node, usage_text, wants_help
from ..bag.reader import read_bag, resolve_topic
from ..bag.replay_offline import replay_offline, target_steps
from ..bag.writer import BagWriter
from ..core.config import CONTROLLER_PARAMETERS, ControllerConfig
from ..core.errors import AntiswayError, ParameterError
from ..core.params import ParamSpec
from ..core.scenario import Scenario
from ..decisions import Decisions
from ..interfaces import CLOCK, CONTROLLER_STATE, MEASUREMENT_TOPICS, TARGET_POSITION
from ..interfaces import VELOCITY_COMMAND

__all__ = ['ReplayNode', 'REPLAY_PARAMETERS', 'REPLAYED_TOPICS', 'controller_config_from_file',
           'main', 'offline_main']


#: What a replay publishes from the bag.
REPLAYED_TOPICS = MEASUREMENT_TOPICS + (TARGET_POSITION,)

REPLAY_PARAMETERS = (
    ParamSpec('bag', '', 'Bag folder to replay (the BAG argument)', runtime=False),
    ParamSpec('rate', 1.0, 'Wall-time playback speed, a multiple of the recorded speed', '',
              0.0, 1000.0, low_open=True, runtime=False),
    ParamSpec('publish_clock', False, 'Publish /clock with the recorded times and replay as '
              'fast as the controller follows (sim time)', runtime=False),
    ParamSpec('lockstep', True, 'With publish_clock: wait for the decision answering each '
              'sample the recorded controller decided on before the next', runtime=False),
    ParamSpec('lockstep_timeout_s', 1.0, 'Lockstep: wall time to wait for the command before '
              'going on', 's', 0.0, 60.0, low_open=True, runtime=False),
    ParamSpec('record_commands', '', 'Bag folder to record the received commands and '
              'decision records into (empty: none)', runtime=False),
)


@dataclass(frozen=True)
class _Step:
    """Messages published together at one recorded time (ns); a sample awaits a decision."""

    time_ns: int
    messages: Tuple[Tuple[str, bytes], ...]
    awaits_command: bool


def _decoded(bag, specs):
    """Return the bag (read raw) with the messages of ``specs`` deserialised."""
    return replace(bag, messages={
        spec.name: [(t, deserialize_message(data, message_class(spec))) for t, data in bag[spec]]
        for spec in specs if spec.name in bag.messages})


def _playlist(bag) -> List[_Step]:
    decoded = _decoded(bag, (TARGET_POSITION, CONTROLLER_STATE))
    decisions = Decisions.from_messages([msg for _, msg in decoded[CONTROLLER_STATE]],
                                        where=str(bag.path))
    decided = set(decisions.stamp_ns.tolist())
    by_time = {}
    for spec in MEASUREMENT_TOPICS:
        for t, data in bag[spec]:
            by_time.setdefault(t, []).append((spec.name, data))
    samples = [(t, 1, _Step(t, tuple(messages), t in decided))
               for t, messages in by_time.items()]
    # A target goes out before the sample whose step took it in the recorded run
    # (replay_offline.target_steps): before a sample of its own time, or after it.
    steps_ns = decisions.step_ns
    taken = target_steps(decoded, decisions)
    targets = [(t, 0 if k < len(steps_ns) and steps_ns[k] == t else 2,
                _Step(t, ((TARGET_POSITION.name, data),), False))
               for k, (t, data) in zip(taken, bag[TARGET_POSITION])]
    return [step for *_, step in sorted(targets + samples, key=lambda item: item[:2])]


class ReplayNode(Node):
    """Publish a bag's measurements and targets with their timing (see the module notes)."""

    def __init__(self, **kwargs):
        super().__init__('antisway_replay', **kwargs)
        values = declare_parameter_table(self, REPLAY_PARAMETERS)
        if not values['bag']:
            raise AntiswayError('replay: no bag given (ros2 run antisway_ros replay BAG)')
        bag = read_bag(values['bag'], REPLAYED_TOPICS + (CONTROLLER_STATE,), raw=True)
        self._steps = _playlist(bag)
        if not self._steps:
            raise AntiswayError(f'{bag.path}: no measurements to replay')
        self._rate = values['rate']
        self._sim_time = values['publish_clock']
        self._lockstep = self._sim_time and values['lockstep']
        self._next = 0
        self._awaiting = False  # lockstep: a sample is out, its decision not yet in
        self._lockstep_timeouts = 0
        self._playback_ns = self._steps[0].time_ns
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._wall_start_ns: Optional[int] = None
        self.finished = Future()

        self._publishers_by_topic = {
            spec.name: self.create_publisher(message_class(spec), spec.name,
                                             qos_profile(spec.qos))
            for spec in REPLAYED_TOPICS}
        self._clock_pub = (self.create_publisher(ClockMsg, CLOCK.name, qos_profile(CLOCK.qos))
                           if self._sim_time else None)
        self._commands = None
        if values['record_commands']:
            self._commands = BagWriter(values['record_commands'], custom_data={
                'antisway_ros.replay_of': str(bag.path)})
            self._answer_topics = {
                spec.name: self._commands.add_topic(
                    resolve_topic(spec.name, self.get_namespace()), spec.type, spec.qos)
                for spec in (VELOCITY_COMMAND, CONTROLLER_STATE)}
        self._answer_subs = [
            self.create_subscription(message_class(spec), spec.name,
                                     lambda data, name=spec.name: self._on_answer(name, data),
                                     qos_profile(spec.qos), raw=True)
            for spec in (VELOCITY_COMMAND, CONTROLLER_STATE)]
        self._timer = self.create_timer(0.0, self._on_timer, clock=self._wall)
        self._watchdog = self.create_timer(values['lockstep_timeout_s'], self._on_watchdog,
                                           clock=self._wall, autostart=False)
        mode = ('sim time, lockstep' if self._lockstep else 'sim time' if self._sim_time
                else f'wall time x{self._rate:g}')
        self.get_logger().info(f'replaying {len(self._steps)} steps of {bag.path} ({mode})')

    @property
    def published_steps(self) -> int:
        """Return the number of steps published so far."""
        return self._next

    @property
    def lockstep_timeouts(self) -> int:
        """Return how often lockstep went on without a command."""
        return self._lockstep_timeouts

    def _due_wall_ns(self, step: _Step) -> int:
        return self._wall_start_ns + round((step.time_ns - self._steps[0].time_ns) / self._rate)

    def _on_timer(self) -> None:
        if self._sim_time:
            self._publish_next()
            return
        now = self._wall.now().nanoseconds
        if self._wall_start_ns is None:
            self._wall_start_ns = now
        while self._next < len(self._steps) and self._due_wall_ns(self._steps[self._next]) <= now:
            self._publish_next()
        if self._next < len(self._steps):
            # Sleep until the next step is due instead of polling.
            self._timer.timer_period_ns = max(0, self._due_wall_ns(self._steps[self._next]) - now)
            self._timer.reset()

    def _publish_next(self) -> None:
        step = self._steps[self._next]
        self._next += 1
        self._playback_ns = step.time_ns
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=Time(sec=step.time_ns // 10**9,
                                                        nanosec=step.time_ns % 10**9)))
        for topic, data in step.messages:
            self._publishers_by_topic[topic].publish(data)
        if self._lockstep and step.awaits_command:
            self._awaiting = True
            self._timer.cancel()
            self._watchdog.reset()
        elif self._next == len(self._steps):
            self._finish()

    def _go_on(self) -> None:
        self._awaiting = False
        self._watchdog.cancel()
        if self._next == len(self._steps):
            self._finish()
        else:
            self._timer.reset()

    def _on_answer(self, topic: str, data: bytes) -> None:
        if self._commands is not None and not self._commands.closed:
            self._commands.write(self._answer_topics[topic], data, self._playback_time_ns())
        if self._awaiting and topic == CONTROLLER_STATE.name:
            self._go_on()

    def _playback_time_ns(self) -> int:
        if self._sim_time or self._wall_start_ns is None:
            return self._playback_ns
        elapsed = self._wall.now().nanoseconds - self._wall_start_ns
        return self._steps[0].time_ns + round(elapsed * self._rate)

    def _on_watchdog(self) -> None:
        if self._awaiting:
            self._lockstep_timeouts += 1
            self.get_logger().warning(
                f'no decision within the lockstep timeout after t = '
                f'{self._playback_ns * 1e-9:.3f} s; going on', throttle_duration_sec=5.0)
            self._go_on()

    def _finish(self) -> None:
        self._timer.cancel()
        self._watchdog.cancel()
        self.get_logger().info(f'replay finished: {self._next} steps'
                               + (f', {self._lockstep_timeouts} lockstep timeouts'
                                  if self._lockstep else ''))
        if not self.finished.done():
            self.finished.set_result(self._next)

    def close(self) -> None:
        """Close the command bag, if any (the answer to the last step may still come)."""
        if self._commands is not None:
            self._commands.close()

    def destroy_node(self) -> None:
        """Close the command bag, then destroy the node."""
        self.close()
        super().destroy_node()


USAGE = usage_text(
    'replay BAG',
    'Republish the measurements and targets of a recorded run with their timing, scaled\n'
    'by rate, or on sim time (publish_clock) in lockstep with the controller; optionally\n'
    'record the commands and decisions received back.  Exits after the last sample.\n'
    'replay BAG --offline [--params-file FILE | --scenario FILE]: the regression check\n'
    'without ROS (replay BAG --offline --help).',
    REPLAY_PARAMETERS, (VELOCITY_COMMAND, CONTROLLER_STATE), REPLAYED_TOPICS + (CLOCK,))

#: Sections of a ROS parameter file that configure the controller, in the order they
#: apply (a node's own section overrides the wildcard).
_PARAMS_SECTIONS = ('/**', '**', 'antisway_controller', '/antisway_controller')
_LAW_PARAMETERS = {spec.name for spec in CONTROLLER_PARAMETERS}


def controller_config_from_file(path: str) -> ControllerConfig:
    """
    Return the law's configuration from a controller parameter file (ROS YAML).

    Takes the ``ros__parameters`` of the ``/**`` and ``antisway_controller`` sections
    (the node's own over the wildcard); the node's other parameters (timeouts,
    ``use_sim_time``) are not the law's and are left out.  Raises ParameterError naming
    the file and the problem.
    """
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except OSError as err:
        raise ParameterError(f'{path}: cannot read parameter file ({err.strerror})') from None
    except yaml.YAMLError:
        raise ParameterError(f'{path}: not valid YAML') from None
    if not isinstance(document, dict):
        raise ParameterError(f'{path}: not a ROS parameter file (expected '
                             'antisway_controller: ros__parameters: ...)')
    sections = [document[key] for key in _PARAMS_SECTIONS if key in document]
    if not sections:
        raise ParameterError(f'{path}: no antisway_controller or /** section (has: '
                             f'{", ".join(map(str, document)) or "nothing"})')
    values = {}
    for section in sections:
        parameters = section.get('ros__parameters') if isinstance(section, dict) else None
        if not isinstance(parameters, dict):
            raise ParameterError(f'{path}: a section without a ros__parameters mapping')
        values.update({k: v for k, v in parameters.items() if k in _LAW_PARAMETERS})
    try:
        return ControllerConfig.from_mapping(values)
    except ParameterError as err:
        raise ParameterError(f'{path}: {err}') from None


def _tolerance(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f'must be a finite number >= 0, got {text}')
    return value


def offline_main(args) -> int:
    """Run ``replay BAG --offline ...`` (``args`` without the program name); return the status."""
    parser = argparse.ArgumentParser(
        prog='replay', description='Offline regression check, no ROS: feed the measurements '
        'and targets of a recorded run into a fresh control law and compare its commands '
        'with the recorded ones.  Exit status 0: identical, 1: they differ, 2: bad input.')
    parser.add_argument('bag', metavar='BAG', help='bag folder of the recorded run')
    parser.add_argument('--offline', action='store_true', required=True,
                        help='replay through the law here instead of to a controller node')
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--params-file', metavar='FILE', help='controller parameter file '
                        '(ROS YAML, e.g. config/controller.yaml) of the law under test')
    source.add_argument('--scenario', metavar='FILE', help='scenario file whose controller '
                        'section configures the law (what the demo ran with)')
    parser.add_argument('--tolerance', type=_tolerance, default=1e-9, metavar='MPS',
                        help='largest |difference| counted as equal, m/s (default 1e-9)')
    options = parser.parse_args(args)
    try:
        if options.params_file:
            config = controller_config_from_file(options.params_file)
        elif options.scenario:
            config = Scenario.load(options.scenario).controller
        else:
            config = ControllerConfig()
        report = replay_offline(options.bag, config, tolerance_mps=options.tolerance)
    except AntiswayError as err:
        print(f'error: {err}', file=sys.stderr)
        return EXIT_CONFIG_ERROR
    print(f'{options.bag}: {report.summary()}')
    return 0 if report.identical else 1


def main(args=None) -> int:
    """Replay the bag given as first argument until its end or Ctrl-C; return the status."""
    argv = list(sys.argv if args is None else args)
    user_args = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '--offline' in user_args:
        return offline_main(user_args)
    if wants_help(argv):
        print(USAGE)
        return 0
    overrides = [Parameter('bag', value=user_args[0])] if user_args else []
    return run_node(lambda: ReplayNode(parameter_overrides=overrides), USAGE, argv,
                    until=lambda node: node.finished)


if __name__ == '__main__':
    sys.exit(main())
