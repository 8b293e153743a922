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
Bag writer, reader and repair, checked with readers that are not ours.

The messages are built and serialised by rclpy (the ROS C serialiser), written with
BagWriter, and read back with the ``mcap`` package's reader (bytes, schemas, channels,
counts), with rclpy's deserialiser and with rosbags (``read_bag``).  No ROS node runs.
"""

import math
from pathlib import Path
import shutil

from antisway_ros.bag import BagWriter, read_bag, repair_bag, rosbag_qos
from antisway_ros.bag.writer import qos_spec
from antisway_ros.core.errors import BagError
from antisway_ros.interfaces import CABLE_LENGTH, CONTROLLER_MODE, MEASUREMENT_TOPICS
from antisway_ros.interfaces import RECORDED_TOPICS, SWAY_ANGLE, TARGET_POSITION
from antisway_ros.interfaces import TROLLEY_POSITION, TROLLEY_VELOCITY, TRUE_STATE
from builtin_interfaces.msg import Time
from mcap.reader import make_reader
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
import yaml

SAMPLE_NS = 10_000_000  # 100 Hz


def full_name(spec):
    return spec.name if spec.name.startswith('/') else '/' + spec.name


def published_run():
    """
    (topic spec, log time ns, rclpy message, its CDR bytes) of a short run, in time order.

    Serialised once: the alignment padding rclpy leaves in the bytes is not initialised,
    so a second serialisation of the same message may differ in those bytes.
    """
    run = [(TARGET_POSITION, 0, Float64(data=12.5)), (CONTROLLER_MODE, 0, String(data='start'))]
    for k in range(5):
        t = k * SAMPLE_NS
        run += [(SWAY_ANGLE, t, Float64(data=0.01 * k)),
                (TROLLEY_VELOCITY, t, Float64(data=0.2 * k)),
                (TROLLEY_POSITION, t, Float64(data=1.0 + 0.002 * k)),
                (CABLE_LENGTH, t, Float64(data=5.0)),
                (TRUE_STATE, t, JointState(
                    header=_stamp(t), name=['trolley', 'hoist', 'sway'],
                    position=[1.0 + 0.002 * k, 5.0, 0.01 * k], velocity=[0.2 * k, 0.0, 0.1]))]
    return [(spec, t, msg, serialize_message(msg)) for spec, t, msg in run]


def _stamp(t_ns):
    header = JointState().header
    header.stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    return header


def write_bag(path, run, topics=RECORDED_TOPICS, flush_after=None):
    with BagWriter(path, custom_data={'antisway_ros.scenario': 'unit'}) as bag:
        handles = {spec.name: bag.add_topic(full_name(spec), spec.type, spec.qos)
                   for spec in topics}
        for i, (spec, t, _, cdr) in enumerate(run):
            bag.write(handles[spec.name], cdr, t)
            if flush_after is not None and i + 1 == flush_after:
                bag.flush()
                shutil.copytree(path, path.with_name(path.name + '_at_kill'))
    return path


@pytest.fixture
def run_bag(tmp_path):
    run = published_run()
    return run, write_bag(tmp_path / 'run', run)


def test_mcap_reader_sees_the_published_bytes_schemas_and_channels(run_bag):
    run, path = run_bag
    with open(path / 'run.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
        got = [(ch.topic, m.log_time, m.data) for _, ch, m in reader.iter_messages()]
    assert set(channels) == {full_name(spec) for spec in RECORDED_TOPICS}
    for spec in RECORDED_TOPICS:
        channel = channels[full_name(spec)]
        assert channel.message_encoding == 'cdr'
        assert summary.schemas[channel.schema_id].name == spec.type
    assert {s.encoding for s in schemas.values()} == {'ros2msg'}
    assert schemas['std_msgs/msg/Float64'].data.decode().strip() == 'float64 data'
    expected = [(full_name(spec), t, cdr) for spec, t, _, cdr in run]
    assert sorted(got) == sorted(expected)
    counts = summary.statistics.channel_message_counts
    assert counts[channels[full_name(SWAY_ANGLE)].id] == 5
    assert counts[channels[full_name(TARGET_POSITION)].id] == 1
    assert summary.statistics.message_count == len(run)


def test_mcap_bytes_decode_with_rclpy_to_the_published_values(run_bag):
    run, path = run_bag
    with open(path / 'run.mcap', 'rb') as stream:
        records = make_reader(stream).iter_messages(topics=['/gantry/true_state'])
        decoded = [deserialize_message(m.data, JointState) for _, _, m in records]
    sent = [msg for spec, _, msg, _ in run if spec is TRUE_STATE]
    assert decoded == sent


def test_read_bag_returns_the_published_messages(run_bag):
    run, path = run_bag
    bag = read_bag(path)
    for spec in RECORDED_TOPICS:
        sent = [(t, msg) for s, t, msg, _ in run if s is spec]
        got = bag[spec]
        assert [t for t, _ in got] == [t for t, _ in sent]
        for (_, mine), (_, theirs) in zip(got, sent):
            if isinstance(theirs, JointState):
                assert list(mine.name) == theirs.name
                assert list(mine.position) == list(theirs.position)
                assert list(mine.velocity) == list(theirs.velocity)
                assert (mine.header.stamp.sec, mine.header.stamp.nanosec) == \
                    (theirs.header.stamp.sec, theirs.header.stamp.nanosec)
            else:
                assert mine.data == theirs.data
    assert bag.custom_data['antisway_ros.scenario'] == 'unit'
    raw = read_bag(path, [TARGET_POSITION], raw=True)
    assert raw[TARGET_POSITION] == [(t, cdr) for s, t, _, cdr in run if s is TARGET_POSITION]


def test_metadata_yaml_lists_topics_counts_and_qos_as_jazzy_writes_them(run_bag):
    run, path = run_bag
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run.mcap']
    assert info['message_count'] == len(run)
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {full_name(spec) for spec in RECORDED_TOPICS}
    sway = topics['/gantry/sway_angle']
    assert sway['message_count'] == 5
    assert sway['topic_metadata']['type'] == 'std_msgs/msg/Float64'
    assert sway['topic_metadata']['serialization_format'] == 'cdr'
    assert sway['topic_metadata']['type_description_hash'].startswith('RIHS01_')
    infinite = {'sec': 9223372036, 'nsec': 854775807}
    assert sway['topic_metadata']['offered_qos_profiles'] == [{
        'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
        'durability': 'volatile', 'deadline': infinite, 'lifespan': infinite,
        'liveliness': 'automatic', 'liveliness_lease_duration': infinite,
        'avoid_ros_namespace_conventions': False}]
    target_qos = topics['/antisway/target_position']['topic_metadata']['offered_qos_profiles']
    assert (target_qos[0]['reliability'], target_qos[0]['durability'],
            target_qos[0]['depth']) == ('reliable', 'volatile', 1)  # no latched motion
    with open(path / 'run.mcap', 'rb') as stream:
        channels = make_reader(stream).get_summary().channels.values()
    in_mcap = {c.topic: yaml.safe_load(c.metadata['offered_qos_profiles']) for c in channels}
    assert in_mcap['/gantry/sway_angle'] == sway['topic_metadata']['offered_qos_profiles']


@pytest.mark.parametrize('spec', sorted({t.qos for t in RECORDED_TOPICS}, key=repr))
def test_qos_maps_to_rosbags_and_back(spec):
    assert qos_spec(rosbag_qos(spec)) == spec


def test_writer_never_overwrites(tmp_path):
    existing = tmp_path / 'bag'
    existing.mkdir()
    (existing / 'keep.txt').write_text('old run')
    with pytest.raises(BagError, match=r'bag: exists already'):
        BagWriter(existing)
    assert (existing / 'keep.txt').read_text() == 'old run'
    assert sorted(p.name for p in existing.iterdir()) == ['keep.txt']


def assert_one_line_error(path, match, *args, **kwargs):
    with pytest.raises(BagError) as caught:
        read_bag(path, *args, **kwargs)
    message = str(caught.value)
    assert '\n' not in message
    assert match in message
    return message


def test_missing_bag_is_named(tmp_path):
    message = assert_one_line_error(tmp_path / 'nope', 'no such bag')
    assert str(tmp_path / 'nope') in message


def test_truncated_mcap_is_named(run_bag):
    _, path = run_bag
    mcap_path = path / 'run.mcap'
    data = mcap_path.read_bytes()
    mcap_path.write_bytes(data[:len(data) // 2])
    message = assert_one_line_error(path, 'truncated or corrupt')
    assert str(mcap_path) in message


def test_corrupt_mcap_is_named(run_bag):
    _, path = run_bag
    mcap_path = path / 'run.mcap'
    data = bytearray(mcap_path.read_bytes())
    data[:8] = b'GARBAGE!'
    mcap_path.write_bytes(bytes(data))
    message = assert_one_line_error(path, 'truncated or corrupt')
    assert str(mcap_path) in message


def test_corrupt_metadata_is_named(run_bag):
    _, path = run_bag
    (path / 'metadata.yaml').write_text('rosbag2_bagfile_information: [unclosed\n')
    assert str(path / 'metadata.yaml') in assert_one_line_error(path, 'unreadable')


def test_missing_metadata_is_named(run_bag):
    _, path = run_bag
    (path / 'metadata.yaml').unlink()
    message = assert_one_line_error(path, 'no metadata.yaml')
    assert 'repair_bag' in message


def test_missing_storage_file_is_named(run_bag):
    _, path = run_bag
    (path / 'run.mcap').unlink()
    assert str(path / 'run.mcap') in assert_one_line_error(path, 'storage file missing')


def test_missing_topics_are_named(tmp_path):
    path = write_bag(tmp_path / 'partial', [], topics=MEASUREMENT_TOPICS)
    message = assert_one_line_error(path, 'topic(s) missing')
    assert '/gantry/true_state' in message and '/antisway/mode' in message
    assert '/gantry/sway_angle' not in message.split('(bag has')[0]
    assert read_bag(path, MEASUREMENT_TOPICS)[SWAY_ANGLE] == []


def test_topic_of_unexpected_type_is_named(tmp_path):
    with BagWriter(tmp_path / 'typo') as bag:
        bag.add_topic('/gantry/sway_angle', 'std_msgs/msg/String', SWAY_ANGLE.qos)
    message = assert_one_line_error(tmp_path / 'typo', 'has type std_msgs/msg/String',
                                    [SWAY_ANGLE])
    assert 'expected std_msgs/msg/Float64' in message


def test_namespace_resolves_relative_names(tmp_path):
    with BagWriter(tmp_path / 'ns') as bag:
        topic = bag.add_topic('/crane1/gantry/sway_angle', SWAY_ANGLE.type, SWAY_ANGLE.qos)
        bag.write(topic, serialize_message(Float64(data=0.5)), 7)
    assert_one_line_error(tmp_path / 'ns', '/gantry/sway_angle', [SWAY_ANGLE])
    got = read_bag(tmp_path / 'ns', [SWAY_ANGLE], namespace='/crane1')[SWAY_ANGLE]
    assert [(t, m.data) for t, m in got] == [(7, 0.5)]


def test_repair_recovers_every_message_flushed_before_a_kill(tmp_path):
    run = published_run()
    flushed = 12
    write_bag(tmp_path / 'run', run, flush_after=flushed)
    killed = tmp_path / 'run_at_kill'
    assert not (killed / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='no metadata.yaml'):
        read_bag(killed)
    repaired = repair_bag(killed)
    assert repaired == Path(str(killed) + '_repaired')
    with open(repaired / f'{repaired.name}.mcap', 'rb') as stream:
        got = sorted((ch.topic, m.log_time, m.data)
                     for _, ch, m in make_reader(stream).iter_messages())
    expected = sorted((full_name(spec), t, cdr) for spec, t, _, cdr in run[:flushed])
    assert got == expected
    assert math.isclose(read_bag(repaired)[TARGET_POSITION][0][1].data, 12.5)
    with pytest.raises(BagError, match='exists already'):
        repair_bag(killed)


def test_fast_cdr_end_padding_is_accepted_but_extra_data_is_not(tmp_path):
    no_effort = JointState(name=['trolley'], position=[1.0], velocity=[0.5])
    data = serialize_message(no_effort)
    with BagWriter(tmp_path / 'pad') as bag:
        topic = bag.add_topic('/gantry/true_state', TRUE_STATE.type, TRUE_STATE.qos)
        bag.write(topic, data, 1)
    got = read_bag(tmp_path / 'pad', [TRUE_STATE])[TRUE_STATE][0][1]
    assert (list(got.position), list(got.velocity), len(got.effort)) == ([1.0], [0.5], 0)
    with BagWriter(tmp_path / 'long') as bag:
        topic = bag.add_topic('/gantry/true_state', TRUE_STATE.type, TRUE_STATE.qos)
        bag.write(topic, data + bytes(8), 1)
    assert_one_line_error(tmp_path / 'long', 'bytes too many', [TRUE_STATE])
