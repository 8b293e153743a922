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
Bags with Zstandard-compressed MCAP chunks: written, read back, repaired after a kill.

The independent reader is the MCAP file itself, parsed record by record here with the
``mcap`` package's stream reader and the standard library's struct, decompressing the
chunks with the zstd module rosbags depends on.
"""

import shutil
import struct
import sys

from antisway_ros import interfaces
from antisway_ros.bag import BagWriter, read_bag, repair_bag
from antisway_ros.core.errors import BagError
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
import yaml

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd

SWAY = interfaces.SWAY_ANGLE
MESSAGE_OPCODE = 0x05


def chunks_of(mcap_path):
    with open(mcap_path, 'rb') as stream:
        return [r for r in StreamReader(stream, emit_chunks=True).records if isinstance(r, Chunk)]


def float_messages(chunk):
    """Values of the Float64 messages in a chunk, parsed by hand (MCAP records, CDR)."""
    data = zstd.decompress(chunk.data) if chunk.compression == 'zstd' else chunk.data
    values, offset = [], 0
    while offset < len(data):
        opcode, length = struct.unpack_from('<BQ', data, offset)
        offset += 9
        if opcode == MESSAGE_OPCODE:
            # channel id u16, sequence u32, log and publish time u64, then the CDR:
            # a 4-byte encapsulation header and the float64.
            values.append(struct.unpack_from('<d', data, offset + 2 + 4 + 8 + 8 + 4)[0])
        offset += length
    return values


def write(path, values, compression, flush_after=None):
    bag = BagWriter(path, compression=compression)
    topic = bag.add_topic('/' + SWAY.name, SWAY.type, SWAY.qos)
    for i, value in enumerate(values):
        bag.write(topic, serialize_message(Float64(data=value)), 1_000_000 * (i + 1))
        if i + 1 == flush_after:
            bag.flush()
    return bag


@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_every_chunk_has_the_compression_asked_for_and_reads_back(tmp_path, compression):
    values = [0.001 * i for i in range(3000)]
    write(tmp_path / 'run', values, compression, flush_after=1000).close()
    chunks = chunks_of(tmp_path / 'run' / 'run.mcap')
    assert len(chunks) == 2   # the flush closed one
    assert {c.compression for c in chunks} == {'' if compression == 'none' else 'zstd'}
    assert sum((float_messages(c) for c in chunks), []) == values
    assert [m.data for _, m in read_bag(tmp_path / 'run', (SWAY,))[SWAY]] == values
    # rosbag2 itself compresses nothing: the compression is inside the MCAP file.
    info = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['storage_identifier'] == 'mcap'


def test_zstd_makes_a_recording_smaller(tmp_path):
    values = [round(0.001 * i, 3) for i in range(3000)]
    write(tmp_path / 'plain', values, 'none').close()
    write(tmp_path / 'small', values, 'zstd').close()
    plain = (tmp_path / 'plain' / 'plain.mcap').stat().st_size
    small = (tmp_path / 'small' / 'small.mcap').stat().st_size
    assert small < plain / 2


def test_a_killed_compressed_recording_is_repaired_up_to_its_last_flush(tmp_path):
    values = [0.5 * i for i in range(1500)]
    bag = write(tmp_path / 'run', values, 'zstd', flush_after=1000)
    # What is on disk now is what a SIGKILL would leave: no footer, no metadata.yaml.
    (tmp_path / 'killed').mkdir()
    shutil.copy(tmp_path / 'run' / 'run.mcap', tmp_path / 'killed' / 'killed.mcap')
    bag.close()
    repaired = repair_bag(tmp_path / 'killed')
    assert [m.data for _, m in read_bag(repaired, (SWAY,))[SWAY]] == values[:1000]


def test_an_unknown_compression_is_refused_naming_the_choices(tmp_path):
    with pytest.raises(BagError, match="unknown compression 'lz4'; allowed: none, zstd"):
        BagWriter(tmp_path / 'run', compression='lz4')
    assert not (tmp_path / 'run').exists()
