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
from antisway_ros.core.law import AntiSwayController, Mode
from antisway_ros.core.plant import Measurements
from antisway_ros.decisions import RECORD_FIELDS
from antisway_ros.nodes.controller import ControllerNode, main, NODE_PARAMETERS
from antisway_ros.nodes.ros_common import qos_profile
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Float64MultiArray, String

SWAY, VELOCITY, POSITION, CABLE = range(4)
TOPICS = [t.name for t in interfaces.MEASUREMENT_TOPICS]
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


def test_one_command_per_complete_sample_with_the_state_layout(rig):
    controller, gantry, spin_until = rig()
    assert spin_until(lambda: gantry.modes == ['idle'])
    gantry.target(20.0)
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
def test_bad_reading_is_rejected_counted_and_never_stepped(rig, index, bad):
    controller, gantry, spin_until = rig()   # cable range [0.5, 50] m by default
    gantry.target(20.0)
    first = [0.02, 0.1, 1.0, 9.0]
    first[index] = bad
    gantry.sample(0.0, first)
    status, keys = latest_diagnostic(gantry, spin_until, 0.0)
    assert keys['steps'] == '0' and gantry.commands == []
    assert keys[f'rejected {TOPICS[index]}'] == '1'
    assert status.level == DiagnosticStatus.WARN
    # The next good sample is stepped, once, and only the bad topic counted a rejection.
    second = (-0.01, 0.3, 2.0, 11.0)
    gantry.sample(0.2, second)
    assert spin_until(lambda: len(gantry.commands) == len(gantry.states) == 1)
    status, keys = latest_diagnostic(gantry, spin_until, 0.2)
    assert keys['steps'] == '1'
    assert controller.rejected_counts == {t: int(t == TOPICS[index]) for t in TOPICS}
    # The law saw the second sample alone, nothing of the first: a law of its own fed
    # just that sample decides the same.
    law = AntiSwayController(controller.config)
    law.set_target(20.0, 0.0)
    expected = law.step(Measurements(*second), 0.2).state_vector()
    np.testing.assert_array_equal(gantry.states[0].data[:len(expected)], expected)


def test_cable_length_range_follows_the_parameters(rig):
    controller, gantry, spin_until = rig(cable_max_m=5.0)
    gantry.sample(0.0)                         # 10 m: plausible by default, not here
    gantry.sample(0.01, (0.0, 0.0, 0.0, 4.0))
    assert spin_until(lambda: len(gantry.commands) == 1)
    assert controller.rejected_counts[TOPICS[CABLE]] == 1


def test_stale_topic_stops_the_drive_and_fresh_data_resumes(rig):
    controller, gantry, spin_until = rig(measurement_timeout_s=0.2)
    gantry.target(20.0)
    gantry.sample(0.0)
    assert spin_until(lambda: len(gantry.commands) == 1 and gantry.commands[0] > 0.0)
    # The cable sensor goes silent; the other three go on every 10 ms.
    t = 0.0
    while t < 0.3:
        t = round(t + 0.01, 6)
        gantry.sample(t, only=(SWAY, VELOCITY, POSITION))
    assert spin_until(lambda: len(gantry.commands) == 2)
    assert gantry.commands[1] == 0.0
    assert spin_until(lambda: gantry.modes[-1] == 'fault')
    # The stop comes with its record too, on the newest reading the controller had.
    assert spin_until(lambda: len(gantry.states) == 2)
    stop = dict(zip(RECORD_FIELDS, gantry.states[1].data))
    assert (stop['velocity_command_mps'], stop['mode_code']) == (0.0, Mode.FAULT.code)
    assert stop['sample_stamp_sec'] + 1e-9 * stop['sample_stamp_nanosec'] <= t + 1e-9
    assert stop['sample_stamp_sec'] + 1e-9 * stop['sample_stamp_nanosec'] > 0.2
    status, keys = latest_diagnostic(gantry, spin_until, t)
    assert status.level == DiagnosticStatus.ERROR
    assert TOPICS[CABLE] in status.message
    assert keys['stale_topics'] == TOPICS[CABLE]
    assert len(gantry.commands) == 2            # no step while a topic is missing

    t += 0.2
    gantry.sample(t)                            # every topic again: control resumes
    assert spin_until(lambda: len(gantry.commands) == 3)
    assert gantry.commands[2] > 0.0             # on to the same target
    assert spin_until(lambda: gantry.modes[-1] == 'start')
    status, keys = latest_diagnostic(gantry, spin_until, t)
    assert status.level == DiagnosticStatus.OK and keys['stale_topics'] == ''


def test_target_outside_the_rails_is_refused_and_the_previous_kept(rig):
    controller, gantry, spin_until = rig(rail_min_m=0.0, rail_max_m=100.0)
    targets = []

    def step_and_read_target(t):
        gantry.sample(t)
        assert spin_until(lambda: len(gantry.states) == len(targets) + 1)
        targets.append(dict(zip(RECORD_FIELDS, gantry.states[-1].data))['target_position_m'])

    gantry.target(20.0)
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
