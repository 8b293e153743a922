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
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import install_signal_handlers, SignalHandlerOptions
from rclpy.task import Future

from ..core.errors import AntiswayError, ParameterError
from ..core.params import check_mapping, ParamSpec
from ..interfaces import QosSpec, TopicSpec

__all__ = ['qos_profile', 'message_class', 'allowed_text', 'parameter_descriptor',
           'declare_parameter_table', 'parameter_values', 'validate_parameter_updates',
           'usage_text', 'wants_help', 'run_node', 'EXIT_CONFIG_ERROR', 'MEASUREMENT_FIELDS']

#: Exit status of a node whose parameters are invalid at start-up.
EXIT_CONFIG_ERROR = 2
_RCLError = rclpy_implementation.RCLError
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


def _stop_requested(signum, frame) -> None:
    """Python's part of a stop signal once rclpy's handler has taken it: nothing."""


def run_node(make_node: Callable[[], Node], usage: str,
             args: Optional[Sequence[str]] = None, *,
             until: Optional[Callable[[Node], Future]] = None) -> int:
    """
    Run one node until Ctrl-C or shutdown; the body of every node's ``main()``.

    ``args`` is a full command line like ``sys.argv`` (the default), program name
    first.  ``-h``/``--help`` prints ``usage`` and returns 0 without starting ROS.  Invalid
    parameters are reported on stderr in one line (status EXIT_CONFIG_ERROR); Ctrl-C
    and SIGTERM end with status 0 and no traceback, also when more of them come during
    the clean-up.  ``until(node)`` may return a future
    whose completion also ends the run (the replay ends with its bag).
    """
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(usage)
        return 0
    node = None
    try:
        # A stop signal while the node and executor are built would leave them half made
        # (a recorder's bag open with no node to close it): until both exist a signal is
        # only noted, and rclpy's handlers are installed after.
        stop_signals = []
        previous = {signum: signal.signal(signum, lambda signum, _: stop_signals.append(signum))
                    for signum in _STOP_SIGNALS}
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
            node = make_node()
            executor = SingleThreadedExecutor()
            executor.add_node(node)
        finally:
            # rclpy's handlers shut the context down, so the executor stops between
            # callbacks, and then call the Python handler they found: one that does
            # nothing, so no KeyboardInterrupt lands inside a callback or the clean-up
            # (a bag half written or half closed) however often the signal comes.
            for signum in previous:
                signal.signal(signum, _stop_requested)
            install_signal_handlers(SignalHandlerOptions.ALL)
        if not stop_signals:
            if until is None:
                executor.spin()
            else:
                executor.spin_until_future_complete(until(node))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (_RCLError, RuntimeError):
        # rclpy's signal handler shuts the context down from its own thread; caught while
        # the executor builds its wait set or takes a message, that surfaces as an
        # RCLError or a RuntimeError from the bindings: a normal stop.
        if rclpy.ok():
            raise
    except AntiswayError as err:
        print(f'error: {err}', file=sys.stderr)
        return EXIT_CONFIG_ERROR
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
