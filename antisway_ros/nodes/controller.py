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

A thin adapter around :class:`antisway_ros.core.law.AntiSwayController`: an input
adapter (:mod:`~antisway_ros.nodes.inputs`) turns sensor messages into stamped
readings, ROS parameters become a :class:`~antisway_ros.core.config.ControllerConfig`,
and an output adapter (:mod:`~antisway_ros.nodes.outputs`) sends the law's set-point;
the node publishes the controller state, the mode and ``/diagnostics``.

Lifecycle (a managed node, ``rclpy.lifecycle``)
-----------------------------------------------
* **unconfigured**: parameters declared and range-checked, nothing commanded.
* **configure**: the parameters are validated as a whole and the law is built.
* **activate**: refused while another node publishes on the command topic; from now on
  the node steps the law and commands the drive, and takes targets.
* **deactivate**: a controlled stop: the law brakes the load to rest without sway
  (:meth:`~antisway_ros.core.law.AntiSwayController.stop`), commands 0 and then stops
  commanding.  Targets are ignored from the deactivate on.
* **cleanup / shutdown**: 0 is sent if the drive may be moving; the law is closed.

``autostart: true`` configures and activates at start-up (simulation, demos).

Operator services (``std_srvs/Trigger``): ``~/stop`` (controlled stop, target
dropped), ``~/emergency_stop`` (0 at once, latched as a fault), ``~/reset_fault``.
A fault (a measurement stale beyond its limit, an emergency stop, a second controller
on the command topic) latches in the law: command 0, mode ``fault``, until
``~/reset_fault`` (``auto_resume: true`` resumes once the cause is gone, except after
an emergency stop or a second controller).

Every command comes with its decision record on ``antisway/state``
(:mod:`antisway_ros.decisions`): the law's state and the stamp of the newest reading
the step decided on.

Control clock
-------------
The law is stepped on the node's own timer at ``control_rate_hz`` with the latest
reading of each measurement and its stamp; the law's sample gate judges each reading's
age against a limit scaled to that sensor's own rate.  In real time a tick steps at
once.  On sim time (``use_sim_time``) the timer runs on ``/clock``, and a tick waits
until every input whose next reading is due by the tick (by its measured period) has
delivered it, so a lockstep simulation steps on the readings of the tick's instant
and the run is deterministic; a tick still waiting when the next one comes (a sensor
dropout) is stepped then with the readings it has, and publishes only a new fault
(a lockstep simulator pairs one command with each sample it sends).
"""

import math
import time
from typing import Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

from .inputs import INPUT_KINDS, JointStateInput, TopicsInput
from .outputs import Float64Output, JointGroupVelocityOutput, OUTPUT_KINDS
from .ros_common import (declare_parameter_table, parameter_values, qos_profile, run_node,
                         usage_text, validate_parameter_updates)
from .. import interfaces
from ..core.config import CONTROLLER_PARAMETERS, ControllerConfig
from ..core.errors import ParameterError, TargetRefused
from ..core.law import AntiSwayController, ControlOutput, ERROR, Mode, OK, WARN
from ..core.params import ParamSpec
from ..core.sample import REQUIRED_MEASUREMENTS
from ..decisions import RECORD_FIELDS, state_record

__all__ = ['ControllerNode', 'NODE_PARAMETERS', 'PARAMETERS', 'main', 'controller_config',
           'SLOW_INPUT_FRACTION']

#: Parameters of the node itself (the law's are CONTROLLER_PARAMETERS).
NODE_PARAMETERS = (
    ParamSpec('autostart', False, 'Configure and activate at start-up (simulation, demos); '
              'false = wait for the lifecycle transitions (ros2 lifecycle set)',
              runtime=False),
    ParamSpec('control_rate_hz', 100.0, 'Rate of the control clock: one law step and one '
              'command per period, with the latest reading of each input', 'Hz', 0.0,
              1000.0, low_open=True, runtime=False),
    ParamSpec('input', 'topics', "Sensor input: 'topics' = the four std_msgs/Float64 topics "
              "(stamped by arrival); 'joint_state' = sensor_msgs/JointState on "
              'joint_state_topic (header stamps)', choices=INPUT_KINDS, runtime=False),
    ParamSpec('joint_state_topic', 'joint_states', 'input joint_state: the JointState topic',
              runtime=False),
    ParamSpec('trolley_joint', 'trolley', 'input joint_state: joint whose position (m) and '
              "velocity (m/s) are the trolley's", runtime=False),
    ParamSpec('hoist_joint', 'hoist', 'input joint_state: joint whose position gives the '
              'cable length (cable_length_offset_m + cable_length_scale * position)',
              runtime=False),
    ParamSpec('sway_joint', 'sway', 'input joint_state: joint whose position is the sway '
              'angle (rad) and velocity, if given, the sway rate (rad/s)', runtime=False),
    ParamSpec('cable_length_offset_m', 0.0, 'input joint_state: cable length at hoist '
              'position 0', 'm', -1000.0, 1000.0, runtime=False),
    ParamSpec('cable_length_scale', 1.0, 'input joint_state: metres of cable per unit of '
              'hoist position (negative when hoisting up increases the position)', '',
              -1000.0, 1000.0, runtime=False),
    ParamSpec('output', 'float64', "Command output: 'float64' = std_msgs/Float64 on "
              "gantry/velocity_command; 'joint_group_velocity' = std_msgs/Float64MultiArray "
              'on command_topic (ros2_control JointGroupVelocityController)',
              choices=OUTPUT_KINDS, runtime=False),
    ParamSpec('command_topic', 'velocity_controller/commands', 'output joint_group_velocity: '
              'the command topic', runtime=False),
    ParamSpec('command_joint_index', 0, 'output joint_group_velocity: index of the trolley '
              'joint in the command array', '', 0, 1000, runtime=False),
    ParamSpec('command_joint_count', 1, 'output joint_group_velocity: number of joints in the '
              'command array (the others are sent 0)', '', 1, 1000, runtime=False),
    ParamSpec('diagnostics_rate_hz', 1.0, 'Rate of the status report on /diagnostics', 'Hz',
              0.0, 100.0, low_open=True, runtime=False),
    ParamSpec('hardware_id', 'gantry', 'hardware_id of the /diagnostics status',
              runtime=False),
)
PARAMETERS = CONTROLLER_PARAMETERS + NODE_PARAMETERS

#: An input measured slower than this fraction of the control rate is reported WARN.
SLOW_INPUT_FRACTION = 0.1
#: On sim time a reading expected this close after a tick (ns) counts as due at it: sim
#: stamps are exact, but a period estimated from them may be a nanosecond off.
_DUE_TOLERANCE_NS = 1000
#: autostart: wall time, s, a publisher on the command topic may take to leave the graph
#: (a node just destroyed) before it counts as a second controller, and the poll period.
_GRAPH_SETTLE_S = 2.0
_GRAPH_POLL_S = 0.02
#: Wait at exit for the final stop command to be acknowledged, s.
_ACK_TIMEOUT_S = 0.5
_WARN_PERIOD_S = 1.0

USAGE = usage_text(
    'controller', 'Time-optimal anti-sway controller of a gantry crane (managed node '
    'antisway_controller; services ~/stop, ~/emergency_stop, ~/reset_fault). Steps on its '
    'own control clock.', PARAMETERS,
    subscribes=interfaces.MEASUREMENT_TOPICS + (interfaces.TARGET_POSITION,),
    publishes=(interfaces.VELOCITY_COMMAND, interfaces.CONTROLLER_STATE,
               interfaces.CONTROLLER_MODE, interfaces.DIAGNOSTICS))


def controller_config(values: dict) -> ControllerConfig:
    """Build the law's configuration from the node's parameter values (ParameterError)."""
    return ControllerConfig.from_mapping({s.name: values[s.name] for s in CONTROLLER_PARAMETERS})


class ControllerNode(LifecycleNode):
    """
    ROS adapter of the anti-sway law (managed node ``antisway_controller``).

    Keyword arguments go to :class:`rclpy.lifecycle.LifecycleNode` (``context``,
    ``parameter_overrides``, ...).  Raises ParameterError when a parameter override is
    invalid, or when ``autostart`` cannot bring the node to active.
    """

    def __init__(self, **kwargs):
        super().__init__('antisway_controller', **kwargs)
        values = declare_parameter_table(self, PARAMETERS)
        self._config = controller_config(values)
        self._node_values = {s.name: values[s.name] for s in NODE_PARAMETERS}
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._period_ns = int(round(1e9 / values['control_rate_hz']))
        self._law: Optional[AntiSwayController] = None
        self._active = False
        self._stopping = False        # deactivated mid-move: braking to rest
        self._pending_tick_ns: Optional[int] = None
        self._previous_tick_ns: Optional[int] = None
        self._target_m = math.nan
        self._mode: Optional[str] = None
        self._command_mps = 0.0
        self._steps = 0
        self._late_ticks = 0
        self._held_error: Optional[str] = None   # a fault not yet reported as ERROR
        self._started = False         # every sensor heard from since the activation
        self._commanded = False       # ever active: the drive may be moving on our command
        self._waiting_for: tuple = REQUIRED_MEASUREMENTS
        self._refusal = 'not configured'   # why the last configure or activate failed
        validate_parameter_updates(self, PARAMETERS, controller_config, self._reconfigure)

        if values['output'] == 'float64':
            self._output = Float64Output(self)
        else:
            self._output = JointGroupVelocityOutput(
                self, topic=values['command_topic'], joint_index=values['command_joint_index'],
                joint_count=values['command_joint_count'])
        if values['input'] == 'topics':
            self._input = TopicsInput(self, self._on_reading)
        else:
            self._input = JointStateInput(
                self, self._on_reading, topic=values['joint_state_topic'],
                joints={'trolley': values['trolley_joint'], 'hoist': values['hoist_joint'],
                        'sway': values['sway_joint']},
                cable_offset_m=values['cable_length_offset_m'],
                cable_scale=values['cable_length_scale'])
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
        self._operator_services = [
            self.create_service(Trigger, '~/stop', self._on_stop),
            self.create_service(Trigger, '~/emergency_stop', self._on_emergency_stop),
            self.create_service(Trigger, '~/reset_fault', self._on_reset_fault)]
        self._control_timer = self.create_timer(self._period_ns * 1e-9, self._on_control_tick,
                                                autostart=False)
        self._diagnostics_timer = self.create_timer(1.0 / values['diagnostics_rate_hz'],
                                                    self._publish_diagnostics)
        self._publish_mode(Mode.IDLE.value)
        if values['autostart']:
            self.trigger_configure()
            # A controller that has just gone (a restart, the previous run in this
            # process) may stay in the ROS graph for a moment: wait that out before
            # taking another publisher on the command topic for a second controller.
            deadline = time.monotonic() + _GRAPH_SETTLE_S
            while self._output.other_publishers() and time.monotonic() < deadline:
                time.sleep(_GRAPH_POLL_S)
            self.trigger_activate()
            if not self._active:
                # Its publishers must not outlive the refusal (they would count as a
                # controller to the next one started).
                name = self.get_name()
                self.destroy_node()
                raise ParameterError(f'{name}: autostart could not activate the '
                                     f'controller: {self._refusal}')

    # -- read-only views (for tests and the demo) ---------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Return the configuration last applied (a running move keeps its own to its end)."""
        return self._config

    @property
    def law(self) -> Optional[AntiSwayController]:
        """Return the law, or None while unconfigured."""
        return self._law

    @property
    def active(self) -> bool:
        """Return True while the node is in the active state."""
        return self._active

    def inputs_matched(self) -> bool:
        """Return True once every sensor subscription has a publisher (discovery done)."""
        return all(sub.get_publisher_count() > 0 for sub in self._input.subscriptions)

    @property
    def input_messages(self) -> int:
        """Return the number of sensor messages received."""
        return self._input.arrivals.count

    @property
    def target_position_m(self) -> float:
        """Return the accepted target, m (NaN before the first one)."""
        return self._target_m

    @property
    def mode(self) -> str:
        """Return the mode last published on the mode topic."""
        return self._mode

    @property
    def rejected_counts(self) -> dict:
        """Return the readings the law rejected, per measurement name."""
        return {} if self._law is None else dict(_rejected(self._law))

    # -- lifecycle ---------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Validate the parameters as a whole and build the law."""
        try:
            config = controller_config(parameter_values(self, CONTROLLER_PARAMETERS))
        except ParameterError as err:
            self._refusal = str(err)
            self.get_logger().error(f'configure refused: {err}')
            return TransitionCallbackReturn.FAILURE
        self._config = config
        # On sim time a plan is computed inside the step (deterministic runs); in real
        # time a worker thread computes it while the control clock goes on.
        self._law = AntiSwayController(config, planning='inline' if self._sim_time else 'thread')
        self.get_logger().info('configured')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start the control clock, unless another node publishes on the command topic."""
        others = self._output.other_publishers()
        if others:
            self._refusal = (f'{others} other publisher(s) on {self._output.topic}: another '
                             'controller drives this crane')
            self.get_logger().error(f'activate refused: {self._refusal}')
            self._held_error = self._refusal
            return TransitionCallbackReturn.FAILURE
        self._law.reset()
        self._target_m = math.nan
        self._stopping = False
        self._started = False
        self._previous_tick_ns = None
        self._active = self._commanded = True
        # On sim time the first tick is now (a lockstep simulator's first sample is
        # answered); in real time the timer's first period.
        self._pending_tick_ns = self._now_ns() if self._sim_time else None
        self._control_timer.reset()
        self._publish_mode(Mode.IDLE.value)
        self.get_logger().info('active: commanding the drive')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Brake to rest without sway, then command 0 and stop commanding."""
        self._active = False
        if self._law is not None and self._law.mode not in (Mode.IDLE, Mode.SETTLED, Mode.FAULT):
            self._law.stop()
            self._stopping = True
            self.get_logger().info('deactivated: braking the load to rest, then 0')
        else:
            self._finish_stop()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop the drive if it may move and drop the law."""
        self.close()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop the drive if it may move and drop the law."""
        self.close()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop the drive: an error in a transition must not leave it running."""
        self.close()
        return TransitionCallbackReturn.SUCCESS

    def stop_drive(self) -> None:
        """
        Command 0 and publish the mode (``fault`` if a fault is latched, else ``idle``).

        The exit path of every run (signals, shutdown): waits up to half a second for
        the command to be acknowledged, so it is not lost with the process.  A node
        that never was active sends nothing (the drive may be another controller's).
        """
        self._control_timer.cancel()
        self._active = self._stopping = False
        self._pending_tick_ns = None
        if not self._commanded:
            return
        faulted = self._law is not None and self._law.fault is not None
        self._output.publish(0.0)
        self._command_mps = 0.0
        self._publish_mode(Mode.FAULT.value if faulted else Mode.IDLE.value)
        # The mode too: a process that ends right after publishing may lose it (seen
        # after SIGTERM: the 0 arrived, the idle did not).
        for publisher in (self._output.publisher, self._mode_pub):
            publisher.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT_S))

    def close(self) -> None:
        """Stop the drive and close the law (its planner thread); idempotent."""
        if self._law is not None:
            self.stop_drive()
            self._law.close()
            self._law = None

    def destroy_node(self) -> None:
        """Stop the drive and close the law, then destroy the node."""
        if self.context.ok():
            self.close()
        elif self._law is not None:
            self._law.close()
            self._law = None
        super().destroy_node()

    def _finish_stop(self) -> None:
        self._stopping = False
        self._control_timer.cancel()
        self._pending_tick_ns = None
        self._output.publish(0.0)
        self._command_mps = 0.0
        mode = self._law.mode.value if self._law is not None else Mode.IDLE.value
        self._publish_mode(Mode.IDLE.value if mode == Mode.SETTLED.value else mode)

    # -- inputs ------------------------------------------------------------------------
    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_target(self, msg: Float64) -> None:
        t = self._now_ns() * 1e-9
        if not self._active:
            self.get_logger().warning(f'target {msg.data!r} m ignored: the controller is not '
                                      'active', throttle_duration_sec=_WARN_PERIOD_S)
            return
        try:
            self._law.set_target(msg.data, t)
        except ParameterError as err:
            self.get_logger().error(f'target {msg.data!r} m refused: {err}; keeping the '
                                    f'previous target ({self._target_m:g} m)')
            return
        except TargetRefused as err:
            self.get_logger().error(f'target {msg.data!r} m refused: {err}')
            return
        self._target_m = float(msg.data)
        self.get_logger().info(f'target {self._target_m:g} m accepted at t = {t:.3f} s')

    def _on_reading(self) -> None:
        if self._pending_tick_ns is not None:
            self._step_if_complete()

    # -- the control clock -------------------------------------------------------------
    @property
    def waiting_for(self) -> tuple:
        """Return the inputs a tick on sim time waits for (empty: no tick waiting)."""
        if self._pending_tick_ns is None:
            return ()
        return self._input.arrivals.due(self._now_ns(), self._previous_tick_ns,
                                        _DUE_TOLERANCE_NS)

    def _on_control_tick(self) -> None:
        if self._pending_tick_ns is not None:
            # The last tick's readings never all came (a dropout): step it now, late.
            self._late_ticks += 1
            self._input.arrivals.give_up(self.waiting_for)
            tick, self._pending_tick_ns = self._pending_tick_ns, None
            self._step(tick, late=True)
        if self._sim_time:
            self._pending_tick_ns = self._now_ns()
            self._step_if_complete()
        else:
            self._step(self._now_ns(), late=False)

    def _step_if_complete(self) -> None:
        if not self.waiting_for:
            tick, self._pending_tick_ns = self._pending_tick_ns, None
            self._step(tick, late=False)

    def _step(self, tick_ns: int, late: bool) -> None:
        if self._law is None or not (self._active or self._stopping):
            return
        t = tick_ns * 1e-9
        self._previous_tick_ns = tick_ns
        sample = self._input.sample()
        if not self._started:
            # The clock starts with the first reading of every sensor: sensors still
            # being discovered after an activation are not a fault (nothing is commanded
            # until then; /diagnostics says what it waits for).
            waiting = [name for name in REQUIRED_MEASUREMENTS if getattr(sample, name) is None]
            if waiting:
                self._waiting_for = tuple(waiting)
                return
            self._started = True
            self._waiting_for = ()
        was_faulted = self._law.fault is not None
        output = self._law.step(sample, t)
        self._steps += 1
        if output.mode is Mode.FAULT:
            self._held_error = output.fault or 'fault'
            if not was_faulted:
                self.get_logger().error(f'fault at t = {t:.3f} s: {output.fault}; drive '
                                        'stopped until ~/reset_fault' + (
                                            ' (auto_resume)' if self._config.auto_resume
                                            else ''))
        if late and not (output.mode is Mode.FAULT and not was_faulted):
            return
        # The record's stamp: the newest reading the step decided on.
        stamp_s = sample.stamp_s
        stamp_ns = tick_ns if not math.isfinite(stamp_s) else int(round(stamp_s * 1e9))
        # On a late tick only a new fault is published: the stop, with its record (the
        # record's stamp tells it from the answer to a sample).
        self._publish_output(output, stamp_ns, tick_ns)
        if late:
            return
        if self._stopping and output.mode in (Mode.IDLE, Mode.SETTLED) \
                and output.velocity_command_mps == 0.0:
            self.get_logger().info('load at rest after the deactivate: commanding stopped')
            self._finish_stop()

    def _publish_output(self, output: ControlOutput, sample_stamp_ns: int,
                        step_ns: int) -> None:
        """Publish the command with its decision record (:mod:`antisway_ros.decisions`)."""
        self._command_mps = float(output.velocity_command_mps)
        self._output.publish(self._command_mps)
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
        if self._law is not None:
            self._law.reconfigure(config)
        self._config = config
        self.get_logger().info('parameters updated: in force now when idle, else from the '
                               'end of the current move')

    # -- operator services -------------------------------------------------------------
    def _on_stop(self, request, response):
        if self._law is None or not (self._active or self._stopping):
            response.success, response.message = False, 'not active: nothing to stop'
            return response
        self._law.stop()
        self._target_m = math.nan
        self.get_logger().info('~/stop: target dropped, braking the load to rest')
        response.success, response.message = True, 'controlled stop: braking to rest'
        return response

    def _on_emergency_stop(self, request, response):
        reason = 'emergency stop requested (~/emergency_stop)'
        if self._law is not None:
            self._law.emergency_stop(reason)
        self._held_error = reason
        self._command_mps = 0.0
        self._output.publish(0.0)
        self._publish_mode(Mode.FAULT.value)
        self.get_logger().error(f'{reason}: command 0, fault latched until ~/reset_fault')
        response.success, response.message = True, 'command 0 sent; fault latched'
        return response

    def _on_reset_fault(self, request, response):
        if self._law is None:
            response.success, response.message = False, 'not configured'
            return response
        others = self._output.other_publishers()
        if others:
            response.success = False
            response.message = (f'fault not reset: {others} other publisher(s) on '
                                f'{self._output.topic}')
            return response
        response.success, response.message = self._law.reset_fault()
        if response.success:
            self._target_m = math.nan
            if self._mode == Mode.FAULT.value:
                self._publish_mode(self._law.mode.value)
        self.get_logger().info(f'~/reset_fault: {response.message}')
        return response

    # -- supervision -------------------------------------------------------------------
    def _check_other_controllers(self) -> None:
        if not (self._active and self._law is not None):
            return
        others = self._output.other_publishers()
        if others and self._law.fault is None:
            reason = (f'{others} other publisher(s) on {self._output.topic}: another '
                      'controller drives this crane')
            self._law.emergency_stop(reason)
            self._held_error = reason
            self._command_mps = 0.0
            self._output.publish(0.0)
            self._publish_mode(Mode.FAULT.value)
            self.get_logger().error(f'{reason}; fault latched until ~/reset_fault')

    def _publish_diagnostics(self) -> None:
        self._check_other_controllers()
        law = self._law
        lifecycle = ('stopping' if self._stopping else 'active' if self._active
                     else 'inactive' if law is not None else 'unconfigured')
        if law is None:
            level, message, values = OK, 'unconfigured: not commanding', ()
        else:
            health = law.health()
            level, message, values = health.level, health.message, health.values
            if lifecycle == 'active' and not self._started:
                level, message = WARN, ('not started: waiting for the first reading of '
                                        + ', '.join(self._waiting_for))
            if lifecycle != 'active':
                message = f'{lifecycle}: {message}'
        rates = {name: self._input.arrivals.rate_hz(name) for name in self._input.streams}
        slow = [f'{name} at {rate:.3g} Hz' for name, rate in rates.items()
                if rate < SLOW_INPUT_FRACTION * 1e9 / self._period_ns]
        if slow and level < WARN and lifecycle != 'unconfigured':
            level, message = WARN, (f'input far below the control rate '
                                    f'{1e9 / self._period_ns:g} Hz: ' + ', '.join(slow))
        if self._held_error is not None:
            if level < ERROR:
                # A fault that came and went between two reports is still reported once.
                level, message = ERROR, f'fault since the last report: {self._held_error}'
            if law is None or law.fault is None:
                self._held_error = None
        values = [KeyValue(key=k, value=v) for k, v in values] + [
            KeyValue(key='lifecycle', value=lifecycle),
            KeyValue(key='steps', value=str(self._steps)),
            KeyValue(key='late ticks', value=str(self._late_ticks)),
            KeyValue(key='control_rate_hz', value=f'{1e9 / self._period_ns:g}')]
        values += [KeyValue(key=f'input rate_hz {name}', value=f'{rate:.4g}')
                   for name, rate in rates.items()]
        status = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: anti-sway law',
                                  hardware_id=self._node_values['hardware_id'],
                                  message=message, values=values)
        report = DiagnosticArray(status=[status])
        report.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(report)


def _rejected(law: AntiSwayController):
    """Yield (measurement, readings rejected) from the law's health values."""
    for key, value in law.health().values:
        if key.startswith('rejected '):
            yield key[len('rejected '):], int(value)


def main(args=None) -> int:
    """Run the controller node until Ctrl-C (``--help`` lists topics and parameters)."""
    return run_node(ControllerNode, USAGE, args)
