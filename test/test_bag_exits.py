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
Bags are closed on every exit path, and ``bag_name`` stays inside ``output_dir``.

The exit paths: SIGTERM or Ctrl-C of the demo, a burst of Ctrl-C at the recorder, a
full disk.

The signal and file-size cases run in processes of their own.  A full disk is a file
size limit (RLIMIT_FSIZE, with SIGXFSZ ignored, so a write fails with EFBIG as on a
full disk).  What a bag holds is read back with the ``mcap`` package, not with the
rosbags code the writer uses.
"""

import dataclasses
import os
from pathlib import Path
import re
import resource
import signal
import subprocess
import sys
import time

from antisway_ros import interfaces
from antisway_ros.bag import read_bag
from antisway_ros.core.errors import BagError
from antisway_ros.nodes.recorder import bag_path_for, RecorderNode
from antisway_ros.nodes.ros_common import message_class, qos_profile
from mcap.reader import make_reader
from processes import LoggedProcess
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray
import yaml

REPO_ROOT = Path(__file__).resolve().parent.parent
#: Safety net against a hung middleware, not a timing requirement.
GIVE_UP_S = 60.0
FILE_LIMIT_B = 60_000


def limit_file_size(limit_b=FILE_LIMIT_B):
    """Run in the child: files cannot grow past ``limit_b``, writes fail with EFBIG."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit_b, limit_b))


def mcap_messages(bag_dir):
    """Return (topic, log time, data) of every message, read by the mcap package."""
    (path,) = Path(bag_dir).glob('*.mcap')
    with open(path, 'rb') as stream:
        return [(channel.topic, message.log_time, message.data) for _, channel, message
                in make_reader(stream).iter_messages(log_time_order=False)]


def metadata_count(bag_dir):
    info = yaml.safe_load((Path(bag_dir) / 'metadata.yaml').read_text())
    return info['rosbag2_bagfile_information']['message_count']


class Process(LoggedProcess):
    """A child process whose combined output is read line by line."""

    def __init__(self, args, preexec_fn=None):
        super().__init__(args, GIVE_UP_S, preexec_fn)


@pytest.fixture
def processes():
    started = []
    yield lambda *args, **kwargs: started.append(Process(*args, **kwargs)) or started[-1]
    for process in started:
        process.stop()


def recorder_args(output_dir, *extra):
    return [sys.executable, '-m', 'antisway_ros.nodes.recorder', '--ros-args',
            '-p', f'output_dir:={output_dir}', '-p', 'bag_name:=run',
            '-p', 'flush_period_s:=0.05', '-p', 'use_sim_time:=true',
            '--log-level', 'antisway_recorder:=debug', *extra]


@pytest.fixture
def ros():
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    node = rclpy.create_node('test_state_source', context=context)
    executor.add_node(node)
    spec = interfaces.CONTROLLER_STATE
    # Reliable with a deep history: a fast burst is not dropped on the way.
    publisher = node.create_publisher(message_class(spec), spec.name, qos_profile(
        dataclasses.replace(spec.qos, depth=1000)))
    yield executor, publisher
    executor.remove_node(node)
    node.destroy_node()
    executor.shutdown()
    context.try_shutdown()


def spin_until(executor, condition, what):
    deadline = time.monotonic() + GIVE_UP_S
    while not condition():
        assert time.monotonic() < deadline, f'gave up waiting for {what}'
        executor.spin_once(timeout_sec=0.05)


def state(k):
    return Float64MultiArray(data=[float(k)] * 8)


def publish_states(ros, count, process=None):
    """Publish ``count`` controller-state messages (the recorder's queue takes 100)."""
    executor, publisher = ros
    spin_until(executor, lambda: publisher.get_subscription_count() > 0, 'the recorder')
    for k in range(count):
        publisher.publish(state(k))
        if k % 20 == 19:
            # Let the recorder keep up: its queue is 100 deep.
            if process is not None:
                process.wait_for(r'(\d+) messages on disk',
                                 lambda match, k=k: int(match.group(1)) > k)
            else:
                executor.spin_once(timeout_sec=0.05)


# -- bag_name ----------------------------------------------------------------------------

@pytest.mark.parametrize('name', ['../x', '../../x', 'a/../../x', '/elsewhere/x', '.', 'a/..'])
def test_a_bag_name_leading_out_of_output_dir_is_refused(tmp_path, name):
    out = tmp_path / 'bags'
    with pytest.raises(BagError, match=r'bag_name .* leads out of output_dir'):
        bag_path_for(str(out), name, '', None)


def test_a_bag_name_inside_output_dir_is_taken(tmp_path):
    out = tmp_path / 'bags'
    assert bag_path_for(str(out), 'run', '', None) == out / 'run'
    assert bag_path_for(str(out), 'day1/run', '', None) == out / 'day1' / 'run'
    assert bag_path_for(str(out), str(out / 'run'), '', None) == out / 'run'


def test_a_symbolic_link_out_of_output_dir_is_refused(tmp_path):
    out = tmp_path / 'bags'
    out.mkdir()
    (out / 'link').symlink_to(tmp_path)
    with pytest.raises(BagError, match='leads out of output_dir'):
        bag_path_for(str(out), 'link/x', '', None)


def test_the_recorder_node_refuses_an_escaping_bag_name_and_writes_nothing(tmp_path):
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(BagError, match="bag_name '../x' leads out of output_dir"):
            RecorderNode(context=context, parameter_overrides=[
                Parameter('output_dir', value=str(tmp_path / 'bags')),
                Parameter('bag_name', value='../x')])
    finally:
        context.try_shutdown()
    assert not (tmp_path / 'x').exists()


def test_record_and_demo_exit_2_naming_the_bag_name(tmp_path):
    for args in ([sys.executable, '-m', 'antisway_ros.nodes.recorder', '--ros-args', '-p',
                  f'output_dir:={tmp_path / "bags"}', '-p', 'bag_name:=../x'],
                 [sys.executable, '-m', 'antisway_ros', 'demo', '--output-dir',
                  str(tmp_path / 'bags'), '--bag-name', '../x']):
        done = subprocess.run(args, cwd=REPO_ROOT, capture_output=True, text=True,
                              timeout=GIVE_UP_S, env=dict(os.environ, PYTHONPATH=str(REPO_ROOT)))
        assert done.returncode == 2, done.stderr
        assert "bag_name '../x' leads out of output_dir" in done.stderr
        assert 'Traceback' not in done.stderr
    assert not (tmp_path / 'x').exists()


# -- full disk ---------------------------------------------------------------------------

WRITER_SCRIPT = r"""
import sys
from antisway_ros.bag.writer import BagWriter
from antisway_ros.core.errors import BagError
from antisway_ros.interfaces import CONTROLLER_STATE
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray

bag = BagWriter(sys.argv[1])
topic = bag.add_topic('/antisway/state', CONTROLLER_STATE.type, CONTROLLER_STATE.qos)
try:
    for k in range(100_000):
        bag.write(topic, serialize_message(Float64MultiArray(data=[float(k)] * 8)), k)
        if k % 100 == 99:
            bag.flush()
except BagError as err:
    print(f'BagError: {err}')
    print(f'failure: {bag.failure}')
    print(f'closed: {bag.closed}')
"""


def test_a_full_disk_closes_the_bag_with_what_was_on_disk(tmp_path):
    done = subprocess.run([sys.executable, '-c', WRITER_SCRIPT, str(tmp_path / 'run')],
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=GIVE_UP_S,
                          preexec_fn=limit_file_size)
    assert done.returncode == 0, done.stderr
    assert 'Traceback' not in done.stderr
    assert 'write failed (File too large): recording stopped' in done.stdout
    assert 'closed: True' in done.stdout
    got = mcap_messages(tmp_path / 'run')
    # A prefix of what was written, whole flushes of it, under the limit.
    assert len(got) >= 100 and len(got) % 100 == 0
    assert [deserialize_message(data, Float64MultiArray).data[0] for _, _, data in got] == \
        [float(k) for k in range(len(got))]
    assert (tmp_path / 'run' / 'run.mcap').stat().st_size <= FILE_LIMIT_B
    assert metadata_count(tmp_path / 'run') == len(got)
    assert f'keeps the {len(got)} messages on disk' in done.stdout
    assert len(read_bag(tmp_path / 'run', (interfaces.CONTROLLER_STATE,))[
        interfaces.CONTROLLER_STATE]) == len(got)


def test_a_recorder_on_a_full_disk_stops_says_so_and_exits_1(tmp_path, ros, processes):
    recorder = processes(recorder_args(tmp_path), preexec_fn=limit_file_size)
    recorder.wait_for(r'recording \d+ topics')
    executor, publisher = ros
    spin_until(executor, lambda: publisher.get_subscription_count() > 0, 'the recorder')
    # Each state is about 130 bytes in the file: 2000 of them do not fit.
    deadline = time.monotonic() + GIVE_UP_S
    k = 0
    while recorder.proc.poll() is None and time.monotonic() < deadline:
        publisher.publish(state(k))
        k += 1
        if k % 20 == 0:
            executor.spin_once(timeout_sec=0.01)
    status, log = recorder.finish()
    assert status == 1, log
    assert 'Traceback' not in log
    assert re.search(r'\[ERROR\].*recording stopped: .*write failed \(File too large\)', log)
    got = mcap_messages(tmp_path / 'run')
    assert got and metadata_count(tmp_path / 'run') == len(got)
    values = [deserialize_message(data, Float64MultiArray).data[0] for _, _, data in got]
    assert values == sorted(values) and len(set(values)) == len(values)


# -- signals -----------------------------------------------------------------------------

def test_a_burst_of_ctrl_c_leaves_the_recorders_bag_closed(tmp_path, ros, processes):
    recorder = processes(recorder_args(tmp_path))
    recorder.wait_for(r'recording \d+ topics')
    publish_states(ros, 300, recorder)   # returns once all 300 are on disk
    # Ctrl-C, then more of them every few milliseconds until the recorder is gone: some
    # land while it closes the bag.
    for _ in range(200):
        if recorder.proc.poll() is not None:
            break
        recorder.proc.send_signal(signal.SIGINT)
        time.sleep(0.003)
    status, log = recorder.finish()
    # One that comes after the bag is closed, as Python tears down, may end the process
    # by the signal (its default action): nothing is left to close by then.
    assert status in (0, -signal.SIGINT), log
    assert 'Traceback' not in log and 'KeyboardInterrupt' not in log
    assert 'closed' in log
    got = mcap_messages(tmp_path / 'run')
    assert [deserialize_message(data, Float64MultiArray).data[0] for _, _, data in got] == \
        [float(k) for k in range(300)]
    assert metadata_count(tmp_path / 'run') == 300


def write_scenario(path):
    path.write_text(yaml.safe_dump({
        'name': 'long', 'duration_s': 60.0, 'seed': 4,
        'targets': [{'time_s': 0.0, 'position_m': 20.0}], 'plant': {'cable_length_m': 10.0},
        'controller': {'v_max_mps': 1.0}}))
    return path


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_demo_closes_its_bag(tmp_path, processes, signum):
    scenario = write_scenario(tmp_path / 'long.yaml')
    demo = processes([sys.executable, '-m', 'antisway_ros', 'demo', '--scenario',
                      str(scenario), '--output-dir', str(tmp_path / 'bags'), '--bag-name',
                      'run', '--full'])
    demo.wait_for(r'target 20 m accepted')
    # Some samples into the run, well before its end (60 s of sim time).
    time.sleep(1.0)
    demo.proc.send_signal(signum)
    time.sleep(0.01)
    demo.proc.send_signal(signum)   # a second one while it winds down changes nothing
    status, log = demo.finish()
    assert status == 128 + signum, log
    assert 'Traceback' not in log
    assert re.search(r'interrupted by SIG(TERM|INT) .*bag .*run closed', log), log
    bag = read_bag(tmp_path / 'bags' / 'run')
    samples = bag[interfaces.TRUE_STATE]
    assert 0 < len(samples) < 6000
    assert metadata_count(tmp_path / 'bags' / 'run') == len(mcap_messages(
        tmp_path / 'bags' / 'run'))


def test_a_demo_on_a_full_disk_says_so_and_exits_2_with_a_readable_bag(tmp_path, processes):
    scenario = write_scenario(tmp_path / 'long.yaml')
    demo = processes([sys.executable, '-m', 'antisway_ros', 'demo', '--scenario',
                      str(scenario), '--output-dir', str(tmp_path / 'bags'), '--bag-name',
                      'run', '--full'],
                     # Room for a few of the recorder's flushes (one per second).
                     preexec_fn=lambda: limit_file_size(400_000))
    status, log = demo.finish()
    assert status == 2, log
    assert 'Traceback' not in log
    assert re.search(r'error: recording failed: .*write failed \(File too large\)', log), log
    bag = read_bag(tmp_path / 'bags' / 'run')
    assert 0 < len(bag[interfaces.TRUE_STATE]) < 6000
    assert metadata_count(tmp_path / 'bags' / 'run') == len(mcap_messages(
        tmp_path / 'bags' / 'run'))
