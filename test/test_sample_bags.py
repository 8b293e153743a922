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
The sample bags in bags/samples/, real node runs, against what their live runs saw.

Each bag was recorded by tools/record_samples: controller, simulated gantry and
recorder nodes in one process on sim time (the demo).  Beside it, <name>.metrics.json
is the demo's report of the live run: metrics computed from what the demo's observer
node received, and the controller parameters of the run.  The expectations are those
reports and the commands recorded from the controller node.

These bags are regression data: a change of the law that changes its commands makes
the offline replay differ, and a change of a metric's definition makes the stored live
metrics differ from the analysis.  If the change is intended, regenerate them with
tools/record_samples (and look at what changed).
"""

import contextlib
import io
import json
import math
from pathlib import Path
import time

from antisway_ros import interfaces
from antisway_ros.bag import BagWriter, read_bag, run_series
from antisway_ros.bag.replay_offline import compare_commands, replay_offline
from antisway_ros.cli import analyze
from antisway_ros.core.config import ControllerConfig
from antisway_ros.core.errors import BagError
from antisway_ros.core.metrics import compute_metrics
from antisway_ros.core.scenario import Scenario
from antisway_ros.decisions import Decisions
from antisway_ros.nodes.controller import ControllerNode
from antisway_ros.nodes.replay import main as replay_main
from antisway_ros.nodes.replay import ReplayNode
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
import yaml

REPO_ROOT = Path(__file__).resolve().parent.parent
SAMPLES = REPO_ROOT / 'bags' / 'samples'
NORMAL = ('nominal_20m', 'hoisting_10_to_4m', 'minimum_time_8m')
DROPOUT = 'dropout_during_cruise'
NAMES = NORMAL + (DROPOUT,)
TOTAL_SIZE_LIMIT_B = 5_000_000
# Metrics that time the modes; a dropout's stop falls on its sample by message timing.
PHASE_METRICS = ('start_phase_s', 'cruise_phase_s', 'braking_phase_s')
SAFETY_NET_S = 120.0   # wall time against a hung replay, not a timing check


def live_report(name):
    return json.loads((SAMPLES / f'{name}.metrics.json').read_text())


@pytest.fixture(scope='module')
def bags():
    return {name: read_bag(SAMPLES / name) for name in NAMES}


def config_of(report):
    return ControllerConfig.from_mapping(report['controller'])


def dropout_of(name):
    (dropout,) = Scenario.load(str(REPO_ROOT / live_report(name)['scenario_file'])).plant.dropouts
    return dropout


def assert_same_metrics(got, expected, names):
    for key in names:
        want, value = expected[key], got[key]
        if want is None:   # NaN in the JSON
            assert value is None or math.isnan(value), key
        else:
            assert value == want, (key, value, want)


def test_the_samples_are_small_complete_bags_of_their_scenarios(bags):
    total = sum(f.stat().st_size for f in SAMPLES.rglob('*') if f.is_file())
    assert total < TOTAL_SIZE_LIMIT_B
    for name, bag in bags.items():
        report = live_report(name)
        assert (SAMPLES / name / 'metadata.yaml').is_file()
        assert (SAMPLES / name / f'{name}.mcap').is_file()
        assert bag.custom_data['antisway_ros.scenario'] == report['scenario'] == name
        assert report['bag'] == f'bags/samples/{name}'
        # One true state per sample of the live run: the bag holds the run it reports.
        assert len(bag[interfaces.TRUE_STATE]) == report['samples']
        assert report['settled'] and report['position_error_m'] < 0.01


@pytest.mark.parametrize('name', NORMAL)
def test_offline_replay_reproduces_every_recorded_command(bags, name):
    report = replay_offline(bags[name], config_of(live_report(name)), tolerance_mps=0.0)
    print(f'{name}: {report.summary()}, max |delta| {report.max_abs_difference_mps:g} m/s')
    assert report.identical, report.summary()
    assert report.max_abs_difference_mps == 0.0
    assert report.steps == live_report(name)['samples']


def undecided_samples(bag):
    """Return the times (s) of the run's samples no decision record names."""
    decisions = Decisions.from_messages([m for _, m in bag[interfaces.CONTROLLER_STATE]])
    true_stamps = np.array([stamp_ns(m) for _, m in bag[interfaces.TRUE_STATE]])
    return true_stamps[~np.isin(true_stamps, decisions.stamp_ns)] * 1e-9


def first_after_dropout_undecided(bag) -> int:
    """
    Return 1 if the first sample after the dropout went undecided in this run, else 0.

    The angle's first reading after the silence may reach the controller (and the
    recorder) only after the next /clock: message order across topics is not fixed,
    and the run took the sample without it.  Either order is a correct run.
    """
    dropout = dropout_of(DROPOUT)
    return int(any(not dropout.covers(t) for t in undecided_samples(bag)))


def dropout_replay(bags):
    report = replay_offline(bags[DROPOUT], config_of(live_report(DROPOUT)), tolerance_mps=0.0)
    print(f'{DROPOUT}: {report.summary()}')
    return report, report.time_s < dropout_of(DROPOUT).start_s - 1e-9


def test_offline_replay_of_the_dropout_is_identical_up_to_the_dropout(bags):
    report, before = dropout_replay(bags)
    dropout = dropout_of(DROPOUT)
    silent = int(round(dropout.duration_s / 0.01)) - 1   # samples without the angle
    # The samples without the angle are not stepped, offline as on the node; the
    # node's stop after its measurement timeout is one record more.
    assert report.steps == (live_report(DROPOUT)['samples'] - silent + 1
                            - first_after_dropout_undecided(bags[DROPOUT]))
    assert report.missing_recorded == 0
    assert np.count_nonzero(before) > 600
    np.testing.assert_array_equal(report.replayed_mps[before], report.recorded_mps[before])


@pytest.mark.xfail(strict=True, reason="offline replay does not mirror the controller node's "
                   'restart after its measurement timeout (law.reset() and the target set '
                   'again at the first complete sample): a few switching commands after the '
                   'dropout differ, by about 2e-4 m/s')
def test_offline_replay_of_the_dropout_is_identical_after_it_too(bags):
    report, _ = dropout_replay(bags)
    assert report.identical, report.summary()


@pytest.mark.parametrize('name', NAMES)
def test_run_series_of_the_bag_gives_the_live_runs_metrics(bags, name):
    report = live_report(name)
    series = run_series(bags[name], v_max_mps=report['v_max_mps'], g_mps2=report['g_mps2'])
    assert len(series.t) == report['samples']
    metrics = compute_metrics(series, report['position_tolerance_m'],
                              report['sway_tolerance_m']).as_dict()
    if name == DROPOUT:
        # The stop after the node's measurement timeout is held from the sample at which
        # each observer received it; those may be one sample apart.
        assert_same_metrics(metrics, report, set(metrics) - set(PHASE_METRICS))
        for key in PHASE_METRICS:
            assert metrics[key] == pytest.approx(report[key], abs=0.01 + 1e-9), key
    else:
        assert_same_metrics(metrics, report, metrics)


def analyze_json(name):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = analyze.main([str(SAMPLES / name), '--json', '--scenario',
                               str(REPO_ROOT / live_report(name)['scenario_file'])])
    assert status == 0
    (result,) = json.loads(out.getvalue())['bags']
    return result


@pytest.mark.parametrize('name', NAMES)
def test_the_analyze_command_gives_the_live_runs_metrics(name):
    report, result = live_report(name), analyze_json(name)
    assert result['samples'] == report['samples']
    names = set(result['metrics'])
    if name == DROPOUT:
        names -= set(PHASE_METRICS)   # see the next test
    assert_same_metrics(result['metrics'], report, names)


def test_the_analyze_command_times_the_stop_of_a_dropout_as_fault():
    """The stop after the measurement timeout is a decision record like any step."""
    report, result = live_report(DROPOUT), analyze_json(DROPOUT)
    for key in PHASE_METRICS:
        assert result['metrics'][key] == pytest.approx(report[key], abs=0.01 + 1e-9), key


def replay_command(*args):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = replay_main(['replay', *map(str, args)])
    return status, out.getvalue()


def test_replay_offline_on_the_command_line(tmp_path, capsys):
    nominal = SAMPLES / 'nominal_20m'
    scenario = REPO_ROOT / live_report('nominal_20m')['scenario_file']
    status, out = replay_command(nominal, '--offline', '--scenario', scenario)
    assert status == 0 and 'commands identical' in out
    # A params file of the node, with a slower Vmax: the new law differs, exit 1.
    params = tmp_path / 'slower.yaml'
    params.write_text(yaml.safe_dump({'antisway_controller': {'ros__parameters': {
        **live_report('nominal_20m')['controller'], 'v_max_mps': 0.8,
        'measurement_timeout_s': 0.2}}}))
    status, out = replay_command(nominal, '--offline', '--params-file', params)
    assert status == 1 and 'commands differ, first at t = 0.500 s' in out
    # Bad input: one line on stderr naming the problem, exit 2.
    for args, problem in (((tmp_path / 'nope', '--offline'), 'no such bag'),
                          ((nominal, '--offline', '--params-file', tmp_path / 'none.yaml'),
                           'cannot read parameter file')):
        capsys.readouterr()
        status, _ = replay_command(*args)
        err = capsys.readouterr().err
        assert status == 2 and problem in err and err.count('\n') == 1
    params.write_text(yaml.safe_dump({'antisway_controller': {'ros__parameters': {
        'v_max_mps': 20.0}}}))
    status, _ = replay_command(nominal, '--offline', '--params-file', params)
    assert status == 2 and 'v_max_mps' in capsys.readouterr().err


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.mark.parametrize('name', NAMES)
def test_every_decision_names_a_sample_of_the_run_and_its_readings(bags, name):
    """
    The records' sample stamps against the simulator's own stamps and the recording.

    The lockstep gantry stamps its true state of sample k with k / rate (its own clock,
    not the controller's), and the recorder logs the four readings of a sample at the
    sample's /clock: each decision is on exactly one true state and one reading per
    topic, in order, and the samples without one are the dropout's.
    """
    bag = bags[name]
    decisions = Decisions.from_messages([m for _, m in bag[interfaces.CONTROLLER_STATE]])
    true_stamps = np.array([stamp_ns(m) for _, m in bag[interfaces.TRUE_STATE]])
    np.testing.assert_array_equal(true_stamps, np.round(
        np.arange(len(true_stamps)) * 1e9 / 100.0).astype(np.int64))
    on_a_sample = np.isin(decisions.stamp_ns, true_stamps)
    assert on_a_sample.all()
    for spec in interfaces.MEASUREMENT_TOPICS:
        logged = np.array([t for t, _ in bag[spec]])
        steps = decisions.stamp_ns[decisions.modes != 'fault']
        assert np.isin(steps, logged).all(), spec.name
    undecided = undecided_samples(bag)
    if name == DROPOUT:
        dropout = dropout_of(name)
        late = first_after_dropout_undecided(bag)
        assert len(undecided) == round(dropout.duration_s * 100) - 1 + late
        # Every undecided sample is the dropout's, or (late) the one right after it.
        after = [t for t in undecided if not dropout.covers(t)]
        assert len(after) == late
        assert all(abs(t - (dropout.start_s + dropout.duration_s)) < 0.015 for t in after)
        (stop,) = np.nonzero(decisions.modes == 'fault')[0]
        assert decisions.field('velocity_command_mps')[stop] == 0.0
        # The stop is one more record on a sample the dropout left without the angle.
        assert dropout.covers(decisions.stamp_ns[stop] * 1e-9)
    else:
        assert len(undecided) == 0 and len(decisions) == len(true_stamps)
    # The command each record carries is the one the controller sent, one for one.
    commands = [m.data for _, m in bag[interfaces.VELOCITY_COMMAND]]
    assert commands == list(decisions.field('velocity_command_mps'))


def test_a_recording_without_decision_records_is_refused_by_name(bags, tmp_path):
    name = 'nominal_20m'
    kept = [spec for spec in interfaces.RECORDED_TOPICS
            if spec is not interfaces.CONTROLLER_STATE]
    raw = read_bag(SAMPLES / name, kept, raw=True)
    with BagWriter(tmp_path / 'stateless') as bag:
        topics = {spec.name: bag.add_topic('/' + spec.name.lstrip('/'), spec.type, spec.qos)
                  for spec in kept}
        for spec in kept:
            for log_time, data in raw[spec]:
                bag.write(topics[spec.name], data, log_time)
    with pytest.raises(BagError, match='topic.s. missing: /antisway/state'):
        replay_offline(tmp_path / 'stateless', config_of(live_report(name)))


@pytest.mark.parametrize('name', ('nominal_20m', DROPOUT))
def test_the_replay_node_on_sim_time_gets_the_recorded_commands_back(tmp_path, name):
    """
    Replayed to a fresh controller node, the commands come back as recorded.

    With the dropout: up to it.  After it the first angle reading may come before or
    after the next /clock, in the run and again in the replay (message order across
    topics is not fixed), so the samples after it may be assembled differently.
    """
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []
    try:
        nodes.append(ControllerNode(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('autostart', value=True)] + [
            Parameter(k, value=v) for k, v in config_of(live_report(name)).as_dict().items()]))
        nodes.append(ReplayNode(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(SAMPLES / name)),
            Parameter('publish_clock', value=True),
            Parameter('record_commands', value=str(tmp_path / 'commands'))]))
        for node in nodes:
            executor.add_node(node)
        replay = nodes[-1]
        deadline = time.monotonic() + SAFETY_NET_S
        while not replay.finished.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert replay.finished.done()
        replay.close()
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        ctx.try_shutdown()
    report = compare_commands(SAMPLES / name, tmp_path / 'commands', tolerance_mps=0.0)
    print(f'{name} replayed to a controller node: {report.summary()}')
    assert replay.lockstep_timeouts == 0
    recorded = len(read_bag(SAMPLES / name)[interfaces.CONTROLLER_STATE])
    if name == DROPOUT:
        before = report.time_s < dropout_of(DROPOUT).start_s - 1e-9
        assert np.count_nonzero(before) > 600
        np.testing.assert_array_equal(report.replayed_mps[before], report.recorded_mps[before])
        assert report.steps == recorded
        return
    assert report.identical, report.summary()
    assert report.steps == recorded


def test_the_minimum_time_sample_is_a_planned_move_faster_than_the_three_phases(bags):
    report = live_report('minimum_time_8m')
    assert report['controller']['strategy'] == 'minimum_time'
    bag = bags['minimum_time_8m']
    modes = set(Decisions.from_messages([m for _, m in bag[interfaces.CONTROLLER_STATE]]).modes)
    assert 'planned' in modes and 'cruise' not in modes
    # THEORY's three-phase time D/Vmax + 2.0215 tau0, in closed form: the plan beats it.
    three_phase_s = 8.0 / 1.0 + 2.0215 * math.sqrt(5.0 / 9.80665)
    assert report['transfer_time_s'] < three_phase_s - 0.3
