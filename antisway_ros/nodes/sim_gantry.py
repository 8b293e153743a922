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
The simulated gantry node: ``ros2 run antisway_ros sim_gantry``.

A thin adapter around :class:`antisway_ros.core.plant.GantryPlant`: each sample it
publishes the sensor readings, the true state and (every ``marker_every`` samples)
RViz markers, and it holds the last velocity command between samples.  During a
sensor dropout of the scenario (``plant: dropouts``) the angle topic is silent: the
plant's NaN reading is not published.

Two wirings
-----------
* ``output: topics`` (default): the four ``std_msgs/Float64`` topics ``gantry/*``.
  ``output: joint_state``: one ``sensor_msgs/JointState`` per sample on
  ``joint_state_topic`` (``joint_states``, as ros2_control's joint_state_broadcaster),
  header stamp = the instant of the sample, joints ``trolley_joint`` (position m,
  velocity m/s), ``hoist_joint`` (cable length m, cable rate m/s) and ``sway_joint``
  (angle rad, rate rad/s).  The positions and the trolley velocity are the sensor
  readings (noise, bias, scale error, dropouts); the cable rate is the hoist's own
  (the plant has no noise model for it), and the sway rate is NaN, not measured: the
  plant's in-step sensors have no sway-rate sensor.  A reading in a dropout is NaN;
  a joint with no reading at all is left out of the message.
* ``input: float64`` (default): ``std_msgs/Float64`` on ``gantry/velocity_command``.
  ``input: joint_group_velocity``: ``std_msgs/Float64MultiArray`` on
  ``command_topic`` (``velocity_controller/commands``, as a ros2_control
  JointGroupVelocityController), the trolley's velocity at ``trolley_joint_index``.
  An array too short for that index is ignored with a warning, like a non-finite
  command: the drive holds.

Sensor timing
-------------
With the node's own parameters every sensor reads at ``sensors.rate_hz`` from t = 0
without latency: one sample at a time, as above.  A scenario may give sensors rates,
phases and latencies of their own (``sensors.<measurement>`` sections).  Paced and in
real time, the node then steps on a tick of the fastest sensor's period (at most
1 kHz) and publishes each reading at the first tick at or after its delivery
(:meth:`~antisway_ros.core.plant.GantryPlant.run_to`), each in a message of its own:
a ``Float64`` on its topic, or a JointState holding the one joint it measures (the
other field NaN), stamped as the sensor stamps it (when taken; on delivery for an
unstamped sensor).  A sway-rate sensor shows only in the JointState (sway joint
velocity).  Lockstep (one sample per command) reads every sensor in step at
``sensors.rate_hz`` and says so at start-up.

Command timeout
---------------
A drive that holds its set-point keeps a trolley running when its controller dies.
With no fresh velocity command for ``command_timeout_s`` (simulated time with
``use_sim_clock``, else wall time) the drive is commanded 0 (it ramps down at its
acceleration limit) and a warning says so; the next command is followed again.

Timing modes
------------
* Real time (``use_sim_clock: false``): a wall timer at the sensor rate, stamps from
  the node clock.
* Sim time, lockstep (``use_sim_clock: true, lockstep: true``, the deterministic
  mode): the node publishes ``/clock`` itself and runs as fast as the controller
  answers.  Sample k: publish ``/clock`` = t_k, then the readings of t_k; the velocity
  command received next answers it (the controller publishes exactly one command per
  complete sample); then advance the plant one period with that command and publish
  sample k+1.  This is the order of :func:`antisway_ros.core.simulator.run_scenario`
  (measure, law step, advance), so the same scenario and seed give the same run.  If no
  command arrives within ``lockstep_timeout_s`` of wall time (no controller), the
  plant advances with the held command.  The first sample waits (at most that long)
  until a controller is matched.  A sample a dropout left incomplete is answered by
  no command (the controller steps complete samples only): the plant advances after
  two executor turns (a guard condition), holding the last command, so a dropout costs
  no timeout.  In the first turn every node in the executor takes the sample, whatever
  order the executor serves the nodes in; after one turn the next sample's ``/clock``
  could replace this one's in a node's clock queue (depth 1) before the node read it,
  and a recorder would stamp the sample a period late.  A command that comes
  meanwhile, the controller's stop after ``measurement_timeout_s`` without the angle,
  is held from the next advance on; when it falls within a sample of its check time
  on sim time depends on message timing, so the stop is the one part of a dropout run
  that may differ by a sample from run to run.  Everything happens in callbacks
  (command subscription, wall timers, the guard condition), so it works in one
  executor with the controller as well as across processes.
* Sim time, paced (``use_sim_clock: true, lockstep: false``): a wall timer advancing
  ``real_time_factor`` simulated seconds per wall second, publishing ``/clock``.

Caveats of lockstep across processes: discovery is asymmetric, so the controller may
still miss the first samples after the gantry sees it matched (each costs a timeout, at
rest); and a command that arrives after its sample timed out is taken as the answer to
the next sample (the command carries no stamp), so keep the timeout well above the
controller's response time.  For the same reason a dropout should not end just as the
controller's staleness stop comes (a dropout between ``measurement_timeout_s`` and
that plus a quarter of it): the stop would be taken as the answer to the first complete
sample after it.
"""

from dataclasses import replace
import math
from typing import Optional

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from .ros_common import (declare_parameter_table, MEASUREMENT_FIELDS, qos_profile, run_node,
                         usage_text)
from .. import interfaces
from ..core.drive import DriveModel
from ..core.errors import ParameterError
from ..core.params import ParamSpec
from ..core.plant import GantryPlant, PlantConfig, SensorModel
from ..core.scenario import DRIVE_PARAMETERS, PLANT_PARAMETERS, Scenario, SENSOR_PARAMETERS
from ..core.sensors import EDGE_S

__all__ = ['SimGantryNode', 'PARAMETERS', 'PLANT_PARAMETER_SPECS', 'main',
           'plant_from_parameters']

_WARN_PERIOD_S = 1.0
#: Poll period, s of wall time, of the lockstep start (waiting for the controller).
_START_DELAY_S = 0.01
#: Lockstep: executor turns an incomplete sample stays out before the next (module notes).
_TURNS_PER_INCOMPLETE_SAMPLE = 2
#: Shortest tick, s, with sensors on their own clocks (a Python timer goes no faster).
_FASTEST_TICK_S = 1e-3
#: The (JointState joint, field) each measurement is read into: 0 trolley, 1 hoist, 2 sway.
_JOINT_FIELDS = {'trolley_position_m': (0, 'position'), 'trolley_velocity_mps': (0, 'velocity'),
                 'cable_length_m': (1, 'position'), 'sway_angle_rad': (2, 'position'),
                 'sway_rate_radps': (2, 'velocity')}


def _fixed(specs, prefix=''):
    """Read-only node parameters from a scenario table (the plant is built once)."""
    return tuple(replace(s, name=prefix + s.name, runtime=False) for s in specs)


#: The plant's parameters: the scenario file's tables, ``drive.*`` and ``sensors.*``
#: nested as in a scenario file's ``plant`` section (ranges written once, there).
PLANT_PARAMETER_SPECS = (_fixed(PLANT_PARAMETERS) + _fixed(DRIVE_PARAMETERS, 'drive.')
                         + _fixed(SENSOR_PARAMETERS, 'sensors.'))

PARAMETERS = (
    ParamSpec('scenario', '', 'Scenario file (YAML, antisway_ros.core.scenario): when set, '
              'the plant (initial state, drive, sensors, hoisting profile, gusts, sensor '
              "dropouts) and the seed come from it and this node's plant parameters are "
              "ignored; '' = use them (constant cable length: hoisting, gusts and dropouts "
              'need a scenario file)', runtime=False),
) + PLANT_PARAMETER_SPECS + (
    ParamSpec('seed', 0, 'Seed of the sensor noise (same seed, same run)', '', 0,
              2 ** 31 - 1, runtime=False),
    ParamSpec('use_sim_clock', False, 'Publish /clock with the simulated time (run the other '
              'nodes with use_sim_time:=true); false = real time', runtime=False),
    ParamSpec('lockstep', True, 'With use_sim_clock: advance one sample per velocity command, '
              'as fast as the controller answers (deterministic); false = paced by '
              'real_time_factor. Ignored in real time', runtime=False),
    ParamSpec('lockstep_timeout_s', 1.0, 'Lockstep: wall time to wait for the command '
              'answering a sample before advancing with the held command (no controller)',
              's', 0.0, 60.0, low_open=True, runtime=False),
    ParamSpec('real_time_factor', 1.0, 'Simulated seconds per wall second when not in '
              'lockstep', '', 0.0, 1000.0, low_open=True, runtime=False),
    ParamSpec('command_timeout_s', 0.5, 'A drive without a fresh velocity command for this long '
              '(simulated time) ramps to 0 and says so, as a real drive with a command '
              "timeout does (diff_drive's cmd_vel_timeout): a controller that dies "
              'mid-move does not leave the trolley running', 's', 0.0, 60.0, low_open=True,
              runtime=False),
    ParamSpec('marker_every', 5, 'Publish the markers every n-th sample', '', 1, 10000,
              runtime=False),
    ParamSpec('output', 'topics', 'Sensor readings as the four std_msgs/Float64 gantry/* '
              'topics, or as one sensor_msgs/JointState per sample on joint_state_topic '
              '(ros2_control joint_state_broadcaster convention)',
              choices=('topics', 'joint_state'), runtime=False),
    ParamSpec('joint_state_topic', interfaces.JOINT_STATES.name, 'output joint_state: topic '
              'of the JointState readings', runtime=False),
    ParamSpec('trolley_joint', 'trolley', 'output joint_state: joint of the trolley '
              '(position m, velocity m/s)', runtime=False),
    ParamSpec('hoist_joint', 'hoist', 'output joint_state: joint of the hoist (position = '
              'cable length m, velocity = its rate m/s)', runtime=False),
    ParamSpec('sway_joint', 'sway', 'output joint_state: joint of the sway (position = angle '
              'rad, velocity = rate rad/s, NaN: not measured)', runtime=False),
    ParamSpec('input', 'float64', 'Velocity command as std_msgs/Float64 on '
              f'{interfaces.VELOCITY_COMMAND.name}, or as std_msgs/Float64MultiArray on '
              'command_topic (ros2_control JointGroupVelocityController) with the trolley at '
              'trolley_joint_index', choices=('float64', 'joint_group_velocity'),
              runtime=False),
    ParamSpec('command_topic', interfaces.JOINT_GROUP_VELOCITY_COMMAND.name,
              'input joint_group_velocity: topic of the Float64MultiArray commands',
              runtime=False),
    ParamSpec('trolley_joint_index', 0, 'input joint_group_velocity: index of the trolley '
              "joint in the command array (its place in the controller's joints list)", '',
              0, 1000, runtime=False),
)

USAGE = usage_text(
    'sim_gantry', 'Simulated gantry crane (node sim_gantry): nonlinear pendulum, drive, '
    'hoisting and sensors of antisway_ros.core.plant. Subscribes to one command topic '
    '(input) and publishes the four sensor topics or joint_states (output).', PARAMETERS,
    subscribes=(interfaces.VELOCITY_COMMAND, interfaces.JOINT_GROUP_VELOCITY_COMMAND),
    publishes=interfaces.MEASUREMENT_TOPICS + (interfaces.JOINT_STATES, interfaces.TRUE_STATE,
                                               interfaces.MARKERS, interfaces.CLOCK))

_JOINT_PARAMETERS = ('trolley_joint', 'hoist_joint', 'sway_joint')


def check_wiring(values: dict) -> None:
    """
    Check the topic and joint-name parameters of the chosen wiring.

    Raises ParameterError naming the parameter: an empty topic or joint name, or two
    joints with one name (a JointState reader could not tell them apart).
    """
    if values['output'] == 'joint_state':
        for name in ('joint_state_topic',) + _JOINT_PARAMETERS:
            if not values[name].strip():
                raise ParameterError(f'sim_gantry: parameter {name} must not be empty')
        joints = [values[name] for name in _JOINT_PARAMETERS]
        if len(set(joints)) < len(joints):
            raise ParameterError(
                'sim_gantry: parameters ' + ', '.join(
                    f'{n} = {values[n]!r}' for n in _JOINT_PARAMETERS)
                + ' must name three different joints')
    if values['input'] == 'joint_group_velocity' and not values['command_topic'].strip():
        raise ParameterError('sim_gantry: parameter command_topic must not be empty')


def plant_from_parameters(values: dict) -> tuple:
    """
    Return (PlantConfig, seed) from the node's parameter values.

    A scenario file, when named, supplies both; raises ScenarioError or ParameterError.
    """
    if values['scenario']:
        scenario = Scenario.load(values['scenario'])
        return scenario.plant, scenario.seed

    def section(specs, prefix=''):
        return {s.name: values[prefix + s.name] for s in specs}

    config = PlantConfig(drive=DriveModel(**section(DRIVE_PARAMETERS, 'drive.')),
                         sensors=SensorModel(**section(SENSOR_PARAMETERS, 'sensors.')),
                         **section(PLANT_PARAMETERS))
    return config, values['seed']


def _time_msg(nanoseconds: int) -> Time:
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


class SimGantryNode(Node):
    """
    ROS adapter of the simulated gantry (node name ``sim_gantry``).

    Keyword arguments go to :class:`rclpy.node.Node`.  Raises ParameterError or
    ScenarioError when the parameters or the scenario file are invalid.
    """

    def __init__(self, **kwargs):
        super().__init__('sim_gantry', **kwargs)
        values = declare_parameter_table(self, PARAMETERS)
        check_wiring(values)
        config, seed = plant_from_parameters(values)
        self._plant = GantryPlant(config, seed)
        self._period_s = 1.0 / config.sensors.rate_hz
        self._sim_clock = values['use_sim_clock']
        self._lockstep = self._sim_clock and values['lockstep']
        # Sensors on their own clocks (module notes): a tick instead of samples.
        self._timed = not (config.sensors.in_step or self._lockstep)
        if self._timed:
            self._period_s = max(min(s.period_s for s in config.sensors.sensors()),
                                 _FASTEST_TICK_S)
            self._deliveries = []
            self._start_stamp_ns = None
        elif not config.sensors.in_step:
            self.get_logger().warning(
                'the scenario gives sensors rates, phases or latencies of their own; '
                f'lockstep reads every sensor at {config.sensors.rate_hz:g} Hz from t = 0 '
                'without latency (paced or real time, the node models them)')
        self._marker_every = values['marker_every']
        self._samples = 0
        self._commands = 0
        self._ignored_commands = 0
        self._pending: Optional[float] = None
        self._awaiting = False  # lockstep: a complete sample is out, its command not yet in
        self._timeout_s = values['lockstep_timeout_s']
        self._command_timeout_s = values['command_timeout_s']
        self._timed_out = False

        self._joint_names = None
        self._measurement_pubs = []
        if values['output'] == 'joint_state':
            self._joint_names = [values[name] for name in _JOINT_PARAMETERS]
            self._joint_state_pub = self._create(
                'joint_state_topic', values, self.create_publisher, JointState,
                qos_profile(interfaces.JOINT_STATES.qos))
            self._sensor_pubs = [self._joint_state_pub]
        else:
            self._measurement_pubs = [
                self.create_publisher(Float64, topic.name, qos_profile(topic.qos))
                for topic in interfaces.MEASUREMENT_TOPICS]
            self._sensor_pubs = self._measurement_pubs
        self._true_state_pub = self.create_publisher(
            JointState, interfaces.TRUE_STATE.name, qos_profile(interfaces.TRUE_STATE.qos))
        self._markers_pub = self.create_publisher(
            MarkerArray, interfaces.MARKERS.name, qos_profile(interfaces.MARKERS.qos))
        self._clock_pub = (self.create_publisher(ClockMsg, interfaces.CLOCK.name,
                                                 qos_profile(interfaces.CLOCK.qos))
                           if self._sim_clock else None)
        self._trolley_index = values['trolley_joint_index']
        if values['input'] == 'joint_group_velocity':
            self._command_sub = self._create(
                'command_topic', values, self.create_subscription, Float64MultiArray,
                self._on_group_command, qos_profile(interfaces.JOINT_GROUP_VELOCITY_COMMAND.qos))
        else:
            self._command_sub = self.create_subscription(
                Float64, interfaces.VELOCITY_COMMAND.name, self._on_command,
                qos_profile(interfaces.VELOCITY_COMMAND.qos))

        wall = self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._created = wall.now()
        self._last_command_s = self._drive_time_s()
        if self._lockstep:
            self._start_timer = self.create_timer(_START_DELAY_S, self._on_start, clock=wall)
            self._watchdog = self.create_timer(self._timeout_s, self._on_watchdog, clock=wall,
                                               autostart=False)
            self._go_on = self.create_guard_condition(self._on_go_on)
            self._turns_left = 0
        else:
            wall_period = self._period_s / (values['real_time_factor'] if self._sim_clock
                                            else 1.0)
            self._tick_timer = self.create_timer(wall_period, self._on_tick, clock=wall)

    def _create(self, parameter: str, values: dict, create, msg_type, *args):
        """Create a publisher or subscription on the topic a parameter names."""
        try:
            return create(msg_type, values[parameter], *args)
        except (InvalidTopicNameException, ValueError) as err:
            raise ParameterError(f'sim_gantry: parameter {parameter} = {values[parameter]!r} '
                                 f'is not a valid topic name: {err}') from None

    # -- read-only views (for tests and the demo) ---------------------------------------
    @property
    def plant(self) -> GantryPlant:
        """Return the simulated gantry (read it, do not step it)."""
        return self._plant

    @property
    def samples_published(self) -> int:
        """
        Return the number of samples (ticks, sensors on their own clocks) published.

        Sample k is the state at ``k * period_s``.
        """
        return self._samples

    @property
    def commands_received(self) -> int:
        """Return the number of velocity command messages received."""
        return self._commands

    @property
    def period_s(self) -> float:
        """Return the sample period (the tick, sensors on their own clocks), s."""
        return self._period_s

    # -- stepping ----------------------------------------------------------------------
    def _drive_time_s(self) -> float:
        """Return the drive's time, s: simulated with use_sim_clock, else the wall clock."""
        if self._sim_clock:
            return self._samples * self._period_s
        return self._wall.now().nanoseconds * 1e-9

    def _on_group_command(self, msg: Float64MultiArray) -> None:
        if len(msg.data) <= self._trolley_index:
            self.get_logger().warning(
                f'velocity command array of {len(msg.data)} value(s) has no trolley_joint_index '
                f'{self._trolley_index}; ignored, the drive holds '
                f'{self._plant.state.command_mps:g} m/s',
                throttle_duration_sec=_WARN_PERIOD_S)
            # As a non-finite command: it answers the sample, and the plant counts it.
            self._take_command(math.nan, quiet=True)
        else:
            self._take_command(float(msg.data[self._trolley_index]))

    def _on_command(self, msg: Float64) -> None:
        self._take_command(msg.data)

    def _take_command(self, velocity_mps: float, quiet: bool = False) -> None:
        self._commands += 1
        self._last_command_s = self._drive_time_s()
        if self._timed_out:
            self._timed_out = False
            self.get_logger().info('velocity commands are back: the drive follows them again')
        if not math.isfinite(velocity_mps):
            self._ignored_commands += 1
            if not quiet:
                self.get_logger().warning(
                    f'non-finite velocity command {velocity_mps!r} ignored; the drive holds '
                    f'{self._plant.state.command_mps:g} m/s ({self._ignored_commands} so far)',
                    throttle_duration_sec=_WARN_PERIOD_S)
        self._pending = velocity_mps
        if self._awaiting:
            self._advance_and_publish()

    def _on_start(self) -> None:
        # Across processes discovery takes a while: a sample published before the
        # controller's subscriptions match is lost and costs a timeout.  So the first
        # sample waits for a matched controller, at most lockstep_timeout_s.
        controller_matched = (self._command_sub.get_publisher_count() > 0 and all(
            pub.get_subscription_count() > 0
            for pub in self._sensor_pubs + [self._clock_pub]))
        waited_s = (self._wall.now() - self._created).nanoseconds * 1e-9
        if not controller_matched and waited_s < self._timeout_s:
            return
        self.destroy_timer(self._start_timer)
        self._publish_sample()

    def _on_watchdog(self) -> None:
        if self._awaiting:
            self.get_logger().warning(
                f'no velocity command within {self._timeout_s:g} s (wall) after sample '
                f'{self._samples - 1}; advancing with the held command',
                throttle_duration_sec=_WARN_PERIOD_S)
            self._advance_and_publish()

    def _on_go_on(self) -> None:
        self._turns_left -= 1
        if self._turns_left > 0:
            self._go_on.trigger()
        else:
            self._advance_and_publish()

    def _on_tick(self) -> None:
        if self._timed:
            self._on_timed_tick()
            return
        if self._samples:
            self._advance()
        self._publish_sample()

    def _advance(self) -> None:
        # A non-finite command goes to the plant too: it ignores and counts it.
        command = self._pending if self._pending is not None else self._plant.state.command_mps
        self._pending = None
        silent_s = self._drive_time_s() - self._last_command_s
        if silent_s > self._command_timeout_s:
            if not self._timed_out:
                self._timed_out = True
                self.get_logger().warning(
                    f'no velocity command for {silent_s:.3g} s (command_timeout_s = '
                    f'{self._command_timeout_s:g} s): the drive ramps to 0')
            command = 0.0
        self._awaiting = False
        self._plant.advance(command, self._period_s)

    def _advance_and_publish(self) -> None:
        self._advance()
        self._publish_sample()

    def _stamp(self, t_s: float) -> Time:
        """Return the ROS time of plant time ``t_s`` (s): itself on sim time."""
        if self._sim_clock:
            return _time_msg(round(t_s * 1e9))
        return _time_msg(self._start_stamp_ns + round(t_s * 1e9))

    def _on_timed_tick(self) -> None:
        if self._start_stamp_ns is None and not self._sim_clock:
            self._start_stamp_ns = self.get_clock().now().nanoseconds
        t = self._samples * self._period_s  # a product: ticks do not drift
        command = self._pending if self._pending is not None else self._plant.state.command_mps
        self._pending = None
        self._deliveries += self._plant.run_to(command, t)
        if self._sim_clock:
            self._clock_pub.publish(ClockMsg(clock=self._stamp(t)))
        due = sorted((r for r in self._deliveries if r.delivered_s <= t + EDGE_S),
                     key=lambda r: r.delivered_s)
        self._deliveries = [r for r in self._deliveries if r.delivered_s > t + EDGE_S]
        for reading in due:
            self._publish_reading(reading)
        self._publish_state(self._stamp(t))

    def _publish_reading(self, sensor_reading) -> None:
        name, reading = sensor_reading.measurement, sensor_reading.reading
        if self._joint_names is None:
            if name in MEASUREMENT_FIELDS:  # a sway-rate sensor has no topic of its own
                self._measurement_pubs[MEASUREMENT_FIELDS.index(name)].publish(
                    Float64(data=float(reading.value)))
            return
        joint, field = _JOINT_FIELDS[name]
        msg = JointState(name=[self._joint_names[joint]], position=[math.nan],
                         velocity=[math.nan])
        getattr(msg, field)[0] = float(reading.value)
        msg.header.stamp = self._stamp(reading.stamp_s)
        self._joint_state_pub.publish(msg)

    def _publish_state(self, stamp: Time) -> None:
        """Publish the true state and (every marker_every samples) the markers."""
        state = self._plant.state
        joints = JointState(name=['trolley', 'hoist', 'sway'],
                            position=[state.trolley_position_m, state.cable_length_m,
                                      state.sway_angle_rad],
                            velocity=[state.trolley_velocity_mps, state.cable_rate_mps,
                                      state.sway_rate_radps])
        joints.header.stamp = stamp
        self._true_state_pub.publish(joints)
        if self._samples % self._marker_every == 0:
            self._markers_pub.publish(self._markers(state, stamp))
        self._samples += 1

    def _publish_sample(self) -> None:
        state = self._plant.state
        if self._sim_clock:
            # Sample k is at k / rate, computed as the core simulator computes it.
            stamp = _time_msg(round(self._samples * self._period_s * 1e9))
            self._clock_pub.publish(ClockMsg(clock=stamp))
        else:
            stamp = self.get_clock().now().to_msg()
        reading = self._plant.measure()
        complete = not any(math.isnan(getattr(reading, field)) for field in MEASUREMENT_FIELDS)
        if self._joint_names is None:
            for pub, field in zip(self._measurement_pubs, MEASUREMENT_FIELDS):
                value = float(getattr(reading, field))
                if not math.isnan(value):  # NaN: a sensor dropout, the sensor is silent
                    pub.publish(Float64(data=value))
        else:
            self._joint_state_pub.publish(self._joint_state(reading, state, stamp))
        self._publish_state(stamp)
        if self._lockstep and complete:
            self._awaiting = True
            self._watchdog.reset()
        elif self._lockstep:
            # No command answers an incomplete sample: go on by itself (module notes).
            self._turns_left = _TURNS_PER_INCOMPLETE_SAMPLE
            self._go_on.trigger()

    def _joint_state(self, reading, state, stamp: Time) -> JointState:
        msg = JointState()
        msg.header.stamp = stamp
        for name, position, velocity in zip(
                self._joint_names,
                (reading.trolley_position_m, reading.cable_length_m, reading.sway_angle_rad),
                (reading.trolley_velocity_mps, state.cable_rate_mps, math.nan)):
            if math.isnan(position) and math.isnan(velocity):
                continue  # no reading of this joint in this sample
            msg.name.append(name)
            msg.position.append(float(position))
            msg.velocity.append(float(velocity))
        return msg

    @staticmethod
    def _markers(state, stamp: Time) -> MarkerArray:
        x, length, theta = state.trolley_position_m, state.cable_length_m, state.sway_angle_rad
        trolley = Point(x=x, y=0.0, z=0.0)
        load = Point(x=x + length * math.sin(theta), y=0.0, z=-length * math.cos(theta))
        markers = []
        for ident, kind, position, scale, rgb in (
                (0, Marker.CUBE, trolley, (0.8, 0.5, 0.3), (0.2, 0.4, 0.9)),
                (1, Marker.LINE_STRIP, None, (0.03, 0.0, 0.0), (0.1, 0.1, 0.1)),
                (2, Marker.SPHERE, load, (0.5, 0.5, 0.5), (0.9, 0.5, 0.1))):
            marker = Marker(ns='gantry', id=ident, type=kind, action=Marker.ADD)
            marker.header.frame_id = 'world'
            marker.header.stamp = stamp
            marker.pose.orientation.w = 1.0
            if position is None:
                marker.points = [trolley, load]
            else:
                marker.pose.position = position
            marker.scale.x, marker.scale.y, marker.scale.z = scale
            marker.color.r, marker.color.g, marker.color.b = rgb
            marker.color.a = 1.0
            markers.append(marker)
        return MarkerArray(markers=markers)


def main(args=None) -> int:
    """Run the simulated gantry until Ctrl-C (``--help`` lists topics and parameters)."""
    return run_node(SimGantryNode, USAGE, args)
