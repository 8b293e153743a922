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
Helpers shared by the nodes: QoS and parameter translation, usage text, the runner.

The interface description (:mod:`antisway_ros.interfaces`) and the parameter tables
(:class:`antisway_ros.core.params.ParamSpec`) are plain data; this module turns them
into rclpy objects, so every node declares its parameters and topics the same way.
"""

import importlib
import signal
import sys
from typing import Any, Callable, Dict, List, Optional, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from ..core.errors import AntiswayError, ParameterError
from ..core.params import check_mapping, ParamSpec
from ..interfaces import QosSpec, TopicSpec

__all__ = ['qos_profile', 'message_class', 'allowed_text', 'parameter_descriptor',
           'declare_parameter_table', 'parameter_values', 'validate_parameter_updates',
           'usage_text', 'wants_help', 'run_node', 'unknown_parameters', 'init_error',
           'publish_when_matched', 'EXIT_CONFIG_ERROR', 'MEASUREMENT_FIELDS']

#: Exit status of a node whose parameters are invalid at start-up.
EXIT_CONFIG_ERROR = 2
_RCLError = rclpy_implementation.RCLError
_UnknownROSArgsError = rclpy_implementation.UnknownROSArgsError
#: How often the executor looks for a noted stop signal, s.
_SIGNAL_POLL_S = 0.05
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: The Measurements field carried by each topic of interfaces.MEASUREMENT_TOPICS, in order.
MEASUREMENT_FIELDS = ('sway_angle_rad', 'trolley_velocity_mps', 'trolley_position_m',
                      'cable_length_m')


def qos_profile(spec: QosSpec) -> QoSProfile:
    """Return the rclpy QoS profile of a QosSpec (keep-last history of ``spec.depth``)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=(ReliabilityPolicy.RELIABLE if spec.reliable
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local
                    else DurabilityPolicy.VOLATILE))


def message_class(topic: TopicSpec) -> type:
    """Return the message class named by ``topic.type`` (``pkg/msg/Name``)."""
    package, _, name = topic.type.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def allowed_text(spec: ParamSpec) -> str:
    """Return the allowed values of a parameter in words (descriptor, --help, YAML)."""
    if spec.kind is str and not spec.choices:
        return 'any text'
    if spec.kind is int and spec.low is not None and spec.high is not None:
        return f'[{int(spec.low)}, {int(spec.high)}]' + (f' {spec.unit}' if spec.unit else '')
    return spec.range_text() + (' or .inf' if spec.allow_inf else '')


def parameter_descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """
    Return the ParameterDescriptor of a ParamSpec.

    The description carries the unit and the allowed range; numeric ranges become
    FloatingPointRange / IntegerRange with step 0 (any value, no grid).  An open lower
    bound, or a float range that also admits +inf, cannot be expressed by a ROS range,
    so the node's validation enforces those (``additional_constraints`` says so).
    """
    unit = f' [{spec.unit}]' if spec.unit else ''
    descriptor = ParameterDescriptor(
        name=spec.name,
        description=f'{spec.description}{unit}',
        additional_constraints=f'allowed: {allowed_text(spec)}',
        read_only=not spec.runtime)
    if spec.low is not None and spec.high is not None:
        if spec.kind is float and not spec.allow_inf:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high),
                                   step=0.0)]
        elif spec.kind is int:
            low = int(spec.low) + (1 if spec.low_open else 0)
            descriptor.integer_range = [
                IntegerRange(from_value=low, to_value=int(spec.high), step=0)]
    return descriptor


def declare_parameter_table(node: Node, specs: Sequence[ParamSpec]) -> Dict[str, Any]:
    """
    Declare every parameter of a table on ``node`` and return the validated values.

    Raises ParameterError naming the parameter and its allowed range when an override
    (``--ros-args -p``, a params file, ``parameter_overrides``) has the wrong type or
    is outside the range.
    """
    for spec in specs:
        try:
            node.declare_parameter(spec.name, spec.default, parameter_descriptor(spec))
        except InvalidParameterTypeException as err:
            hint = ' (write floats with a decimal point, e.g. 1.0)' if spec.kind is float else ''
            raise ParameterError(f'{node.get_name()}: parameter {spec.name} must be a '
                                 f'{spec.kind.__name__} in {spec.range_text()}{hint}: '
                                 f'{err}') from None
        except InvalidParameterValueException as err:
            raise ParameterError(f'{node.get_name()}: parameter {spec.name} must be in '
                                 f'{spec.range_text()}: {err}') from None
    return check_mapping(specs, parameter_values(node, specs), where=f'{node.get_name()}: ')


def parameter_values(node: Node, specs: Sequence[ParamSpec]) -> Dict[str, Any]:
    """Return the current values of a table's parameters on ``node``."""
    return {spec.name: node.get_parameter(spec.name).value for spec in specs}


def validate_parameter_updates(node: Node, specs: Sequence[ParamSpec],
                               validate: Callable[[Dict[str, Any]], Any],
                               apply: Callable[[Any], None]) -> None:
    """
    Validate every parameter update as a whole snapshot and apply it once it is set.

    ``validate(values)`` gets the table's values as they would be after the update and
    returns the snapshot object or raises ParameterError; the update is then refused
    with that text as the reason and the running values stay unchanged.  After a
    successful update, ``apply(snapshot)`` gets the snapshot built from the new values.
    Parameters outside the table (``use_sim_time``, ...) pass through untouched.
    """
    names = {spec.name for spec in specs}

    def candidate(parameters: List[Parameter]) -> Dict[str, Any]:
        values = parameter_values(node, specs)
        values.update({p.name: p.value for p in parameters if p.name in names})
        return values

    def on_set(parameters: List[Parameter]) -> SetParametersResult:
        if not any(p.name in names for p in parameters):
            return SetParametersResult(successful=True)
        try:
            check_mapping(specs, candidate(parameters))
            validate(candidate(parameters))
        except ParameterError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def post_set(parameters: List[Parameter]) -> None:
        if any(p.name in names for p in parameters):
            apply(validate(parameter_values(node, specs)))

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)


def usage_text(executable: str, summary: str, specs: Sequence[ParamSpec],
               subscribes: Sequence[TopicSpec], publishes: Sequence[TopicSpec]) -> str:
    """Return the ``--help`` text of a node: topics and parameters with units and ranges."""
    lines = [f'usage: ros2 run antisway_ros {executable} [--ros-args ...]', '', summary, '',
             'subscribes:']
    lines += [f'  {t.name:<28} {t.type:<36} {t.unit}' for t in subscribes]
    lines += ['', 'publishes:']
    lines += [f'  {t.name:<28} {t.type:<36} {t.unit}' for t in publishes]
    lines += ['', 'parameters (--ros-args -p name:=value, or --params-file FILE):']
    for spec in specs:
        mode = '' if spec.runtime else ', read-only'
        lines.append(f'  {spec.name} = {spec.default!r}  ({allowed_text(spec)}{mode})')
        lines.append(f'      {spec.description}')
    return '\n'.join(lines)


def wants_help(args: Sequence[str]) -> bool:
    """Return True if ``-h``/``--help`` appears in a command line before any ``--ros-args``."""
    args = list(args)
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    return '-h' in args or '--help' in args


def publish_when_matched(node: Node, publisher, msg, *, poll_s: float = 0.01) -> None:
    """
    Publish ``msg`` once ``publisher`` has a subscriber (polled on a wall timer).

    A volatile topic (the target) keeps nothing for a late joiner: a message
    published before discovery matched the subscriber is lost.
    """
    timer = None

    def poll():
        if publisher.get_subscription_count() > 0:
            node.destroy_timer(timer)
            publisher.publish(msg)

    timer = node.create_timer(poll_s, poll, clock=Clock(clock_type=ClockType.STEADY_TIME))


def init_error(argv: Sequence[str], *, context=None) -> Optional[str]:
    """
    Initialise rclpy (no signal handlers of its own); return None, or the start-up error.

    rclpy's own text is kept: which params file, why and at which line, or the unknown
    ``--ros-args`` arguments.  The caller prints it and exits non-zero.
    """
    try:
        rclpy.init(args=list(argv), context=context,
                   signal_handler_options=SignalHandlerOptions.NO)
    except _UnknownROSArgsError as err:
        return f'error: unknown --ros-args argument(s) {err}'
    except _RCLError as err:
        return f'error: {err}'.rstrip()
    return None


def unknown_parameters(node: Node) -> List[str]:
    """
    Return the parameter names given to ``node`` (params file, ``-p``) that it never declared.

    rclpy keeps every override meant for a node and silently ignores the ones it does
    not declare: a misspelt name in a params file would run the default.
    """
    # rclpy has no public view of the overrides it was given for this node.
    overrides = getattr(node, '_parameter_overrides', {})
    return sorted(name for name in overrides if not node.has_parameter(name))


def run_node(make_node: Callable[[], Node], usage: str,
             args: Optional[Sequence[str]] = None, *,
             until: Optional[Callable[[Node], Future]] = None) -> int:
    """
    Run one node until Ctrl-C, SIGTERM or shutdown; the body of every node's ``main()``.

    ``args`` is a full command line like ``sys.argv`` (the default), program name
    first.  ``-h``/``--help`` prints ``usage`` and returns 0 without starting ROS.
    Start-up errors are reported on stderr in one line and end with status
    EXIT_CONFIG_ERROR: invalid parameters, rclpy's own message (file and line) for an
    unreadable params file or a bad ``--ros-args`` flag, and parameter names the node
    does not have.  Ctrl-C and SIGTERM end with status 0 and no traceback; before the
    node is destroyed its ``stop_drive()``, if it has one, runs with ROS still up (the
    controller commands 0).  ``until(node)`` may return a future whose completion also
    ends the run (the replay ends with its bag).
    """
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(usage)
        return 0
    node = None
    # rclpy's own signal handlers shut the context down at once, so nothing could be
    # published after a signal: here a signal is only noted, and the executor, polled,
    # ends its loop; the node then stops with ROS still up.  A signal while the node
    # is built is noted too (a recorder's bag must not be left half made).
    stop_signals = []
    previous = {signum: signal.signal(signum, lambda signum, _: stop_signals.append(signum))
                for signum in _STOP_SIGNALS}
    try:
        error = init_error(argv)
        if error is not None:
            print(error, file=sys.stderr)
            return EXIT_CONFIG_ERROR
        node = make_node()
        unknown = unknown_parameters(node)
        if unknown:
            raise ParameterError(f'{node.get_name()}: unknown parameter(s) '
                                 f'{", ".join(unknown)} (see --help for the known ones)')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        future = until(node) if until is not None else None
        while not stop_signals and rclpy.ok() and not (future is not None and future.done()):
            executor.spin_once(timeout_sec=_SIGNAL_POLL_S)
        stop = getattr(node, 'stop_drive', None)
        if stop is not None and rclpy.ok():
            stop()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except AntiswayError as err:
        print(f'error: {err}', file=sys.stderr)
        return EXIT_CONFIG_ERROR
    finally:
        # The handlers that only take note stay until the node is destroyed: a second
        # Ctrl-C while the recorder closes its bag must not interrupt the close.
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
    return 0
