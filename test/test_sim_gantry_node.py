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
The simulated-gantry node driven by a scripted drive controller, in one executor.

Expectations come from kinematics (an ideal drive moves x by c * dt per sample), from
the markers' geometry, and from the core plant stepped directly in the test.
"""

import math
import time

from antisway_ros import interfaces
from antisway_ros.core.drive import DriveModel
from antisway_ros.core.errors import ParameterError, ScenarioError
from antisway_ros.core.plant import GantryPlant, PlantConfig, SensorModel
from antisway_ros.nodes.ros_common import qos_profile
from antisway_ros.nodes.sim_gantry import SimGantryNode
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import Marker, MarkerArray
import yaml

SAFETY_NET_S = 20.0   # wall-time bound of one wait: a hung test, not a timing check
QUIET = {'sensors.angle_noise_rad': 0.0, 'sensors.velocity_noise_mps': 0.0,
         'sensors.position_noise_m': 0.0, 'sensors.cable_length_noise_m': 0.0}
IDEAL_DRIVE = {'drive.lag_s': 0.0, 'drive.accel_limit_mps2': math.inf}
LOCKSTEP = {'use_sim_clock': True, 'lockstep': True, 'lockstep_timeout_s': 30.0}


def stamp_s(msg_stamp):
    return msg_stamp.sec + msg_stamp.nanosec * 1e-9


class Drive(Node):
    """A scripted controller: answers sample k with ``commands[k]`` (nothing past the end)."""

    def __init__(self, context, commands=()):
        super().__init__('scripted_drive', context=context)
        self.commands = list(commands)
        self.states, self.markers, self.clock = [], [], []
        self.readings = [[] for _ in interfaces.MEASUREMENT_TOPICS]
        self.command_pub = self.create_publisher(
            Float64, interfaces.VELOCITY_COMMAND.name,
            qos_profile(interfaces.VELOCITY_COMMAND.qos))
        for topic, store in zip(interfaces.MEASUREMENT_TOPICS, self.readings):
            self.create_subscription(Float64, topic.name, lambda m, s=store: s.append(m.data),
                                     qos_profile(topic.qos))
        self.create_subscription(JointState, interfaces.TRUE_STATE.name, self.on_state,
                                 qos_profile(interfaces.TRUE_STATE.qos))
        self.create_subscription(MarkerArray, interfaces.MARKERS.name, self.markers.append,
                                 qos_profile(interfaces.MARKERS.qos))
        self.create_subscription(Clock, interfaces.CLOCK.name,
                                 lambda m: self.clock.append(stamp_s(m.clock)),
                                 qos_profile(interfaces.CLOCK.qos))

    def on_state(self, msg):
        k = len(self.states)
        self.states.append(msg)
        if k < len(self.commands):
            self.command_pub.publish(Float64(data=float(self.commands[k])))


@pytest.fixture
def rig():
    """Return build(commands, params) -> (sim node, drive, spin_until)."""
    contexts, nodes = [], []

    def build(commands, params):
        ctx = Context()
        rclpy.init(context=ctx)
        contexts.append(ctx)
        executor = SingleThreadedExecutor(context=ctx)
        drive = Drive(ctx, commands)
        sim = SimGantryNode(context=ctx, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        nodes.extend([sim, drive])
        executor.add_node(sim)
        executor.add_node(drive)

        def spin_until(condition):
            deadline = time.monotonic() + SAFETY_NET_S
            while not condition() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            return condition()

        def drain():
            for _ in range(20):
                executor.spin_once(timeout_sec=0.0)

        spin_until.drain = drain
        return sim, drive, spin_until

    yield build
    for node in nodes:
        node.destroy_node()
    for ctx in contexts:
        ctx.try_shutdown()


def test_lockstep_advances_exactly_one_period_per_command(rig):
    commands = [0.1, 0.2, -0.3, 0.4, 0.0]
    sim, drive, spin_until = rig(commands, {'sensors.rate_hz': 50.0, **QUIET, **IDEAL_DRIVE,
                                            **LOCKSTEP})
    assert spin_until(lambda: len(drive.states) == len(commands) + 1)
    spin_until.drain()
    # One sample per command, none more (the drive stopped answering).
    assert len(drive.states) == len(commands) + 1 == sim.samples_published
    stamps = [stamp_s(s.header.stamp) for s in drive.states]
    assert stamps == pytest.approx([0.02 * k for k in range(len(commands) + 1)], abs=1e-9)
    assert drive.clock == stamps  # /clock announces each sample's time first
    x = [s.position[0] for s in drive.states]
    v = [s.velocity[0] for s in drive.states]
    for k, c in enumerate(commands):
        # An ideal drive jumps to the command and holds it for the period.
        assert v[k + 1] == pytest.approx(c, abs=1e-12)
        assert x[k + 1] - x[k] == pytest.approx(c * 0.02, abs=1e-12)


def test_non_finite_command_is_ignored_and_the_drive_holds(rig):
    commands = [0.5, math.nan, math.inf, -math.inf, 0.25]
    sim, drive, spin_until = rig(commands, {'sensors.rate_hz': 50.0, **QUIET, **IDEAL_DRIVE,
                                            **LOCKSTEP})
    assert spin_until(lambda: len(drive.states) == len(commands) + 1)
    v = [s.velocity[0] for s in drive.states]
    assert v[1:] == pytest.approx([0.5, 0.5, 0.5, 0.5, 0.25], abs=1e-12)
    assert sim.plant.rejected_commands == 3


def test_command_is_clamped_to_the_velocity_limit(rig):
    commands = [2.0, -5.0, 0.3]
    sim, drive, spin_until = rig(commands, {**QUIET, **IDEAL_DRIVE, **LOCKSTEP,
                                            'drive.velocity_limit_mps': 0.8})
    assert spin_until(lambda: len(drive.states) == len(commands) + 1)
    v = [s.velocity[0] for s in drive.states]
    assert v[1:] == pytest.approx([0.8, -0.8, 0.3], abs=1e-12)


def test_true_state_and_markers(rig):
    x0, length, theta0 = 3.0, 8.0, 0.1
    sim, drive, spin_until = rig([0.0] * 6, {
        'trolley_position_m': x0, 'cable_length_m': length, 'sway_angle_rad': theta0,
        'marker_every': 3, **QUIET, **LOCKSTEP})
    assert spin_until(lambda: len(drive.states) == 7 and len(drive.markers) == 3)
    first = drive.states[0]
    assert list(first.name) == ['trolley', 'hoist', 'sway']
    assert list(first.position) == pytest.approx([x0, length, theta0])
    assert list(first.velocity) == pytest.approx([0.0, 0.0, 0.0])
    # Markers of samples 0, 3 and 6, stamped like those samples' true state.
    assert [stamp_s(m.markers[0].header.stamp) for m in drive.markers] == \
        [stamp_s(drive.states[k].header.stamp) for k in (0, 3, 6)]
    trolley, cable, load = drive.markers[0].markers
    assert {m.header.frame_id for m in (trolley, cable, load)} == {'world'}
    assert (trolley.type, cable.type, load.type) == (Marker.CUBE, Marker.LINE_STRIP,
                                                     Marker.SPHERE)
    p = trolley.pose.position
    assert (p.x, p.y, p.z) == pytest.approx((x0, 0.0, 0.0))
    expected_load = (x0 + length * math.sin(theta0), 0.0, -length * math.cos(theta0))
    p = load.pose.position
    assert (p.x, p.y, p.z) == pytest.approx(expected_load)
    ends = [(q.x, q.y, q.z) for q in cable.points]
    assert ends == [pytest.approx((x0, 0.0, 0.0)), pytest.approx(expected_load)]
    # The pendulum swings freely: the true state follows the plant's motion.
    assert drive.states[6].position[2] != pytest.approx(theta0, abs=1e-6)


def run_readings(rig, seed, samples=20, command=0.3):
    sim, drive, spin_until = rig([command] * samples, {
        'seed': seed, 'sensors.rate_hz': 100.0, 'cable_length_m': 6.0, **LOCKSTEP})
    assert spin_until(lambda: len(drive.states) == samples
                      and all(len(r) == samples for r in drive.readings))
    return [r[:samples] for r in drive.readings]


def test_same_seed_same_samples_as_the_core_plant(rig):
    first = run_readings(rig, seed=7)
    second = run_readings(rig, seed=7)
    other_seed = run_readings(rig, seed=8)
    assert first == second
    assert first != other_seed
    # The core plant, configured independently and stepped in the simulator's order
    # (measure, then hold the command for one period), draws exactly the same samples.
    plant = GantryPlant(PlantConfig(cable_length_m=6.0, drive=DriveModel(velocity_limit_mps=5.0),
                                    sensors=SensorModel(rate_hz=100.0)), seed=7)
    expected = [[] for _ in range(4)]
    for _ in range(20):
        m = plant.measure()
        for store, value in zip(expected, (m.sway_angle_rad, m.trolley_velocity_mps,
                                           m.trolley_position_m, m.cable_length_m)):
            store.append(value)
        plant.advance(0.3, 0.01)
    assert first == expected


def test_without_a_controller_lockstep_advances_on_the_timeout(rig):
    sim, drive, spin_until = rig([], {
        'sensors.rate_hz': 50.0, 'use_sim_clock': True, 'lockstep': True,
        'lockstep_timeout_s': 0.01, 'trolley_velocity_mps': 0.5, **IDEAL_DRIVE, **QUIET})
    assert spin_until(lambda: len(drive.states) == 4)
    stamps = [stamp_s(s.header.stamp) for s in drive.states]
    assert stamps == pytest.approx([0.0, 0.02, 0.04, 0.06], abs=1e-9)
    x = [s.position[0] for s in drive.states]
    assert x == pytest.approx([0.0, 0.01, 0.02, 0.03])   # the held initial 0.5 m/s


def test_paced_sim_clock_and_real_time_modes(rig):
    sim, drive, spin_until = rig([0.2] * 5, {
        'use_sim_clock': True, 'lockstep': False, 'real_time_factor': 10.0})
    assert spin_until(lambda: len(drive.states) == 5)
    assert [stamp_s(s.header.stamp) for s in drive.states[:5]] == \
        pytest.approx([0.01 * k for k in range(5)], abs=1e-9)

    sim, drive, spin_until = rig([], {'use_sim_clock': False})
    assert spin_until(lambda: len(drive.states) == 3)
    # Real time: stamps from the system clock, and no /clock.
    assert stamp_s(drive.states[0].header.stamp) > 1.0e9
    assert drive.clock == []


def test_scenario_file_supplies_the_plant_and_seed(rig, tmp_path):
    path = tmp_path / 'hoist.yaml'
    path.write_text(yaml.safe_dump({
        'duration_s': 1.0, 'seed': 3, 'targets': [{'time_s': 0.0, 'position_m': 5.0}],
        'plant': {'trolley_position_m': 2.0, 'cable_length_m': 7.0,
                  'sensors': {'rate_hz': 20.0},
                  'hoist': [{'start_s': 0.0, 'to_m': 6.0, 'speed_mps': 0.5}]}}))
    # The node's own plant parameters are ignored once a scenario is named.
    params = {'scenario': str(path), 'cable_length_m': 20.0, **LOCKSTEP}
    sim, drive, spin_until = rig([0.0] * 4, params)
    assert spin_until(lambda: len(drive.states) == 5)
    stamps = [stamp_s(st.header.stamp) for st in drive.states]
    assert stamps == pytest.approx([0.05 * k for k in range(5)], abs=1e-9)
    # Hoisting from 7 m at 0.5 m/s: L = 7 - 0.5 t, dL/dt = -0.5.
    for st, t in zip(drive.states, stamps):
        assert st.position[:2] == pytest.approx([2.0, 7.0 - 0.5 * t])
        assert st.velocity[1] == pytest.approx(-0.5)


@pytest.mark.parametrize('params, error, named', [
    ({'cable_length_m': 0.0}, ParameterError, 'cable_length_m'),
    ({'sensors.rate_hz': 0.5}, ParameterError, 'sensors.rate_hz'),
    ({'drive.accel_limit_mps2': 0.0}, ParameterError, 'drive.accel_limit_mps2'),
    ({'scenario': '/nonexistent/scenario.yaml'}, ScenarioError, 'scenario'),
])
def test_invalid_parameters_raise_naming_the_problem(params, error, named):
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(error, match=named):
            SimGantryNode(context=ctx, parameter_overrides=[
                Parameter(k, value=v) for k, v in params.items()])
    finally:
        ctx.try_shutdown()


def test_without_fresh_commands_the_drive_stops_after_the_command_timeout(rig):
    # The controller answers ten samples with 1 m/s and then falls silent (dies).  An
    # ideal drive holds 1 m/s until 0.205 s of simulated time without a command have
    # passed, then stops at once: at most 10 + 21 samples (10 ms each) at 1 m/s.
    sim, drive, spin_until = rig([1.0] * 10, {
        **QUIET, **IDEAL_DRIVE, 'use_sim_clock': True, 'lockstep': True,
        'lockstep_timeout_s': 0.05, 'command_timeout_s': 0.205})
    assert spin_until(lambda: len(drive.states) >= 60)
    velocity = [s.velocity[0] for s in drive.states][:60]
    moving = [k for k, v in enumerate(velocity) if v == 1.0]
    assert moving and moving == list(range(moving[0], moving[-1] + 1))
    first_stopped = moving[-1] + 1
    assert 21 <= len(moving) <= 31
    assert set(velocity[first_stopped:]) == {0.0}
    position = [s.position[0] for s in drive.states]
    assert position[59] == position[first_stopped] == pytest.approx(0.01 * len(moving))
