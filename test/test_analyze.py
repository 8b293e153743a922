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
The analysis CLI: a recorded run gives the metrics of the run that produced it.

The runs are made by the core simulator and taped here into bags as the nodes publish
them and a recorder stamps them (built with the rosbags typestore, no ROS): the true
state per sample, one velocity command and one controller state per law step, the
mode on change, the target when it is set.  The recorder's receive times are varied
as seen in real recordings (on the sample's sim time, one sample late, far behind).
The simulator's own series and metrics are the independent expectation.  One test
records a live sim-time run of the nodes and compares it with the core run.
"""

from dataclasses import replace
import json
import math
from pathlib import Path
import shutil
import subprocess
import sys
import time

from antisway_ros import interfaces
from antisway_ros.bag import BagWriter
from antisway_ros.bag.writer import TYPESTORE
from antisway_ros.cli import analyze
from antisway_ros.cli.simulate import json_ready
from antisway_ros.core.law import Mode, STATE_FIELDS
from antisway_ros.core.scenario import Scenario
from antisway_ros.core.simulator import run_scenario
from antisway_ros.decisions import RECORD_FIELDS
from antisway_ros.nodes.controller import ControllerNode
from antisway_ros.nodes.recorder import RECORD_QUEUE_DEPTH, RecorderNode
from antisway_ros.nodes.ros_common import message_class, publish_when_matched, qos_profile
from antisway_ros.nodes.sim_gantry import SimGantryNode
from antisway_ros.plots import MODE_COLORS, RUN_COLORS
import matplotlib.image
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
import std_msgs.msg
import yaml

REPO_ROOT = Path(__file__).resolve().parent.parent
NOMINAL = REPO_ROOT / 'config' / 'scenarios' / 'nominal_20m.yaml'
SAMPLE_BAGS = REPO_ROOT / 'bags' / 'samples'
#: Time-derived metrics: the bag stores t_k = k / rate as integer nanoseconds
#: (builtin_interfaces/Time), so sums and differences of t agree to a few ulps of s.
TIME_METRICS = ('transfer_time_s', 'start_phase_s', 'cruise_phase_s', 'braking_phase_s',
                'excess_over_three_phase')
TIME_ATOL = 1e-12
PLANT_ARRAYS = ('trolley_position_m', 'trolley_velocity_mps', 'sway_angle_rad',
                'sway_rate_radps', 'cable_length_m', 'cable_rate_mps')
LAW_ARRAYS = ('command_mps', 'target_position_m', 'psi', 'phi', 'switch_line_phi',
              'braking_point_m')
MODE_CODES = [mode.value for mode in Mode]
PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
#: Wall time after which a ROS test stops waiting (a hang guard, not a timing check).
GIVE_UP_S = 60.0
#: A live ROS run against the core run: ROS time is integer nanoseconds, the core's
#: t_k = k / rate a float, so the law's sub-sample switch instants differ in the last
#: bits (intermediate set-points by ~1e-14 m/s) and the plant follows by as much.
LIVE_ATOL = 1e-9

Float64 = TYPESTORE.types['std_msgs/msg/Float64']
String = TYPESTORE.types['std_msgs/msg/String']
Header = TYPESTORE.types['std_msgs/msg/Header']
Stamp = TYPESTORE.types['builtin_interfaces/msg/Time']
JointState = TYPESTORE.types['sensor_msgs/msg/JointState']
Float64MultiArray = TYPESTORE.types['std_msgs/msg/Float64MultiArray']
MultiArrayLayout = TYPESTORE.types['std_msgs/msg/MultiArrayLayout']
MultiArrayDimension = TYPESTORE.types['std_msgs/msg/MultiArrayDimension']


def sample_stamps_ns(series):
    return np.round(series.t * 1e9).astype(np.int64)


def true_state(series, k, stamp_ns):
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return JointState(
        header=Header(stamp=Stamp(sec=sec, nanosec=nanosec), frame_id=''),
        name=['trolley', 'hoist', 'sway'],
        position=np.array([series.trolley_position_m[k], series.cable_length_m[k],
                           series.sway_angle_rad[k]]),
        velocity=np.array([series.trolley_velocity_mps[k], series.cable_rate_mps[k],
                           series.sway_rate_radps[k]]),
        effort=np.array([], dtype=float))


def state_vector(values):
    return Float64MultiArray(
        layout=MultiArrayLayout(dim=[MultiArrayDimension(label=','.join(RECORD_FIELDS),
                                                         size=len(values),
                                                         stride=len(values))],
                                data_offset=0),
        data=np.array(values, dtype=float))


def controller_state(series, k, sample_stamp_ns):
    """
    Return the decision record of step k, made on the sample stamped ``sample_stamp_ns``.

    The velocity level is not in a RunSeries: NaN.
    """
    sec, nanosec = divmod(int(sample_stamp_ns), 1_000_000_000)
    values = {'mode_code': MODE_CODES.index(series.mode[k]), 'psi': series.psi[k],
              'phi': series.phi[k], 'switch_line_phi': series.switch_line_phi[k],
              'braking_point_m': series.braking_point_m[k],
              'target_position_m': series.target_position_m[k],
              'velocity_level_mps': math.nan, 'velocity_command_mps': series.command_mps[k],
              'sample_stamp_sec': sec, 'sample_stamp_nanosec': nanosec, 'step_delay_s': 0.0}
    return state_vector([values[name] for name in RECORD_FIELDS])


def tape(series, *, step_lag=None, state_lag=None, latency_ns=0, arrival_ns=0,
         drop_steps=()):
    """
    Return the (log time ns, topic spec, message) a recorder gets during a run.

    ``step_lag[k]`` / ``state_lag[k]``: samples by which the recorder's clock is ahead
    when it receives the answer to sample k / the true state k; ``latency_ns`` is added
    to every controller message; ``arrival_ns`` is how much later than the true state's
    stamp the controller stamps the sample (its readings' arrival); the steps in
    ``drop_steps`` were never made.
    """
    stamps = sample_stamps_ns(series)
    n = len(stamps)
    period_ns = int(stamps[1] - stamps[0])
    step_lag = np.zeros(n, dtype=int) if step_lag is None else step_lag
    state_lag = np.zeros(n, dtype=int) if state_lag is None else state_lag
    messages = []
    target, mode = math.nan, None
    for k in range(n):
        if not math.isnan(series.target_position_m[k]) and series.target_position_m[k] != target:
            target = series.target_position_m[k]
            messages.append((stamps[k], interfaces.TARGET_POSITION, Float64(data=target)))
        messages.append((stamps[k] + state_lag[k] * period_ns, interfaces.TRUE_STATE,
                         true_state(series, k, stamps[k])))
        if k in drop_steps:
            continue
        log_ns = stamps[k] + step_lag[k] * period_ns + latency_ns
        messages.append((log_ns, interfaces.VELOCITY_COMMAND,
                         Float64(data=float(series.command_mps[k]))))
        messages.append((log_ns, interfaces.CONTROLLER_STATE,
                         controller_state(series, k, stamps[k] + arrival_ns)))
        if series.mode[k] != mode:
            mode = series.mode[k]
            messages.append((log_ns, interfaces.CONTROLLER_MODE, String(data=str(mode))))
    # A recorder writes in receive order; the sort is stable, so ties keep publish order.
    return sorted(messages, key=lambda m: m[0])


def write_bag(path, messages, types=None):
    """Write taped messages; ``types`` overrides a topic's registered type (or drops it)."""
    types = {} if types is None else types
    with BagWriter(path) as bag:
        topics = {}
        for spec in interfaces.RECORDED_TOPICS:
            msgtype = types.get(spec.name, spec.type)
            if msgtype is not None:
                topics[spec.name] = (bag.add_topic('/' + spec.name.lstrip('/'), msgtype,
                                                   spec.qos), msgtype)
        for log_ns, spec, msg in messages:
            if spec.name in topics:
                topic, msgtype = topics[spec.name]
                bag.write(topic, TYPESTORE.serialize_cdr(msg, msgtype), int(log_ns))
    return path


def monotone_lag(n, largest, seed):
    """Return the lag of a recorder falling behind by up to ``largest`` samples, in order."""
    lag = np.random.default_rng(seed).integers(0, largest + 1, n)
    return np.maximum.accumulate(np.arange(n) + lag) - np.arange(n)


def assert_same_metrics(got, expected):
    for name, value in expected.items():
        if name in TIME_METRICS:
            np.testing.assert_allclose(got[name], value, rtol=0, atol=TIME_ATOL, err_msg=name)
        elif isinstance(value, float) and math.isnan(value):
            assert math.isnan(got[name]), name
        else:
            assert got[name] == value, name


def assert_same_series(got, expected, *, ignore_law_at=()):
    np.testing.assert_allclose(got.t, expected.t, rtol=0, atol=TIME_ATOL)
    for name in PLANT_ARRAYS:
        np.testing.assert_array_equal(getattr(got, name), getattr(expected, name), name)
    keep = np.ones(len(expected.t), dtype=bool)
    keep[list(ignore_law_at)] = False
    for name in LAW_ARRAYS:
        np.testing.assert_array_equal(getattr(got, name)[keep], getattr(expected, name)[keep],
                                      name)
    assert list(got.mode) == list(expected.mode)


@pytest.fixture(scope='module')
def nominal():
    scenario = Scenario.load(str(NOMINAL))
    return scenario, run_scenario(scenario)


@pytest.fixture(scope='module')
def short_run():
    """Run a short move, for small bags: 2 m, 8 s."""
    data = yaml.safe_load(NOMINAL.read_text())
    data.update(duration_s=8.0, targets=[{'time_s': 0.3, 'position_m': 2.0}])
    return run_scenario(Scenario.from_dict(data))


@pytest.fixture(scope='module')
def nominal_bag(nominal, tmp_path_factory):
    _, record = nominal
    return write_bag(tmp_path_factory.mktemp('bags') / 'nominal_20m', tape(record.series))


@pytest.fixture(scope='module')
def short_bag(short_run, tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp('bags') / 'short_2m', tape(short_run.series))


@pytest.mark.parametrize('variant', ['same_sample', 'one_sample_late', 'recorder_behind',
                                     'recorder_behind_stopped_early', 'stamped_by_arrival'])
def test_bag_of_a_run_gives_the_runs_metrics(nominal, tmp_path, variant):
    """The records' sample stamps pair them, whenever the recorder received them."""
    scenario, record = nominal
    n = len(record.series.t)
    # As in a recording by a recorder in its own process: up to 35 samples late.
    behind = {'step_lag': monotone_lag(n, 35, seed=1), 'state_lag': monotone_lag(n, 35, seed=2)}
    lags = {'same_sample': {},
            'one_sample_late': {'step_lag': np.ones(n, dtype=int)},
            'recorder_behind': behind,
            # Stopped after the last true state, before its answer.
            'recorder_behind_stopped_early': dict(behind, drop_steps={n - 1}),
            # Readings stamped on arrival, 0.7 of a period after they were taken.
            'stamped_by_arrival': dict(behind, arrival_ns=7_000_000)}[variant]
    bag = write_bag(tmp_path / variant, tape(record.series, **lags))
    analysis = analyze.analyze_bag(bag, v_max_mps=scenario.controller.v_max_mps,
                                   g_mps2=scenario.plant.g_mps2)
    unanswered = lags.get('drop_steps', ())
    assert_same_series(analysis.series, record.series, ignore_law_at=unanswered)
    assert_same_metrics(analysis.metrics.as_dict(), record.metrics.as_dict())


def test_a_sample_without_a_decision_holds_the_one_before(nominal, tmp_path):
    _, record = nominal
    series = record.series
    lost = int(np.searchsorted(series.t, 10.0))  # mid-cruise
    assert series.mode[lost] == 'cruise'
    bag = write_bag(tmp_path / 'lost', tape(series, latency_ns=700_000, drop_steps={lost},
                                            step_lag=monotone_lag(len(series.t), 5, seed=3)))
    analysis = analyze.analyze_bag(bag)
    # The drive and the law hold the previous command, mode and target over the lost
    # step (the same values in cruise); the phase point was not computed.
    assert_same_series(analysis.series, series, ignore_law_at=[lost])
    assert analysis.series.command_mps[lost] == series.command_mps[lost - 1]
    assert math.isnan(analysis.series.psi[lost]) and math.isnan(analysis.series.phi[lost])
    assert_same_metrics(analysis.metrics.as_dict(), record.metrics.as_dict())


def test_json_output_holds_the_runs_metrics(nominal, nominal_bag, capsys):
    _, record = nominal
    assert analyze.main([str(nominal_bag), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['errors'] == [] and report['plots'] == []
    (bag,) = report['bags']
    assert bag['bag'] == str(nominal_bag) and bag['name'] == 'nominal_20m'
    assert bag['samples'] == len(record.series.t)
    expected = json_ready(record.metrics.as_dict())
    assert set(bag['metrics']) == set(expected)
    assert_same_metrics(bag['metrics'], expected)


def test_several_bags_give_one_column_each(nominal, nominal_bag, short_run, short_bag, capsys):
    _, record = nominal
    assert analyze.main([str(nominal_bag), str(short_bag)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ['nominal_20m', 'short_2m']
    rows = {line[:line.index('  ', 2)].strip(): line.split()[-2:] for line in lines[1:]
            if line.strip()}
    assert rows['transfer time, s'] == [f'{record.metrics.transfer_time_s:.2f}',
                                        f'{short_run.metrics.transfer_time_s:.2f}']
    assert rows['distance, m'] == ['20.000', '2.000']
    assert rows['relay switchings'] == [str(record.metrics.switch_count),
                                        str(short_run.metrics.switch_count)]


def test_options_and_scenario_set_vmax_and_gravity(short_bag, tmp_path, capsys):
    data = yaml.safe_load(NOMINAL.read_text())
    data['controller'] = {'v_max_mps': 2.0}
    data['plant']['g_mps2'] = 9.81
    scenario_file = tmp_path / 'fast.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    # THEORY.md: the 3-phase move takes D/Vmax + 2 (1.8235 - 0.8128) tau0.
    extra = 2.0 * ((math.acos(0.25) + math.acos(7 / 8)) - (math.acos(0.25) - math.acos(7 / 8)))
    for options, v_max, g in (([], 1.0, 9.80665),
                              (['--scenario', str(scenario_file)], 2.0, 9.81),
                              (['--scenario', str(scenario_file), '--v-max', '4.0'], 4.0, 9.81),
                              (['--v-max', '0.5', '--gravity', '9.7'], 0.5, 9.7)):
        assert analyze.main([str(short_bag), '--json', *options]) == 0
        (bag,) = json.loads(capsys.readouterr().out)['bags']
        assert (bag['v_max_mps'], bag['g_mps2']) == (v_max, g)
        assert bag['metrics']['three_phase_time_s'] == pytest.approx(
            2.0 / v_max + extra * math.sqrt(10.0 / g))


@pytest.mark.parametrize('options, problem', [
    (['--v-max', '-1'], 'v_max_mps'),
    (['--position-tolerance', '0'], 'position_tolerance_m'),
    (['--scenario', '/nonexistent/scenario.yaml'], 'cannot read scenario file'),
])
def test_bad_options_are_one_line_errors(short_bag, options, problem, capsys):
    assert analyze.main([str(short_bag), *options]) == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    (line,) = captured.err.splitlines()
    assert problem in line


def png_pixels(path):
    data = Path(path).read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert 20_000 < len(data) < 300_000
    return matplotlib.image.imread(str(path))[:, :, :3]


def has_color(pixels, hex_color, at_least=200):
    rgb = np.array([int(hex_color[i:i + 2], 16) for i in (1, 3, 5)]) / 255.0
    return np.count_nonzero(np.all(np.abs(pixels - rgb) < 0.02, axis=2)) >= at_least


def test_plots_are_pngs_of_the_runs(nominal_bag, short_bag, tmp_path, capsys):
    one, two = tmp_path / 'one', tmp_path / 'two'
    assert analyze.main([str(nominal_bag), '--plot', str(one)]) == 0
    assert f'wrote {one / "phase_plane.png"}' in capsys.readouterr().out
    phase_plane = png_pixels(one / 'phase_plane.png')
    time_series = png_pixels(one / 'time_series.png')
    assert phase_plane.shape[0] >= 400 and phase_plane.shape[1] >= 600
    assert time_series.shape[0] >= 700 and time_series.shape[1] >= 600
    # One run: its trajectory is drawn in the colours of its start and braking modes.
    assert has_color(phase_plane, MODE_COLORS['start'])
    assert has_color(phase_plane, MODE_COLORS['braking'])
    assert analyze.main([str(nominal_bag), str(short_bag), '--plot', str(two)]) == 0
    # Two runs: one colour per run, on both plots.
    for name in ('phase_plane.png', 'time_series.png'):
        pixels = png_pixels(two / name)
        assert has_color(pixels, RUN_COLORS[0]) and has_color(pixels, RUN_COLORS[1])


def test_every_mode_of_the_law_has_a_colour_of_its_own():
    # A minimum_time move (mode planned) and the terminal regulator crashed --plot.
    colours = [MODE_COLORS[mode.value] for mode in Mode]
    assert len(set(colours)) == len(colours)


def test_the_minimum_time_sample_bag_plots(tmp_path):
    bag = REPO_ROOT / 'bags' / 'samples' / 'minimum_time_8m'
    assert analyze.main([str(bag), '--plot', str(tmp_path)]) == 0
    # The trajectory is drawn in the colour of its mode: the planned motion's.
    assert has_color(png_pixels(tmp_path / 'phase_plane.png'), MODE_COLORS['planned'])


def bad_bag(case, tmp_path, good_bag, short_run):
    """Make the bad bag of ``case``; return (its path, a word of the expected message)."""
    path = tmp_path / case
    if case == 'missing':
        return path, 'no such bag'
    if case in ('truncated', 'corrupt', 'no_metadata'):
        shutil.copytree(good_bag, path)
        mcap = next(path.glob('*.mcap'))
        data = mcap.read_bytes()
        if case == 'truncated':
            mcap.write_bytes(data[:len(data) // 2])
        elif case == 'corrupt':
            middle = len(data) // 2
            mcap.write_bytes(data[:middle] + bytes(4096) + data[middle + 4096:])
        else:
            (path / 'metadata.yaml').unlink()
            return path, 'no metadata.yaml'
        return path, 'truncated or corrupt'
    messages = tape(short_run.series)
    if case == 'missing_topic':
        return write_bag(path, messages, {interfaces.CONTROLLER_STATE.name: None}), \
            'topic(s) missing: /antisway/state'
    if case == 'wrong_type':
        messages = [(t, spec, String(data=str(msg.data)) if spec == interfaces.CONTROLLER_STATE
                     else msg) for t, spec, msg in messages]
        return write_bag(path, messages, {interfaces.CONTROLLER_STATE.name:
                                          'std_msgs/msg/String'}), \
            'has type std_msgs/msg/String, expected std_msgs/msg/Float64MultiArray'
    if case == 'short_state_vector':
        messages = [(t, spec, state_vector(msg.data[:3])
                     if spec == interfaces.CONTROLLER_STATE else msg)
                    for t, spec, msg in messages]
        return write_bag(path, messages), 'has 3 values, expected 11'
    if case == 'short_joint_state':
        def shortened(msg):
            return JointState(header=msg.header, name=msg.name, position=msg.position[:2],
                              velocity=msg.velocity, effort=msg.effort)
        messages = [(t, spec, shortened(msg) if spec == interfaces.TRUE_STATE else msg)
                    for t, spec, msg in messages]
        return write_bag(path, messages), '3 joint names but 2 positions'
    if case == 'bad_mode_code':
        def recoded(msg):
            return state_vector([17.0] + list(msg.data[1:]))
        messages = [(t, spec, recoded(msg) if spec == interfaces.CONTROLLER_STATE else msg)
                    for t, spec, msg in messages]
        return write_bag(path, messages), 'mode_code 17.0'
    if case == 'no_target':
        def untargeted(msg):
            data = list(msg.data)
            data[STATE_FIELDS.index('target_position_m')] = math.nan
            return state_vector(data)
        messages = [(t, spec, untargeted(msg) if spec == interfaces.CONTROLLER_STATE else msg)
                    for t, spec, msg in messages if spec != interfaces.TARGET_POSITION]
        return write_bag(path, messages), 'no target'
    if case == 'no_controller':
        messages = [m for m in messages if m[1] not in (interfaces.CONTROLLER_STATE,
                                                        interfaces.VELOCITY_COMMAND,
                                                        interfaces.CONTROLLER_MODE)]
        return write_bag(path, messages), 'no antisway/state messages'
    if case == 'two_runs':
        last = max(t for t, _, _ in messages)
        again = [(last + t + 1, spec, msg) for t, spec, msg in messages]
        return write_bag(path, messages + again), 'two runs in one recording'
    raise AssertionError(case)


BAD_CASES = ['missing', 'truncated', 'corrupt', 'no_metadata', 'missing_topic', 'wrong_type',
             'short_state_vector', 'short_joint_state', 'bad_mode_code', 'no_target',
             'no_controller', 'two_runs']


@pytest.mark.parametrize('case', BAD_CASES)
def test_a_bad_bag_is_one_line_and_the_others_are_still_analysed(
        case, short_bag, short_run, tmp_path, capsys):
    path, problem = bad_bag(case, tmp_path, short_bag, short_run)
    assert analyze.main([str(path), str(short_bag)]) == 2
    captured = capsys.readouterr()
    (line,) = captured.err.splitlines()
    assert line.startswith(f'analyze: {path}') and problem in line
    assert 'Traceback' not in captured.err
    assert captured.out.startswith('short_2m: settled')


def test_the_installed_entry_point_reports_and_exits_non_zero(short_bag, tmp_path):
    missing = tmp_path / 'missing'
    result = subprocess.run([sys.executable, '-m', 'antisway_ros', 'analyze', str(missing),
                             str(short_bag), '--json'], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f'analyze: {missing}: no such bag']
    report = json.loads(result.stdout)
    assert [b['name'] for b in report['bags']] == ['short_2m']
    assert report['errors'] == [{'bag': str(missing), 'error': f'{missing}: no such bag'}]


def spin_until(executor, condition, what):
    deadline = time.monotonic() + GIVE_UP_S
    while not condition():
        assert time.monotonic() < deadline, f'gave up waiting for {what}'
        executor.spin_once(timeout_sec=0.05)


def test_a_live_sim_time_run_recorded_analyses_to_the_core_runs_metrics(tmp_path):
    data = yaml.safe_load(NOMINAL.read_text())
    # The target is there from t = 0: latched before the simulated gantry starts.
    data.update(duration_s=6.0, targets=[{'time_s': 0.0, 'position_m': 2.0}])
    scenario_file = tmp_path / 'short.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    scenario = Scenario.load(str(scenario_file))
    live = run_scenario(scenario)
    n = len(live.series.t)

    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def remove(node):
        nodes.remove(node)
        executor.remove_node(node)
        node.destroy_node()

    try:
        # Counts every message the recorder is offered, with the recorder's QoS.
        probe = add(rclpy.create_node('probe', context=context))
        received = {spec.name: 0 for spec in interfaces.RECORDED_TOPICS}

        def count(name):
            def on_message(_):
                received[name] += 1
            return on_message
        for spec in interfaces.RECORDED_TOPICS:
            probe.create_subscription(message_class(spec), spec.name, count(spec.name),
                                      qos_profile(replace(spec.qos, depth=RECORD_QUEUE_DEPTH)),
                                      raw=True)
        target = probe.create_publisher(std_msgs.msg.Float64, interfaces.TARGET_POSITION.name,
                                        qos_profile(interfaces.TARGET_POSITION.qos))
        recorder = add(RecorderNode(context=context, parameter_overrides=[
            Parameter('output_dir', value=str(tmp_path)), Parameter('bag_name', value='live'),
            Parameter('use_sim_time', value=True)]))
        controller = add(ControllerNode(context=context, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('autostart', value=True)] + [
            Parameter(name, value=value)
            for name, value in scenario.controller.as_dict().items()]))
        # The target topic is volatile: sent once the controller listens.
        publish_when_matched(probe, target, std_msgs.msg.Float64(data=2.0))
        spin_until(executor, lambda: controller.target_position_m == 2.0, 'the target')
        sim = add(SimGantryNode(context=context, parameter_overrides=[
            Parameter('scenario', value=str(scenario_file)),
            Parameter('use_sim_clock', value=True), Parameter('lockstep_timeout_s', value=30.0)]))
        # One callback publishes at most one sample: stop the gantry after sample n - 1.
        spin_until(executor, lambda: sim.samples_published == n, 'the run')
        remove(sim)
        spin_until(executor, lambda: received[interfaces.CONTROLLER_STATE.name] == n,
                   'the answer to the last sample')
        remove(controller)
        spin_until(executor, lambda: recorder.message_count == sum(received.values()),
                   'the recorder')
        remove(recorder)
    finally:
        for node in list(nodes):
            remove(node)
        executor.shutdown()
        context.try_shutdown()

    analysis = analyze.analyze_bag(tmp_path / 'live', v_max_mps=scenario.controller.v_max_mps,
                                   g_mps2=scenario.plant.g_mps2)
    assert len(analysis.series.t) == n
    assert list(analysis.series.mode) == list(live.series.mode)
    got, expected = analysis.metrics.as_dict(), live.metrics.as_dict()
    assert (got['switch_count'], got['settled']) == (expected['switch_count'], True)
    for name, value in expected.items():
        np.testing.assert_allclose(got[name], value, rtol=0, atol=LIVE_ATOL, err_msg=name)
