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
from antisway_ros.core.law import STATE_FIELDS
from antisway_ros.nodes.controller import ControllerNode, main, NODE_PARAMETERS
from antisway_ros.nodes.ros_common import MEASUREMENT_FIELDS, qos_profile
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Float64MultiArray, String
from std_srvs.srv import Trigger

SWAY, VELOCITY, POSITION, CABLE = range(4)
TOPICS = [t.name for t in interfaces.MEASUREMENT_TOPICS]
FIELDS = MEASUREMENT_FIELDS
REST = (0.0, 0.0, 0.0, 10.0)   # sway rad, velocity m/s, position m, cable m
SAFETY_NET_S = 20.0            # wall-time bound of one wait: a hung test, not a timing check


class ScriptedGantry(Node):
    """Plays gantry and operator; records what the controller publishes."""

    def __init__(self, context):
        super().__init__('scripted_gantry', context=context)
        self.clock_pub = self.create_publisher(Clock, interfaces.CLOCK.name,
                                               qos_profile(interfaces.CLOCK.qos))
        self.reading_pubs = [self.create_publisher(Float64, t.name, qos_profile(t.qos))
                             for t in interfaces.MEASUREMENT_TOPICS]
        self.target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.commands, self.modes, self.states, self.diagnostics = [], [], [], []
        self.create_subscription(Float64, interfaces.VELOCITY_COMMAND.name,
                                 lambda m: self.commands.append(m.data),
                                 qos_profile(interfaces.VELOCITY_COMMAND.qos))
        self.create_subscription(String, interfaces.CONTROLLER_MODE.name,
                                 lambda m: self.modes.append(m.data),
                                 qos_profile(interfaces.CONTROLLER_MODE.qos))
        self.create_subscription(Float64MultiArray, interfaces.CONTROLLER_STATE.name,
                                 self.states.append, qos_profile(interfaces.CONTROLLER_STATE.qos))
        self.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 self.diagnostics.append, qos_profile(interfaces.DIAGNOSTICS.qos))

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
    """Return a function building (controller, gantry, spin_until) with overrides."""
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []

    def build(**overrides):
        overrides.setdefault('autostart', True)
        params = [Parameter('use_sim_time', value=True),
                  Parameter('diagnostics_rate_hz', value=10.0)]
        params += [Parameter(k, value=v) for k, v in overrides.items()]
        controller = ControllerNode(context=ctx, parameter_overrides=params)
        gantry = ScriptedGantry(ctx)
        nodes.extend([controller, gantry])
        executor.add_node(controller)
        executor.add_node(gantry)

        def spin_until(condition):
            deadline = time.monotonic() + SAFETY_NET_S
            while not condition() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            return condition()

        # The target topic is volatile: a target sent before discovery would be lost.
        assert spin_until(lambda: gantry.target_pub.get_subscription_count() > 0 and all(
            pub.get_subscription_count() > 0 for pub in gantry.reading_pubs))

        return controller, gantry, spin_until

    yield build
    executor.shutdown()
    for node in nodes:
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
    assert state.layout.dim[0].label == ','.join(STATE_FIELDS)
    assert len(state.data) == len(STATE_FIELDS)
    fields = dict(zip(STATE_FIELDS, state.data))
    assert fields['target_position_m'] == 20.0
    assert fields['velocity_command_mps'] == gantry.commands[0]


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


@pytest.mark.parametrize('auto_resume', [False, True])
def test_stale_topic_latches_a_fault_until_reset_unless_auto_resume(rig, auto_resume):
    controller, gantry, spin_until = rig(measurement_timeout_s=0.2, auto_resume=auto_resume)
    gantry.target(20.0)
    assert spin_until(lambda: controller.target_position_m == 20.0)
    gantry.sample(0.0)
    assert spin_until(lambda: len(gantry.commands) == 1 and gantry.commands[0] > 0.0)
    t = silence_cable(controller, gantry, spin_until, 0.0, 0.3)       # the cable sensor goes silent
    assert spin_until(lambda: gantry.modes[-1] == 'fault')
    assert gantry.commands[-1] == 0.0
    status, keys = latest_diagnostic(gantry, spin_until, t)
    assert status.level == DiagnosticStatus.ERROR
    assert 'cable_length_m' in status.message

    t = round(t + 0.01, 6)
    gantry.sample(t)                           # every sensor again
    count = len(gantry.commands)
    assert spin_until(lambda: len(gantry.commands) > count)
    if auto_resume:                            # today's simulation behaviour: on it goes
        assert spin_until(lambda: gantry.commands[-1] > 0.0)
        return
    # Latched: data back is not enough; the drive stays stopped.
    for _ in range(5):
        t = round(t + 0.01, 6)
        advance(controller, gantry, spin_until, t)
    assert spin_until(lambda: len(gantry.commands) >= count + 5)
    assert set(gantry.commands[count - 1:]) == {0.0} and gantry.modes[-1] == 'fault'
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
        targets.append(dict(zip(STATE_FIELDS, gantry.states[-1].data))['target_position_m'])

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
