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
Write run recordings as rosbag2 bags with MCAP storage, from raw CDR messages.

A bag is a folder holding ``metadata.yaml`` and ``<folder name>.mcap``, in the
rosbag2 version-9 layout that ROS 2 Jazzy writes: ros2msg schemas, CDR messages, the
RIHS01 type hashes and each topic's ``offered_qos_profiles``, both in the metadata
file and in the MCAP channel metadata.  ``ros2 bag info``, ``ros2 bag play`` and
Foxglove open it as it is.

Durability
----------
* ``close()`` (also on leaving a ``with`` block, and what the recorder does on SIGINT
  and SIGTERM) writes the MCAP index, footer and ``metadata.yaml``: the bag holds every
  message written.
* ``flush()`` hands every message written so far to the operating system as a
  complete MCAP chunk.  A process killed without a chance to close (SIGKILL, a crash)
  leaves an MCAP file without index, footer and ``metadata.yaml``; it holds every
  message written before the last ``flush()``, and ``repair_bag`` turns it into a
  complete bag.  Nothing is promised after a power loss (no fsync).
* A write that fails (a full disk, a file size limit, an I/O error) ends the bag at
  once: the MCAP file is cut back to the end of the last chunk handed to the operating
  system (the last ``flush()``, or one before it when even the file's end record does
  not fit), given an end record, and ``metadata.yaml`` is written for what it holds;
  ``failure`` says what happened and what was kept, and BagError is raised with that
  text.  The bag stays readable as it is; the messages after that chunk are lost.

Compression
-----------
``compression='zstd'`` compresses every MCAP chunk with Zstandard, as rosbag2's MCAP
storage presets do (``metadata.yaml`` then names no rosbag2 compression: it is inside
the MCAP file); ``ros2 bag``, Foxglove and ``read_bag`` read such a bag as it is, and
``repair_bag`` recovers it too.

No ROS import: this module runs without a ROS installation.
"""

import contextlib
from dataclasses import dataclass, replace
from pathlib import Path
import struct
import sys
from typing import Dict, Iterator, Mapping, Optional, Union

from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import breakup_chunk, StreamReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.rosbag2 import WriterError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_typestore, Stores

from ..core.errors import BagError
from ..interfaces import QosSpec

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd  # what rosbags reads and writes zstd chunks with

__all__ = ['BagWriter', 'COMPRESSIONS', 'qos_spec', 'repair_bag', 'rosbag_qos',
           'ROSBAG2_VERSION', 'TYPESTORE']

#: The rosbag2 metadata version ROS 2 Jazzy writes (QoS policies as names).
ROSBAG2_VERSION = 9
#: Message definitions and type hashes of ROS 2 Jazzy.
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
#: Chunk compressions ``BagWriter`` writes: none, or Zstandard.
COMPRESSIONS = ('none', 'zstd')
#: RMW_DURATION_INFINITE: what Jazzy records for unset deadline, lifespan and lease.
_INFINITE = QosTime(sec=9223372036, nsec=854775807)
#: What ends an MCAP file whose summary cannot be written: a data-end record, a footer
#: pointing to no summary, the closing magic (50 bytes, less than any chunk).  Readers
#: then scan the chunks (rosbags, the mcap package and ``ros2 bag`` do).
_MCAP_MAGIC = b'\x89MCAP0\r\n'
_BARE_END = (b'\x0f' + (4).to_bytes(8, 'little') + bytes(4)
             + b'\x02' + (20).to_bytes(8, 'little') + bytes(20) + _MCAP_MAGIC)


def rosbag_qos(spec: QosSpec) -> Qos:
    """Return the rosbags QoS profile of a publisher offering ``spec`` (keep-last history)."""
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=spec.depth,
        reliability=QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
        durability=(QosDurability.TRANSIENT_LOCAL if spec.transient_local
                    else QosDurability.VOLATILE),
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


def qos_spec(qos: Qos) -> QosSpec:
    """Return the QosSpec of a recorded rosbags QoS profile (inverse of ``rosbag_qos``)."""
    return QosSpec(reliable=qos.reliability == QosReliability.RELIABLE,
                   transient_local=qos.durability == QosDurability.TRANSIENT_LOCAL,
                   depth=qos.depth)


@dataclass(frozen=True)
class _Durable:
    """A point up to which the MCAP file is with the operating system: a chunk's end."""

    offset: int                 # file size, bytes
    counts: Dict[int, int]      # messages per connection id in the file
    first_ns: int               # smallest and largest log time in the file, ns
    last_ns: int
    messages: int


class BagWriter:
    """
    A new rosbag2 (MCAP) bag: ``add_topic`` once per topic, then ``write`` raw CDR.

    The bag is created by the constructor and never overwrites anything: an existing
    path raises BagError.  Use it as a context manager or call ``close()``.  A write
    that fails closes the bag with what was on disk (see the module notes).

    Parameters
    ----------
    path : path-like
        The bag folder to create (its parent folders are created too).
    custom_data : mapping of str to str
        Stored in ``metadata.yaml`` under ``custom_data`` (e.g. scenario, namespace).
    compression : str
        One of COMPRESSIONS: ``'zstd'`` compresses each MCAP chunk (see the module notes).

    """

    def __init__(self, path: Union[str, Path], *,
                 custom_data: Optional[Mapping[str, str]] = None, compression: str = 'none'):
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(f'{self.path}: unknown compression {compression!r}; allowed: '
                           f'{", ".join(COMPRESSIONS)}')
        if self.path.exists():
            raise BagError(f'{self.path}: exists already; a recording is never overwritten')
        self._writer = Writer(self.path, version=ROSBAG2_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        if compression == 'zstd':
            # STORAGE mode is the MCAP plugin's own chunk compression, not rosbag2's.
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(str(key), str(value))
        try:
            self._writer.open()
        except (WriterError, OSError) as err:
            # Another writer created the folder between the check and here.
            raise BagError(f'{self.path}: cannot create the bag ({err})') from None
        self._closed = False
        self.message_count = 0
        #: Why the bag was closed early and what it kept (None: it was not).
        self.failure: Optional[str] = None
        self._durable = []
        try:
            self._writer.storage.bio.flush()
        except OSError as err:
            self._fail(err)
        self._mark_durable()

    def add_topic(self, name: str, msgtype: str, qos: QosSpec):
        """
        Register a topic; return the handle ``write`` takes.

        ``name`` is the fully resolved topic name (``/gantry/sway_angle``), ``msgtype``
        a ROS 2 Jazzy type (``std_msgs/msg/Float64``), ``qos`` what its publishers offer.
        """
        self._check_open()
        if msgtype not in TYPESTORE.fielddefs:
            raise BagError(f'{self.path}: topic {name}: unknown message type {msgtype!r}')
        try:
            return self._writer.add_connection(name, msgtype, typestore=TYPESTORE,
                                               serialization_format='cdr',
                                               offered_qos_profiles=[rosbag_qos(qos)])
        except WriterError as err:
            raise BagError(f'{self.path}: topic {name}: {err}') from None

    def write(self, topic, data: bytes, log_time_ns: int) -> None:
        """
        Append one CDR-serialised message received at ``log_time_ns`` (ns).

        Raises BagError when the bag is closed, or the write failed (the bag is then
        closed with what was on disk, see ``failure``).
        """
        self._check_open()
        storage = self._writer.storage
        chunks = len(storage.chunks)
        try:
            self._writer.write(topic, log_time_ns, data)
            if len(storage.chunks) != chunks:
                # rosbags closed a full chunk: hand it over, so a failure keeps it.
                storage.bio.flush()
                self._mark_durable(self.message_count + 1)
        except OSError as err:
            self._fail(err)
        self.message_count += 1

    def flush(self) -> None:
        """
        Hand every message written so far to the operating system.

        After this a SIGKILL loses nothing written before (see the module notes).
        Costs one MCAP chunk (about 60 bytes of index per topic): call it periodically,
        not per message.
        """
        self._check_open()
        # rosbags keeps the current chunk in memory until it reaches 1 MiB; closing it
        # early is the only way to get those messages into the file before close().
        storage = self._writer.storage
        try:
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()
        except OSError as err:
            self._fail(err)
        self._mark_durable()

    def close(self) -> None:
        """
        Write index, footer and metadata.yaml; later calls do nothing.

        Raises BagError when that fails (the bag is then closed with what was on disk).
        """
        if self._closed:
            return
        try:
            self._writer.close()
        except OSError as err:
            self._fail(err)
        self._closed = True

    def _mark_durable(self, messages: Optional[int] = None) -> None:
        writer = self._writer
        point = _Durable(offset=writer.storage.bio.tell(), counts=dict(writer.counts),
                         first_ns=writer.min_timestamp, last_ns=writer.max_timestamp,
                         messages=self.message_count if messages is None else messages)
        # Two are enough: the end record fits where the chunk before the last one ended.
        self._durable = self._durable[-1:] + [point]

    def _fail(self, err: OSError) -> None:
        self._closed = True
        reason = err.strerror or str(err)
        kept = self._salvage()
        self.failure = f'{self.path}: write failed ({reason}): recording stopped; {kept}'
        raise BagError(self.failure) from None

    def _salvage(self) -> str:
        """End the bag at the last durable point; return what it kept, in words."""
        writer, storage = self._writer, self._writer.storage
        if storage is None:
            # rosbags ended the MCAP file; writing metadata.yaml failed.
            return ('the MCAP file is complete but metadata.yaml could not be written '
                    '(antisway_ros.bag.repair_bag rebuilds the bag elsewhere)')
        with contextlib.suppress(OSError):
            storage.bio.close()
        for point in reversed(self._durable):
            try:
                with open(storage.path, 'r+b') as stream:
                    stream.truncate(point.offset)
                    stream.seek(point.offset)
                    stream.write(_BARE_END)
            except OSError:
                continue
            break
        else:
            return f'{storage.path} could not be ended: repair_bag recovers what it holds'
        writer.counts = {cid: point.counts.get(cid, 0) for cid in writer.counts}
        writer.min_timestamp, writer.max_timestamp = point.first_ns, point.last_ns
        # The MCAP file is ended above; rosbags only has to write metadata.yaml.
        storage.close = lambda version, metadata: None
        try:
            writer.close()
        except OSError as err:
            return (f'{storage.path} holds {point.messages} messages but metadata.yaml '
                    f'could not be written ({err.strerror or err}): repair_bag rebuilds it')
        lost = self.message_count - point.messages
        return (f'the bag keeps the {point.messages} messages on disk before the failure '
                f'({lost} after them lost) and is readable as it is')

    @property
    def closed(self) -> bool:
        """Return True once ``close()`` has run."""
        return self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f'{self.path}: bag is closed')

    def __enter__(self) -> 'BagWriter':
        """Return the open writer."""
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        """Close the bag, also on an exception: what was written is kept."""
        self.close()


def _records(reader: StreamReader) -> Iterator[object]:
    """Yield the records of an MCAP stream, those inside chunks (any compression) too."""
    for record in reader.records:
        if not isinstance(record, Chunk):
            yield record
        elif record.compression == 'zstd':
            # mcap decompresses zstd only with the zstandard package; rosbags' zstd does.
            yield from breakup_chunk(replace(record, compression='',
                                             data=zstd.decompress(record.data)))
        else:
            yield from breakup_chunk(record)


def repair_bag(path: Union[str, Path], output: Optional[Union[str, Path]] = None) -> Path:
    """
    Rebuild a complete bag from a bag whose writer was killed before ``close()``.

    Reads the MCAP file of the bag folder ``path`` record by record up to where it
    breaks off and writes every complete message into a new bag ``output`` (default:
    ``<path>_repaired`` beside it); the damaged bag is left as it is.  Returns the
    new bag's path.

    Raises
    ------
    BagError
        No MCAP file, nothing recoverable, or ``output`` exists already.

    """
    path = Path(path)
    files = sorted(path.glob('*.mcap')) if path.is_dir() else [path]
    if not path.exists() or not files:
        raise BagError(f'{path}: no MCAP file to repair')
    output = Path(output) if output is not None else path.with_name(path.name + '_repaired')
    if output.exists():
        raise BagError(f'{output}: exists already; a recording is never overwritten')
    schemas, channels, messages = {}, {}, []
    for mcap_path in files:
        with open(mcap_path, 'rb') as stream:
            try:
                for record in _records(StreamReader(stream, emit_chunks=True)):
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        messages.append(record)
            except (McapError, struct.error, ValueError, UnicodeDecodeError, zstd.ZstdError):
                pass  # the file breaks off inside a record: everything before it is kept
    if not channels:
        raise BagError(f'{path}: no complete MCAP chunk, nothing to recover')
    with BagWriter(output) as bag:
        topics = {}
        for channel in channels.values():
            profiles = parse_qos(channel.metadata.get('offered_qos_profiles', ''))
            # Without recorded QoS, offer what rosbag2 offers by default.
            qos = qos_spec(profiles[0]) if profiles else QosSpec(True, False, 10)
            topics[channel.id] = bag.add_topic(channel.topic, schemas[channel.schema_id], qos)
        for message in messages:
            if message.channel_id in topics:
                bag.write(topics[message.channel_id], message.data, message.log_time)
    return output
