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
The controller node against a scripted gantry, on sim time, in one executor.

The test node publishes /clock and hand-made sensor samples, so every case is exact:
which sample completes, which reading is bad, how long a topic stays silent.  What the
controller publishes (command, mode, state, diagnostics) is the observation.
"""

import math
import time

from antisway_ros import interfaces
from antisway_ros.core.config import CONTROLLER_PARAMETERS
from antisway_ros.core.errors import ParameterError
from antisway_ros.core.law import AntiSwayController, STATE_FIELDS
from antisway_ros.core.plant import GantryPlant, PlantConfig
from antisway_ros.core.sample import Reading, Sample
from antisway_ros.decisions import RECORD_FIELDS
from antisway_ros.nodes.controller import ControllerNode, main, NODE_PARAMETERS
from antisway_ros.nodes.ros_common import MEASUREMENT_FIELDS, qos_profile
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, String
from std_srvs.srv import Trigger

SWAY, VELOCITY, POSITION, CABLE = range(4)
TOPICS = [t.name for t in interfaces.MEASUREMENT_TOPICS]
FIELDS = MEASUREMENT_FIELDS
REST = (0.0, 0.0, 0.0, 10.0)   # sway rad, velocity m/s, position m, cable m
SAFETY_NET_S = 20.0            # wall-time bound of one wait: a hung test, not a timing check


class ScriptedGantry(Node):
    """Plays gantry and operator; records what the controller publishes."""

    def __init__(self, context, command_array_topic=None):
        super().__init__('scripted_gantry', context=context)
        self.clock_pub = self.create_publisher(Clock, interfaces.CLOCK.name,
                                               qos_profile(interfaces.CLOCK.qos))
        self.reading_pubs = [self.create_publisher(Float64, t.name, qos_profile(t.qos))
                             for t in interfaces.MEASUREMENT_TOPICS]
        self.joint_pub = self.create_publisher(JointState, 'joint_states',
                                               qos_profile(interfaces.SENSOR_QOS))
        self.target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.commands, self.modes, self.states, self.diagnostics = [], [], [], []
        self.arrays = []
        self.create_subscription(Float64, interfaces.VELOCITY_COMMAND.name,
                                 lambda m: self.commands.append(m.data),
                                 qos_profile(interfaces.VELOCITY_COMMAND.qos))
        if command_array_topic is not None:
            self.create_subscription(Float64MultiArray, command_array_topic, self.on_array,
                                     qos_profile(interfaces.VELOCITY_COMMAND.qos))
        self.create_subscription(String, interfaces.CONTROLLER_MODE.name,
                                 lambda m: self.modes.append(m.data),
                                 qos_profile(interfaces.CONTROLLER_MODE.qos))
        self.create_subscription(Float64MultiArray, interfaces.CONTROLLER_STATE.name,
                                 self.states.append, qos_profile(interfaces.CONTROLLER_STATE.qos))
        self.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 self.diagnostics.append, qos_profile(interfaces.DIAGNOSTICS.qos))

    def on_array(self, msg):
        self.arrays.append(list(msg.data))
        self.commands.append(msg.data)

    def clock(self, t):
        ns = round(t * 1e9)
        self.clock_pub.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))

    def sample(self, t, values=REST, only=range(4)):
        """Publish /clock = t, then the readings (of the topics in ``only``)."""
        self.clock(t)
        for index in only:
            self.reading_pubs[index].publish(Float64(data=float(values[index])))

    def target(self, x):
        self.target_pub.publish(Float64(data=float(x)))


@pytest.fixture
def rig():
    """
    Return a function building (controller, gantry, spin_until) with overrides.

    ``rig.context`` is the context, for nodes a test makes before the controller.
    """
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []

    def spin_until(condition):
        deadline = time.monotonic() + SAFETY_NET_S
        while not condition() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return condition()

    def build(command_array_topic=None, **overrides):
        overrides.setdefault('autostart', True)
        params = [Parameter('use_sim_time', value=True),
                  Parameter('diagnostics_rate_hz', value=10.0)]
        params += [Parameter(k, value=v) for k, v in overrides.items()]
        gantry = ScriptedGantry(ctx, command_array_topic)
        nodes.append(gantry)
        executor.add_node(gantry)
        controller = ControllerNode(context=ctx, parameter_overrides=params)
        nodes.append(controller)
        executor.add_node(controller)
        # The target topic is volatile: a target sent before discovery would be lost.
        inputs = ([gantry.joint_pub] if overrides.get('input') == 'joint_state'
                  else gantry.reading_pubs)
        # Both ends of the best-effort sensor topics: a reading sent before the
        # subscriber has matched its publisher would be lost.
        assert spin_until(lambda: gantry.target_pub.get_subscription_count() > 0 and all(
            pub.get_subscription_count() > 0 for pub in inputs)
            and controller.inputs_matched())
        # The mode topic is latched and the controller publishes 'idle' at construction:
        # once that has arrived, the gantry hears every later mode change (on a slow
        # machine the commands could otherwise match before the modes did).
        assert spin_until(lambda: gantry.modes)
        return controller, gantry, spin_until

    build.context = ctx

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def remove(node):
        nodes.remove(node)
        executor.remove_node(node)
        node.destroy_node()

    build.add, build.remove = add, remove
    build.spin_until = spin_until
    yield build
    executor.shutdown()
    for node in reversed(nodes):
        node.destroy_node()
    ctx.try_shutdown()


def latest_diagnostic(gantry, spin_until, t_after):
    """Advance the clock past t_after and return the first report stamped after it."""
    def stamped_after(report):
        stamp = report.header.stamp
        return stamp.sec + stamp.nanosec * 1e-9 > t_after

    gantry.clock(t_after + 0.15)
    assert spin_until(lambda: any(stamped_after(r) for r in gantry.diagnostics))
    status = next(r for r in gantry.diagnostics if stamped_after(r)).status[0]
    return status, {kv.key: kv.value for kv in status.values}


def call(controller, gantry, spin_until, service):
    """Call the controller's std_srvs/Trigger ``~/<service>`` and return the response."""
    client = gantry.create_client(Trigger, f'{controller.get_fully_qualified_name()}/{service}')
    assert spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    assert spin_until(future.done)
    gantry.destroy_client(client)
    return future.result()


def test_one_command_per_complete_sample_with_the_state_layout(rig):
    controller, gantry, spin_until = rig()
    assert spin_until(lambda: gantry.modes == ['idle'])
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    for k in range(3):
        gantry.sample(0.01 * k)
        assert spin_until(lambda: len(gantry.commands) == len(gantry.states) == k + 1)
    # A 20 m move from rest is a long move: the start arc runs at +Vmax (1 m/s default).
    assert gantry.commands[0] == pytest.approx(1.0)
    assert spin_until(lambda: gantry.modes[-1] == 'start')
    state = gantry.states[0]
    assert state.layout.dim[0].label == ','.join(RECORD_FIELDS)
    assert len(state.data) == len(RECORD_FIELDS)
    fields = dict(zip(RECORD_FIELDS, state.data))
    assert fields['target_position_m'] == 20.0
    assert fields['velocity_command_mps'] == gantry.commands[0]
    # Each record names the sample it decided on: the /clock its readings came with.
    stamps = [(r.data[-3], r.data[-2], r.data[-1]) for r in gantry.states]
    assert stamps == [(0.0, 0.0, 0.0), (0.0, 10_000_000.0, 0.0), (0.0, 20_000_000.0, 0.0)]


@pytest.mark.parametrize('index, bad', [
    (SWAY, math.nan), (VELOCITY, math.inf), (POSITION, -math.inf), (CABLE, math.nan),
    (CABLE, 0.0), (CABLE, -1.0), (CABLE, 0.4), (CABLE, 60.0)])
def test_bad_reading_is_rejected_counted_and_never_moves_the_drive(rig, index, bad):
    controller, gantry, spin_until = rig()   # cable range [0.5, 50] m by default
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    first = [0.02, 0.1, 1.0, 9.0]
    first[index] = bad
    gantry.sample(0.0, first)
    # The tick is answered, with 0: the law waits for a usable reading of that sensor.
    assert spin_until(lambda: len(gantry.commands) == 1)
    assert gantry.commands == [0.0]
    status, keys = latest_diagnostic(gantry, spin_until, 0.0)
    assert keys[f'rejected {FIELDS[index]}'] == '1'
    assert status.level == DiagnosticStatus.WARN
    # The next good sample moves (a 20 m move starts at +Vmax), and only the bad
    # measurement counted a rejection.
    gantry.sample(0.2, (0.01, 0.1, 1.01, 9.0))
    assert spin_until(lambda: gantry.commands[-1] > 0.0)
    assert controller.rejected_counts == {f: int(f == FIELDS[index])
                                          for f in FIELDS + ('sway_rate_radps',)}


def test_cable_length_range_follows_the_parameters(rig):
    controller, gantry, spin_until = rig(cable_max_m=5.0)
    gantry.sample(0.0)                         # 10 m: plausible by default, not here
    assert spin_until(lambda: len(gantry.commands) == 1)
    gantry.sample(0.01, (0.0, 0.0, 0.0, 4.0))
    assert spin_until(lambda: len(gantry.commands) == 2)
    assert controller.rejected_counts['cable_length_m'] == 1


def advance(controller, gantry, spin_until, t, only=range(4)):
    """
    Publish the sample at t and wait as a lockstep simulator does.

    A complete sample waits for the command answering it; an incomplete one (a silent
    sensor) only until the controller's clock has reached t.
    """
    count = len(gantry.commands)
    gantry.sample(t, only=only)
    assert spin_until(lambda: controller.get_clock().now().nanoseconds >= round(t * 1e9))
    if len(only) == 4:
        assert spin_until(lambda: len(gantry.commands) > count)


def silence_cable(controller, gantry, spin_until, t, until):
    """Publish every 10 ms from t to ``until`` without the cable; return the last time."""
    while t < until - 1e-9:
        t = round(t + 0.01, 6)
        advance(controller, gantry, spin_until, t, only=(SWAY, VELOCITY, POSITION))
    return t


def test_a_sensor_that_starts_late_is_awaited_and_the_held_target_then_moves(rig):
    # The sway sensor's topic is discovered 3 s after activation (a loaded machine, a
    # camera still booting): no fault, the drive held at 0 and the target kept.
    controller, gantry, spin_until = rig(measurement_timeout_s=0.2)
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    t = 0.0
    while t < 3.0:
        advance(controller, gantry, spin_until, t, only=(VELOCITY, POSITION, CABLE))
        t = round(t + 0.05, 6)
    status, _ = latest_diagnostic(gantry, spin_until, t)
    assert status.level == DiagnosticStatus.WARN and 'sway_angle_rad' in status.message
    assert 'fault' not in gantry.modes and set(gantry.commands) <= {0.0}
    t = round(t + 0.2, 6)
    advance(controller, gantry, spin_until, t)       # the sway sensor is up
    assert gantry.commands[-1] > 0.5                 # the 20 m move starts at +Vmax


@pytest.mark.parametrize('auto_resume', [False, True])
def test_stale_topic_latches_a_fault_until_reset_unless_auto_resume(rig, auto_resume):
    controller, gantry, spin_until = rig(measurement_timeout_s=0.2, auto_resume=auto_resume)
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    gantry.sample(0.0)
    assert spin_until(lambda: len(gantry.commands) == 1 and gantry.commands[0] > 0.0)
    # The cable sensor goes silent.
    t = silence_cable(controller, gantry, spin_until, 0.0, 0.3)
    assert spin_until(lambda: gantry.modes[-1] == 'fault')
    assert gantry.commands[-1] == 0.0
    status, keys = latest_diagnostic(gantry, spin_until, t)
    assert status.level == DiagnosticStatus.ERROR
    assert 'cable_length_m' in status.message

    t = round(t + 0.2, 6)                      # past the report's clock
    count = len(gantry.commands)
    advance(controller, gantry, spin_until, t)   # every sensor again
    if auto_resume:                            # today's simulation behaviour: on it goes
        for _ in range(10):
            if gantry.commands[-1] > 0.0:
                break
            t = round(t + 0.01, 6)
            advance(controller, gantry, spin_until, t)
        assert gantry.commands[-1] > 0.0
        return
    # Latched: data back is not enough; the drive stays stopped, and a target sent now
    # is refused (taken, the reset would drop it), not reported accepted.
    gantry.target(30.0)
    for _ in range(5):
        t = round(t + 0.01, 6)
        advance(controller, gantry, spin_until, t)
    assert spin_until(lambda: len(gantry.commands) >= count + 5)
    assert set(gantry.commands[count - 1:]) == {0.0} and gantry.modes[-1] == 'fault'
    assert controller.target_position_m == 20.0
    reset = call(controller, gantry, spin_until, 'reset_fault')
    assert reset.success, reset.message
    # After the reset the crane waits for a new target: the old move is dropped.
    t = round(t + 0.01, 6)
    gantry.sample(t)
    assert spin_until(lambda: gantry.modes[-1] == 'idle')
    assert gantry.commands[-1] == 0.0
    gantry.target(5.0)
    assert spin_until(lambda: controller.target_position_m == 5.0)
    t = round(t + 0.01, 6)
    gantry.sample(t)
    assert spin_until(lambda: gantry.commands[-1] > 0.0)


def test_target_outside_the_rails_is_refused_and_the_previous_kept(rig):
    controller, gantry, spin_until = rig(rail_min_m=0.0, rail_max_m=100.0)
    targets = []

    def step_and_read_target(t):
        gantry.sample(t)
        assert spin_until(lambda: len(gantry.states) == len(targets) + 1)
        targets.append(dict(zip(RECORD_FIELDS, gantry.states[-1].data))['target_position_m'])

    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    step_and_read_target(0.0)
    for refused in (150.0, -0.5, math.nan, math.inf):
        gantry.target(refused)
        step_and_read_target(0.01 * (len(targets)))
    gantry.target(30.0)                          # a valid change still goes through
    step_and_read_target(0.1)
    assert targets == [20.0] * 5 + [30.0]
    assert controller.target_position_m == 30.0


def test_parameter_update_out_of_range_is_refused_with_a_reason(rig):
    controller, gantry, spin_until = rig()
    before = controller.config
    cases = {
        'v_max_mps': 20.0,        # outside the descriptor range (0, 10] m/s
        'g_mps2': 0.0,            # the open end of (0, 30]: only our validation sees it
        'rail_min_m': 200.0,      # in its own range, but above rail_max_m = 100 m
        'switch_line': 'spline',  # not one of the choices
    }
    for name, value in cases.items():
        result = controller.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, name
        assert name in result.reason
        assert controller.get_parameter(name).value == getattr(before, name)
    assert controller.config == before
    read_only = controller.set_parameters([Parameter('measurement_timeout_s', value=1.0)])[0]
    assert not read_only.successful and 'read-only' in read_only.reason


def test_valid_runtime_update_is_applied(rig):
    controller, gantry, spin_until = rig()
    result = controller.set_parameters_atomically([
        Parameter('dead_zone_position_m', value=0.02),
        Parameter('switch_line', value='piecewise_linear')])
    assert result.successful
    assert controller.config.dead_zone_position_m == 0.02
    assert controller.config.switch_line == 'piecewise_linear'


def test_descriptors_carry_units_ranges_and_read_only():
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = ControllerNode(context=ctx)
        v_max = node.describe_parameter('v_max_mps')
        assert 'm/s' in v_max.description and not v_max.read_only
        rng = v_max.floating_point_range[0]
        assert (rng.from_value, rng.to_value, rng.step) == (0.0, 10.0, 0.0)
        assert node.describe_parameter('measurement_timeout_s').read_only
        assert all(node.has_parameter(p.name) for p in CONTROLLER_PARAMETERS + NODE_PARAMETERS)
        node.destroy_node()
    finally:
        ctx.try_shutdown()


@pytest.mark.parametrize('overrides, named', [
    ({'v_max_mps': 20.0}, 'v_max_mps'),
    ({'rail_min_m': 50.0, 'rail_max_m': 10.0}, 'rail_min_m'),
    ({'measurement_timeout_s': 0.0}, 'measurement_timeout_s'),
    ({'v_max_mps': 1}, 'v_max_mps'),             # an int where a float is declared
])
def test_invalid_start_up_parameters_raise_naming_the_parameter(overrides, named):
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ParameterError, match=named):
            ControllerNode(context=ctx, parameter_overrides=[
                Parameter(k, value=v) for k, v in overrides.items()])
    finally:
        ctx.try_shutdown()


def test_help_lists_parameters_and_topics_without_starting_ros(capsys):
    assert main(['controller', '--help']) == 0
    text = capsys.readouterr().out
    for spec in CONTROLLER_PARAMETERS + NODE_PARAMETERS:
        assert spec.name in text
    for topic in interfaces.MEASUREMENT_TOPICS + (interfaces.VELOCITY_COMMAND,):
        assert topic.name in text
    assert not rclpy.ok()


# -- lifecycle and operator inputs ------------------------------------------------------
def change_state(controller, gantry, spin_until, transition):
    """Request a lifecycle transition through the node's service (``ros2 lifecycle set``)."""
    client = gantry.create_client(
        ChangeState, f'{controller.get_fully_qualified_name()}/change_state')
    assert spin_until(client.service_is_ready)
    future = client.call_async(ChangeState.Request(transition=Transition(id=transition)))
    assert spin_until(future.done)
    gantry.destroy_client(client)
    return future.result().success


def test_unconfigured_controller_commands_nothing_and_takes_no_target(rig):
    controller, gantry, spin_until = rig(autostart=False)
    gantry.target(20.0)
    for k in range(5):
        advance(controller, gantry, spin_until, 0.01 * k, only=(SWAY, VELOCITY, POSITION))
        gantry.sample(0.01 * k)
    status, _ = latest_diagnostic(gantry, spin_until, 0.05)
    assert gantry.commands == [] and gantry.states == []
    assert math.isnan(controller.target_position_m)
    assert 'unconfigured' in status.message
    # configure: the law is built, still nothing commanded; activate: it runs.
    assert change_state(controller, gantry, spin_until, Transition.TRANSITION_CONFIGURE)
    advance(controller, gantry, spin_until, 0.3, only=(SWAY,))
    assert gantry.commands == [] and controller.law is not None
    assert change_state(controller, gantry, spin_until, Transition.TRANSITION_ACTIVATE)
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    advance(controller, gantry, spin_until, 0.31)
    assert gantry.commands[-1] > 0.0


def test_a_target_latched_before_the_start_moves_nothing(rig):
    # A latched target from some earlier run, waiting for any late joiner.
    old = rig.add(Node('old_operator', context=rig.context))
    latched = old.create_publisher(Float64, interfaces.TARGET_POSITION.name,
                                   qos_profile(interfaces.LATCHED_QOS))
    latched.publish(Float64(data=20.0))
    controller, gantry, spin_until = rig()
    assert spin_until(lambda: latched.get_subscription_count() > 0)
    for k in range(20):
        advance(controller, gantry, spin_until, 0.01 * k)
    assert set(gantry.commands) == {0.0} and len(gantry.commands) == 20
    assert math.isnan(controller.target_position_m)


def test_emergency_stop_commands_zero_at_once_and_latches_until_reset(rig):
    controller, gantry, spin_until = rig()
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    advance(controller, gantry, spin_until, 0.0)
    assert gantry.commands[-1] > 0.0
    count = len(gantry.commands)
    response = call(controller, gantry, spin_until, 'emergency_stop')
    assert response.success
    # 0 before any further sample: the stop does not wait for the control clock.
    assert spin_until(lambda: len(gantry.commands) == count + 1)
    assert gantry.commands[-1] == 0.0
    assert spin_until(lambda: gantry.modes[-1] == 'fault')
    for k in range(1, 6):
        advance(controller, gantry, spin_until, 0.01 * k)
    assert set(gantry.commands[count:]) == {0.0}
    assert call(controller, gantry, spin_until, 'reset_fault').success
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    advance(controller, gantry, spin_until, 0.06)
    assert gantry.commands[-1] > 0.0


def test_a_fault_gone_before_the_next_report_is_still_reported_error(rig):
    controller, gantry, spin_until = rig(hardware_id='crane7')
    advance(controller, gantry, spin_until, 0.0)
    status, _ = latest_diagnostic(gantry, spin_until, 0.0)
    assert status.level == DiagnosticStatus.OK, status.message
    assert status.hardware_id == 'crane7'
    advance(controller, gantry, spin_until, 0.16)
    # An emergency stop and its reset, both inside one report period (0.1 s).
    assert call(controller, gantry, spin_until, 'emergency_stop').success
    assert call(controller, gantry, spin_until, 'reset_fault').success
    assert controller.law.fault is None
    status, _ = latest_diagnostic(gantry, spin_until, 0.2)
    assert status.level == DiagnosticStatus.ERROR
    assert 'emergency stop' in status.message
    # Reported once: the report after is no longer ERROR (WARN: the sensors of this
    # test come sparsely, far below the control rate).
    status, _ = latest_diagnostic(gantry, spin_until, 0.4)
    assert status.level == DiagnosticStatus.WARN and 'emergency' not in status.message


def test_stop_service_drops_the_target(rig):
    controller, gantry, spin_until = rig()
    assert not call(controller, gantry, spin_until, 'reset_fault').message.startswith('fault')
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    advance(controller, gantry, spin_until, 0.0)
    assert gantry.commands[-1] > 0.0
    assert call(controller, gantry, spin_until, 'stop').success
    # The move goes on as a braking to rest (tested in closed loop), without a target.
    advance(controller, gantry, spin_until, 0.01)
    assert spin_until(lambda: len(gantry.states) == 2)
    assert math.isnan(dict(zip(STATE_FIELDS, gantry.states[-1].data))['target_position_m'])
    assert math.isnan(controller.target_position_m)


def test_a_second_controller_is_refused_and_a_foreign_publisher_faults(rig):
    controller, gantry, spin_until = rig()
    with pytest.raises(ParameterError, match='other publisher'):
        ControllerNode(context=rig.context, parameter_overrides=[
            Parameter('autostart', value=True), Parameter('use_sim_time', value=True)])
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    advance(controller, gantry, spin_until, 0.0)
    assert gantry.commands[-1] > 0.0
    # Another node starts commanding the same drive.
    intruder = rig.add(Node('intruder', context=rig.context))
    intruder.create_publisher(Float64, interfaces.VELOCITY_COMMAND.name,
                              qos_profile(interfaces.VELOCITY_COMMAND.qos))
    status, _ = latest_diagnostic(gantry, spin_until, 0.1)
    assert status.level == DiagnosticStatus.ERROR
    assert interfaces.VELOCITY_COMMAND.name in status.message
    assert gantry.modes[-1] == 'fault' and gantry.commands[-1] == 0.0
    reset = call(controller, gantry, spin_until, 'reset_fault')
    assert not reset.success and 'other publisher' in reset.message


# -- control clock, stamped inputs, ros2_control output ------------------------------------
#: Mixed sensor rates, Hz, and phases, s, within the ranges of real cranes.
MIXED = {'sway_angle_rad': (40.0, 0.003), 'trolley_velocity_mps': (200.0, 0.0),
         'trolley_position_m': (50.0, 0.0011), 'cable_length_m': (5.0, 0.037)}
#: The ends of issue 10's ranges (angle 20-100 Hz, encoders 50-1000 Hz, cable 5-100 Hz).
SLOW_ANGLE = {'sway_angle_rad': (20.0, 0.013), 'trolley_velocity_mps': (50.0, 0.007),
              'trolley_position_m': (1000.0, 0.0004), 'cable_length_m': (100.0, 0.006)}
FAST_ANGLE = {'sway_angle_rad': (100.0, 0.0045), 'trolley_velocity_mps': (1000.0, 0.0002),
              'trolley_position_m': (200.0, 0.001), 'cable_length_m': (50.0, 0.013)}
IN_STEP = {name: (100.0, 0.0) for name in MIXED}
CONTROL_PERIOD_NS = 10_000_000


def run_closed_loop(controller, gantry, spin_until, rates, target_m, duration_s):
    """
    Move a simulated crane with sensors at their own rates and phases; return a record.

    The test is the crane: the plant (antisway_ros.core) advances between events, each
    sensor publishes its true value at its own instants, the control ticks every 10 ms
    are awaited like a lockstep simulator awaits its command.  Returns (ticks since the
    controller knows every sensor's rate (two readings of each), commands answering
    them, settled time s or None, final position m, final sway amplitude m).
    """
    plant = GantryPlant(PlantConfig(), seed=0)
    end_ns = round(duration_s * 1e9)
    instants = {}
    for index, name in enumerate(MEASUREMENT_FIELDS):
        rate, phase = rates[name]
        for k in range(int(duration_s * rate) + 1):
            ns = round((phase + k / rate) * 1e9)
            if ns <= end_ns:
                instants.setdefault(ns, set()).add(index)
    for ns in range(0, end_ns + 1, CONTROL_PERIOD_NS):
        instants.setdefault(ns, set())
    gantry.target(target_m)
    assert spin_until(lambda: controller.target_position_m == target_m)
    command, t_prev, ticks, answered, settled = 0.0, 0.0, 0, 0, None
    heard = {}    # sensor -> readings so far
    for ns in sorted(instants):
        t = ns * 1e-9
        if t > t_prev:
            plant.advance(command, t - t_prev)
        t_prev = t
        state = plant.state
        values = (state.sway_angle_rad, state.trolley_velocity_mps, state.trolley_position_m,
                  state.cable_length_m)
        received = controller.input_messages
        count = len(gantry.commands)
        gantry.sample(t, values, only=sorted(instants[ns]))
        assert spin_until(lambda: controller.input_messages == received + len(instants[ns])
                          and controller.get_clock().now().nanoseconds >= ns)
        for index in instants[ns]:
            heard[index] = heard.get(index, 0) + 1
        if ns % CONTROL_PERIOD_NS == 0:
            # Answered, or waiting for a sensor (until the controller knows every rate).
            assert spin_until(lambda: len(gantry.commands) > count or controller.waiting_for)
            if len(heard) == 4 and min(heard.values()) >= 2:
                ticks += 1
                answered += len(gantry.commands) - count
        command = gantry.commands[-1] if gantry.commands else 0.0
        if settled is None and gantry.modes[-1] == 'settled':
            settled = t
    state = plant.state
    omega = math.sqrt(9.80665 / state.cable_length_m)
    sway = state.cable_length_m * math.hypot(state.sway_angle_rad,
                                             state.sway_rate_radps / omega)
    return ticks, answered, settled, state.trolley_position_m, sway


def expected_ticks(rates, duration_s):
    """Return the control ticks from the one at or after every sensor's second reading."""
    known_ns = max(round((phase + 1.0 / rate) * 1e9) for rate, phase in rates.values())
    first = -(-known_ns // CONTROL_PERIOD_NS)
    return round(duration_s * 1e9) // CONTROL_PERIOD_NS - first + 1


@pytest.mark.parametrize('rates', [MIXED, SLOW_ANGLE, FAST_ANGLE],
                         ids=['mixed', 'slow_angle', 'fast_angle'])
def test_mixed_rate_sensors_give_one_command_per_control_period_and_settle_as_in_step(
        rig, rates):
    controller, gantry, spin_until = rig()
    ticks, answered, settled, position, sway = run_closed_loop(
        controller, gantry, spin_until, rates, 3.0, 9.0)
    # Every tick from the one at which the slowest sensor's second reading gave its rate
    # (for 'mixed' the cable's, at 237 ms: 877 ticks from 240 ms to 9 s).
    assert answered == ticks == expected_ticks(rates, 9.0)
    # /diagnostics: the measured rates, and a WARN for the 5 Hz cable (far below 100 Hz).
    status, keys = latest_diagnostic(gantry, spin_until, 9.0)
    for topic, name in ((interfaces.CABLE_LENGTH, 'cable_length_m'),
                        (interfaces.TROLLEY_VELOCITY, 'trolley_velocity_mps'),
                        (interfaces.SWAY_ANGLE, 'sway_angle_rad')):
        assert float(keys['input rate_hz ' + topic.name]) == pytest.approx(rates[name][0])
    if rates is MIXED:
        assert status.level == DiagnosticStatus.WARN, status.message
        assert interfaces.CABLE_LENGTH.name in status.message
    # The same move with every sensor in step with the control clock, as the reference.
    rig.remove(controller)
    rig.remove(gantry)
    rig_controller, rig_gantry, _ = rig()
    ref_ticks, ref_answered, ref_settled, ref_position, ref_sway = run_closed_loop(
        rig_controller, rig_gantry, spin_until, IN_STEP, 3.0, 9.0)
    assert ref_answered == ref_ticks == 900   # from 10 ms: two readings at 0 and 10 ms
    assert settled is not None and ref_settled is not None
    assert settled == pytest.approx(ref_settled, rel=0.1)
    assert position == pytest.approx(3.0, abs=0.02) and sway < 0.03
    assert ref_position == pytest.approx(3.0, abs=0.02) and ref_sway < 0.03


def test_joint_state_in_and_joint_group_velocity_out(rig):
    controller, gantry, spin_until = rig(
        command_array_topic='/velocity_controller/commands', input='joint_state',
        output='joint_group_velocity', trolley_joint='rail', hoist_joint='winch',
        sway_joint='rope', cable_length_offset_m=12.0, cable_length_scale=-1.0,
        command_joint_index=1, command_joint_count=3)
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    latency_s = 0.015
    law = AntiSwayController(controller.config)   # the expectation, fed by hand
    law.set_target(20.0, 0.0)
    for k in range(3):
        t = 0.01 * k
        position, velocity, angle, rate = 0.1 * k, 0.05 * k, 0.001 * k, -0.002 * k
        msg = JointState(name=['winch', 'rope', 'other', 'rail'],
                         position=[2.0, angle, 5.0, position],
                         velocity=[0.0, rate, 0.0, velocity])
        stamp_ns = round((t - latency_s) * 1e9) if k else 0
        msg.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        count = len(gantry.arrays)
        gantry.clock(t)
        assert spin_until(lambda: controller.get_clock().now().nanoseconds >= round(t * 1e9))
        gantry.joint_pub.publish(msg)
        assert spin_until(lambda: len(gantry.arrays) > count)
        # cable = 12 m - 1 x 2.0 = 10 m; a zero stamp (k = 0) means "now".
        taken_s = t - latency_s if k else t
        sample = Sample(sway_angle_rad=Reading(angle, taken_s),
                        trolley_velocity_mps=Reading(velocity, taken_s),
                        trolley_position_m=Reading(position, taken_s),
                        cable_length_m=Reading(10.0, taken_s),
                        sway_rate_radps=Reading(rate, taken_s))
        expected = law.step(sample, t)
        assert spin_until(lambda: len(gantry.states) == k + 1)
        np.testing.assert_array_equal(gantry.states[k].data[:len(STATE_FIELDS)],
                                      expected.state_vector(), err_msg=f'k = {k}')
        array = gantry.arrays[-1]
        assert len(array) == 3 and array[0] == array[2] == 0.0
        assert array[1] == expected.velocity_command_mps
    assert gantry.arrays[0][1] > 0.0        # the 20 m move starts at +Vmax
