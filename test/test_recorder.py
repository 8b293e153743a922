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
The recorder node, in process (sim time) and as a process that is killed.

What was published is compared with what the ``mcap`` package reads from the bag,
decoded by rclpy's own deserialiser (not the rosbags code the writer uses).
"""

from datetime import datetime
from pathlib import Path
import signal
import subprocess
import sys
import time

from antisway_ros import interfaces
from antisway_ros.bag import read_bag, repair_bag
from antisway_ros.core.errors import BagError
from antisway_ros.nodes.recorder import bag_path_for, RecorderNode
from antisway_ros.nodes.ros_common import message_class, qos_profile
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.reader import make_reader
from processes import LoggedProcess
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, String
from visualization_msgs.msg import Marker, MarkerArray

REPO_ROOT = Path(__file__).resolve().parent.parent
#: Safety net against a hung middleware, not a timing requirement.
GIVE_UP_S = 20.0


@pytest.fixture
def ros():
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    nodes = []
    yield context, executor, nodes
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    context.try_shutdown()


def spin_until(executor, condition, what):
    deadline = time.monotonic() + GIVE_UP_S
    while not condition():
        assert time.monotonic() < deadline, f'gave up waiting for {what}'
        executor.spin_once(timeout_sec=0.05)


def sample_message(spec, k):
    """Return a recognisable message of the topic's type, different for each k."""
    if spec.type == 'std_msgs/msg/Float64':
        return Float64(data=0.25 + k)
    if spec.type == 'std_msgs/msg/String':
        return String(data=f'mode {k}')
    if spec.type == 'std_msgs/msg/Float64MultiArray':
        return Float64MultiArray(data=[float(k), 1.5, -2.0])
    if spec.type == 'sensor_msgs/msg/JointState':
        msg = JointState(name=['trolley', 'hoist', 'sway'], position=[1.0, 5.0, 0.01 * k],
                         velocity=[0.5, 0.0, 0.0])
        msg.header.stamp = Time(sec=k, nanosec=5)
        return msg
    if spec.type == 'diagnostic_msgs/msg/DiagnosticArray':
        return DiagnosticArray(status=[DiagnosticStatus(name='antisway', message=f'ok {k}')])
    if spec.type == 'visualization_msgs/msg/MarkerArray':
        return MarkerArray(markers=[Marker(ns='load', id=k)])
    raise AssertionError(spec.type)


def test_records_every_topic_with_sim_receive_time_and_the_published_messages(ros, tmp_path):
    context, executor, nodes = ros
    source = rclpy.create_node('test_source', context=context)
    nodes.append(source)
    executor.add_node(source)
    publishers = {spec.name: source.create_publisher(message_class(spec), spec.name,
                                                     qos_profile(spec.qos))
                  for spec in interfaces.RECORDED_TOPICS}
    clock = source.create_publisher(Clock, interfaces.CLOCK.name,
                                    qos_profile(interfaces.CLOCK.qos))
    sent = []  # (topic spec, sim receive time ns, message)
    # Latched before the recorder exists: a transient-local subscription still gets
    # it (the mode; the target is volatile: a latched target must not start a move).
    for spec in (interfaces.CONTROLLER_MODE,):
        publishers[spec.name].publish(sample_message(spec, 0))
        sent.append((spec, 0, sample_message(spec, 0)))

    recorder = RecorderNode(context=context, parameter_overrides=[
        Parameter('output_dir', value=str(tmp_path)), Parameter('bag_name', value='run'),
        Parameter('use_sim_time', value=True)])
    nodes.append(recorder)
    executor.add_node(recorder)
    spin_until(executor, lambda: recorder.message_count == 1, 'the latched message')

    for k, spec in enumerate(interfaces.RECORDED_TOPICS, start=1):
        t_ns = k * 10_000_000
        clock.publish(Clock(clock=Time(sec=0, nanosec=t_ns)))
        spin_until(executor, lambda: recorder.get_clock().now().nanoseconds == t_ns,
                   'the sim clock')
        spin_until(executor, lambda: publishers[spec.name].get_subscription_count() > 0,
                   f'the recorder to match {spec.name}')
        count = recorder.message_count
        publishers[spec.name].publish(sample_message(spec, k))
        sent.append((spec, t_ns, sample_message(spec, k)))
        spin_until(executor, lambda: recorder.message_count == count + 1, spec.name)

    full_names = {spec.name: recorder.resolve_topic_name(spec.name)
                  for spec in interfaces.RECORDED_TOPICS}
    executor.remove_node(recorder)
    nodes.remove(recorder)
    recorder.destroy_node()
    by_topic = {full_names[spec.name]: spec for spec in interfaces.RECORDED_TOPICS}
    with open(tmp_path / 'run' / 'run.mcap', 'rb') as stream:
        got = [(ch.topic, m.log_time,
                deserialize_message(m.data, message_class(by_topic[ch.topic])))
               for _, ch, m in make_reader(stream).iter_messages(log_time_order=False)]
    expected = [(full_names[spec.name], t, msg) for spec, t, msg in sent]

    def by_topic_and_time(entry):
        return entry[:2]
    assert sorted(got, key=by_topic_and_time) == sorted(expected, key=by_topic_and_time)
    bag = read_bag(tmp_path / 'run')
    assert bag.custom_data['antisway_ros.namespace'] == '/'
    k = interfaces.RECORDED_TOPICS.index(interfaces.TARGET_POSITION) + 1
    assert [msg.data for _, msg in bag[interfaces.TARGET_POSITION]] == [0.25 + k]


def test_bag_names_never_reuse_a_folder(tmp_path):
    now = datetime(2026, 3, 4, 5, 6, 7)
    first = bag_path_for(str(tmp_path), '', '', now)
    assert first == tmp_path / '20260304-050607_run'
    first.mkdir()
    assert bag_path_for(str(tmp_path), '', '', now) == tmp_path / '20260304-050607_run_2'
    assert bag_path_for(str(tmp_path), '', 'step_10m', now).name == '20260304-050607_step_10m'
    assert bag_path_for(str(tmp_path), 'mine', 'x', now) == tmp_path / 'mine'


def test_an_existing_bag_name_is_refused(ros, tmp_path):
    context, _, _ = ros
    (tmp_path / 'taken').mkdir()
    with pytest.raises(BagError, match='taken: exists already'):
        RecorderNode(context=context, parameter_overrides=[
            Parameter('output_dir', value=str(tmp_path)), Parameter('bag_name', value='taken')])
    assert list((tmp_path / 'taken').iterdir()) == []


def test_help_prints_usage_and_exits_0():
    done = subprocess.run([sys.executable, '-m', 'antisway_ros.nodes.recorder', '--help'],
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=GIVE_UP_S)
    assert done.returncode == 0
    assert 'usage: ros2 run antisway_ros record' in done.stdout
    assert 'flush_period_s' in done.stdout


class RecorderProcess(LoggedProcess):
    """``python -m antisway_ros.nodes.recorder`` on sim time, its log read line by line."""

    def __init__(self, output_dir):
        super().__init__(
            [sys.executable, '-m', 'antisway_ros.nodes.recorder', '--ros-args',
             '-p', f'output_dir:={output_dir}', '-p', 'bag_name:=run',
             '-p', 'flush_period_s:=0.05', '-p', 'use_sim_time:=true',
             '--log-level', 'antisway_recorder:=debug'], GIVE_UP_S)


@pytest.fixture
def recorder_process(tmp_path):
    process = RecorderProcess(tmp_path)
    yield process
    process.stop()


def publish_states_until_on_disk(ros, recorder_process, count):
    """Publish ``count`` controller-state messages; return them once the recorder flushed."""
    context, executor, nodes = ros
    recorder_process.wait_for(r'recording \d+ topics')
    source = rclpy.create_node('test_state_source', context=context)
    nodes.append(source)
    executor.add_node(source)
    spec = interfaces.CONTROLLER_STATE  # reliable, queue of 10: none of 5 can be dropped
    publisher = source.create_publisher(message_class(spec), spec.name, qos_profile(spec.qos))
    spin_until(executor, lambda: publisher.get_subscription_count() > 0, 'the recorder')
    sent = [sample_message(spec, k) for k in range(count)]
    for msg in sent:
        publisher.publish(msg)
    recorder_process.wait_for(r'(\d+) messages on disk',
                              lambda match: int(match.group(1)) >= count)
    return sent


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_recorder_closes_its_bag_with_everything_received(
        ros, recorder_process, tmp_path, signum):
    sent = publish_states_until_on_disk(ros, recorder_process, 5)
    status, log = recorder_process.finish(signum)
    assert status == 0, log
    assert 'Traceback' not in log
    assert 'closed' in log
    got = read_bag(tmp_path / 'run')[interfaces.CONTROLLER_STATE]
    assert [list(msg.data) for _, msg in got] == [list(msg.data) for msg in sent]
    # Sim time with no /clock published: the node clock reads zero.
    assert {t for t, _ in got} == {0}


def test_a_sigkilled_recorder_leaves_a_repairable_bag_with_everything_flushed(
        ros, recorder_process, tmp_path):
    sent = publish_states_until_on_disk(ros, recorder_process, 5)
    status, _ = recorder_process.finish(signal.SIGKILL)
    assert status == -signal.SIGKILL
    with pytest.raises(BagError, match='no metadata.yaml'):
        read_bag(tmp_path / 'run')
    got = read_bag(repair_bag(tmp_path / 'run'))[interfaces.CONTROLLER_STATE]
    assert [list(msg.data) for _, msg in got] == [list(msg.data) for msg in sent]
