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
from antisway_ros.core.scenario import Scenario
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
from std_msgs.msg import Float64, Float64MultiArray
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
    """
    A scripted controller: answers sample k with ``commands[k]`` (nothing past the end).

    ``command_topic`` set: it sends each command as a Float64MultiArray, the command
    itself (a float) or an array (a list), as a ros2_control controller would.
    ``joint_state_topic`` set: it also listens to the JointState readings there.
    """

    def __init__(self, context, commands=(), command_topic=None, joint_state_topic=None):
        super().__init__('scripted_drive', context=context)
        self.commands = list(commands)
        self.states, self.markers, self.clock, self.joint_states = [], [], [], []
        self.readings = [[] for _ in interfaces.MEASUREMENT_TOPICS]
        if command_topic is None:
            self.command_pub = self.create_publisher(
                Float64, interfaces.VELOCITY_COMMAND.name,
                qos_profile(interfaces.VELOCITY_COMMAND.qos))
        else:
            self.command_pub = self.create_publisher(
                Float64MultiArray, command_topic,
                qos_profile(interfaces.JOINT_GROUP_VELOCITY_COMMAND.qos))
        if joint_state_topic is not None:
            # Reliable with a long queue: a test reader that must miss nothing.
            self.create_subscription(JointState, joint_state_topic, self.joint_states.append,
                                     qos_profile(interfaces.QosSpec(True, False, 1000)))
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
            command = self.commands[k]
            if self.command_pub.msg_type is Float64:
                self.command_pub.publish(Float64(data=float(command)))
            else:
                data = command if isinstance(command, list) else [float(command)]
                self.command_pub.publish(Float64MultiArray(data=data))


@pytest.fixture
def rig():
    """Return build(commands, params) -> (sim node, drive, spin_until)."""
    contexts, nodes = [], []

    def build(commands, params, **drive_topics):
        ctx = Context()
        rclpy.init(context=ctx)
        contexts.append(ctx)
        executor = SingleThreadedExecutor(context=ctx)
        drive = Drive(ctx, commands, **drive_topics)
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


ROS2_CONTROL = {'output': 'joint_state', 'joint_state_topic': 'crane/joint_states',
                'trolley_joint': 'bridge_x', 'hoist_joint': 'winch', 'sway_joint': 'rope_swing',
                'input': 'joint_group_velocity', 'command_topic': 'crane_velocity/commands',
                'trolley_joint_index': 1}
ROS2_CONTROL_TOPICS = {'command_topic': 'crane_velocity/commands',
                       'joint_state_topic': 'crane/joint_states'}


def test_joint_state_out_and_joint_group_command_in_follow_the_core_plant(rig):
    # The trolley is joint 1 of the command array; the values beside it are decoys
    # a wrong index would drive with.
    velocities = [0.4, 0.8, 0.8, -0.2, 0.0, 0.5]
    commands = [[-0.7, c, 0.9] for c in velocities]
    params = {'sensors.rate_hz': 50.0, 'cable_length_m': 7.0, 'sway_angle_rad': 0.05,
              **QUIET, **LOCKSTEP, **ROS2_CONTROL}
    sim, drive, spin_until = rig(commands, params, **ROS2_CONTROL_TOPICS)
    n = len(commands) + 1
    assert spin_until(lambda: len(drive.joint_states) == n and len(drive.states) == n)
    spin_until.drain()
    assert len(drive.joint_states) == n == sim.samples_published
    # No reading on the four Float64 topics in this wiring.
    assert all(r == [] for r in drive.readings)
    # The core plant, built independently and stepped with the trolley's commands.
    plant = GantryPlant(PlantConfig(cable_length_m=7.0, sway_angle_rad=0.05,
                                    sensors=SensorModel(rate_hz=50.0)))
    for k, msg in enumerate(drive.joint_states):
        assert list(msg.name) == ['bridge_x', 'winch', 'rope_swing']
        assert stamp_s(msg.header.stamp) == pytest.approx(0.02 * k, abs=1e-9)
        assert msg.header.stamp == drive.states[k].header.stamp
        s = plant.state
        assert list(msg.position) == pytest.approx(
            [s.trolley_position_m, s.cable_length_m, s.sway_angle_rad], abs=1e-12)
        assert list(msg.velocity[:2]) == pytest.approx(
            [s.trolley_velocity_mps, s.cable_rate_mps], abs=1e-12)
        assert math.isnan(msg.velocity[2])  # no sway-rate sensor
        if k < len(velocities):
            plant.advance(velocities[k], 0.02)
    assert drive.joint_states[-1].position[0] > 0.005  # it moved forward (decoys: -0.7, 0.9)


def test_joint_group_command_moves_an_ideal_drive_by_the_indexed_velocity(rig):
    velocities = [0.3, -0.6, 0.1]
    commands = [[c, 2.0] for c in velocities]
    params = {'sensors.rate_hz': 50.0, **QUIET, **IDEAL_DRIVE, **LOCKSTEP,
              'input': 'joint_group_velocity', 'trolley_joint_index': 0}
    sim, drive, spin_until = rig(commands, params,
                                 command_topic=interfaces.JOINT_GROUP_VELOCITY_COMMAND.name)
    assert spin_until(lambda: len(drive.states) == len(commands) + 1)
    x = [st.position[0] for st in drive.states]
    for k, c in enumerate(velocities):
        assert x[k + 1] - x[k] == pytest.approx(c * 0.02, abs=1e-12)


def test_command_array_too_short_for_the_index_is_ignored_and_the_drive_holds(rig):
    commands = [[0.0, 0.0, 0.5], [0.0, 0.25], [], [0.0, 0.0, -0.5]]
    params = {'sensors.rate_hz': 50.0, **QUIET, **IDEAL_DRIVE, **LOCKSTEP,
              'input': 'joint_group_velocity', 'trolley_joint_index': 2}
    sim, drive, spin_until = rig(commands, params,
                                 command_topic=interfaces.JOINT_GROUP_VELOCITY_COMMAND.name)
    assert spin_until(lambda: len(drive.states) == len(commands) + 1)
    v = [st.velocity[0] for st in drive.states]
    assert v[1:] == pytest.approx([0.5, 0.5, 0.5, -0.5], abs=1e-12)
    assert sim.plant.rejected_commands == 2


def test_joint_state_leaves_out_a_joint_in_a_dropout(rig, tmp_path):
    path = tmp_path / 'dropout.yaml'
    path.write_text(yaml.safe_dump({
        'duration_s': 1.0, 'targets': [{'time_s': 0.0, 'position_m': 1.0}],
        'plant': {'sensors': {'rate_hz': 20.0, 'angle_noise_rad': 0.0},
                  'dropouts': [{'start_s': 0.1, 'duration_s': 0.1}]}}))
    sim, drive, spin_until = rig([0.0] * 6, {'scenario': str(path), **LOCKSTEP,
                                             'output': 'joint_state'},
                                 joint_state_topic=interfaces.JOINT_STATES.name)
    assert spin_until(lambda: len(drive.joint_states) == 7)
    names = [list(m.name) for m in drive.joint_states]
    # Samples 2 and 3 (t = 0.10 and 0.15 s) have no angle reading: no sway joint.
    assert names == [['trolley', 'hoist', 'sway']] * 2 + [['trolley', 'hoist']] * 2 \
        + [['trolley', 'hoist', 'sway']] * 3
    assert all(len(m.position) == len(m.velocity) == len(m.name) for m in drive.joint_states)


@pytest.mark.parametrize('params, named', [
    ({'output': 'ros2_control'}, 'output'),
    ({'input': 'Float64MultiArray'}, 'input'),
    ({'input': 'joint_group_velocity', 'trolley_joint_index': -1}, 'trolley_joint_index'),
    ({'input': 'joint_group_velocity', 'command_topic': ''}, 'command_topic'),
    ({'input': 'joint_group_velocity', 'command_topic': 'bad topic!'}, 'command_topic'),
    ({'output': 'joint_state', 'hoist_joint': 'trolley'}, 'three different joints'),
    ({'output': 'joint_state', 'sway_joint': ' '}, 'sway_joint'),
    ({'output': 'joint_state', 'joint_state_topic': '2joints'}, 'joint_state_topic'),
])
def test_invalid_wiring_parameters_raise_naming_the_problem(params, named):
    test_invalid_parameters_raise_naming_the_problem(params, ParameterError, named)


TIMED_SCENARIO = {
    'duration_s': 1.0, 'seed': 4, 'targets': [{'time_s': 0.0, 'position_m': 1.0}],
    'plant': {'cable_length_m': 6.0, 'sway_angle_rad': 0.05, 'sensors': {
        'rate_hz': 100.0, 'sway_angle_rad': {'rate_hz': 50.0, 'phase_s': 0.004,
                                             'latency_s': 0.03},
        'trolley_position_m': {'rate_hz': 200.0},
        'cable_length_m': {'rate_hz': 10.0, 'latency_s': 0.05, 'stamped': False},
        'sway_rate_radps': {'rate_hz': 25.0, 'noise': 0.001}}}}
#: Readings delivered by then are compared (the run goes on a little past it).
COMPARED_UNTIL_S = 0.4


def timed_run(rig, tmp_path, output):
    """Run the scenario paced on sim time; return (drive, readings of the core plant)."""
    path = tmp_path / 'timed.yaml'
    path.write_text(yaml.safe_dump(TIMED_SCENARIO))
    sim, drive, spin_until = rig([], {
        'scenario': str(path), 'use_sim_clock': True, 'lockstep': False,
        'real_time_factor': 2.0, 'output': output},
        joint_state_topic=interfaces.JOINT_STATES.name)
    assert sim.period_s == pytest.approx(0.005)  # the fastest sensor's period
    # Until the 200 Hz position sensor has delivered past the compared span (the readers
    # may lag the clock).
    if output == 'joint_state':
        assert spin_until(lambda: drive.joint_states and stamp_s(
            drive.joint_states[-1].header.stamp) >= COMPARED_UNTIL_S + 0.05)
    else:
        assert spin_until(lambda: len(drive.readings[2]) >= 200 * (COMPARED_UNTIL_S + 0.05))
    # The core plant holding the same (zero) command, read in one go.
    scenario = Scenario.load(str(path))
    plant = GantryPlant(scenario.plant, scenario.seed)
    expected = [r for r in plant.run_to(0.0, COMPARED_UNTIL_S)
                if r.delivered_s <= COMPARED_UNTIL_S + 1e-9]
    return drive, expected


def test_sensors_on_their_own_clocks_as_joint_states(rig, tmp_path):
    drive, expected = timed_run(rig, tmp_path, 'joint_state')
    fields = {'trolley_position_m': ('trolley', 'position'),
              'trolley_velocity_mps': ('trolley', 'velocity'),
              'cable_length_m': ('hoist', 'position'),
              'sway_angle_rad': ('sway', 'position'), 'sway_rate_radps': ('sway', 'velocity')}
    published = {name: [] for name in fields}
    for msg in drive.joint_states:
        assert len(msg.name) == 1  # one reading, one joint
        for name, (joint, field) in fields.items():
            value = getattr(msg, field)[0]
            if msg.name[0] == joint and not math.isnan(value):
                published[name].append((stamp_s(msg.header.stamp), value))
    for name in fields:
        mine = [(r.reading.stamp_s, r.reading.value) for r in expected if r.measurement == name]
        assert len(published[name]) >= len(mine) > 0, name
        assert published[name][:len(mine)] == [pytest.approx(m, abs=1e-9) for m in mine], name
    # The stamps in closed form: the angle stamped when taken (0.004 + k / 50 s, delivered
    # 0.03 s later), the cable length unstamped, so stamped on delivery (k / 10 + 0.05 s).
    angle = [t for t, _ in published['sway_angle_rad']]
    assert angle[:19] == pytest.approx([0.004 + 0.02 * k for k in range(19)], abs=1e-9)
    cable = [t for t, _ in published['cable_length_m']]
    assert cable[:4] == pytest.approx([0.05, 0.15, 0.25, 0.35], abs=1e-9)
    assert len([t for t, _ in published['trolley_position_m'] if t <= 0.4 + 1e-9]) == 81
    # Published on delivery: the first angle reading (taken 0.004 s, delivered 0.034 s)
    # comes at the tick of 0.035 s, after the trolley readings of 0.030 s, before 0.035 s's.
    order = [(m.name[0], round(stamp_s(m.header.stamp), 6)) for m in drive.joint_states]
    first_angle = order.index(('sway', 0.004))
    assert max(i for i, o in enumerate(order) if o == ('trolley', 0.03)) < first_angle
    assert first_angle < min(i for i, o in enumerate(order) if o == ('trolley', 0.035))


def test_sensors_on_their_own_clocks_as_topics(rig, tmp_path):
    drive, expected = timed_run(rig, tmp_path, 'topics')
    assert drive.joint_states == []
    for topic_readings, name in zip(drive.readings, ('sway_angle_rad', 'trolley_velocity_mps',
                                                     'trolley_position_m', 'cable_length_m')):
        mine = [r.reading.value for r in expected if r.measurement == name]
        assert len(topic_readings) >= len(mine) > 0, name
        assert topic_readings[:len(mine)] == pytest.approx(mine, abs=1e-9), name


def test_sensors_on_their_own_clocks_in_real_time_are_stamped_from_the_start(rig, tmp_path):
    path = tmp_path / 'timed.yaml'
    path.write_text(yaml.safe_dump(TIMED_SCENARIO))
    sim, drive, spin_until = rig([], {'scenario': str(path), 'use_sim_clock': False,
                                      'output': 'joint_state'},
                                 joint_state_topic=interfaces.JOINT_STATES.name)
    assert spin_until(lambda: sum(m.name[0] == 'sway' and not math.isnan(m.position[0])
                                  for m in drive.joint_states) >= 3)
    assert drive.clock == []

    def ns(msg):
        return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec

    start = ns(drive.joint_states[0])  # the first tick's readings, t = 0
    assert start > 10 ** 18  # the system clock
    angle = [ns(m) - start for m in drive.joint_states
             if m.name[0] == 'sway' and not math.isnan(m.position[0])]
    # Plant time on the ROS clock from the first tick: 0.004 + k / 50 s.
    assert angle[:3] == [4_000_000, 24_000_000, 44_000_000]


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
