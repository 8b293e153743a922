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
Read run recordings (rosbag2 folders) back, by the topic names of ``interfaces``.

Every problem with a bag, a missing folder, a missing or broken ``metadata.yaml``,
a truncated or corrupt MCAP file, a missing topic or a topic of the wrong type, raises
BagError with a one-line message naming the file and the problem.

No ROS import: messages come back as rosbags message objects (``msg.data``,
``msg.header.stamp.sec`` ... as in ROS).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

from rosbags.highlevel import AnyReader
import yaml

from ..core.errors import BagError
from ..core.metrics import RunSeries
from ..core.model import G_STANDARD
from ..decisions import Decisions, run_series_from
from ..interfaces import CONTROLLER_STATE, RECORDED_TOPICS, TopicSpec, TRUE_STATE

__all__ = ['BagTopic', 'RecordedBag', 'NAMESPACE_KEY', 'RUN_TOPICS', 'read_bag',
           'resolve_topic', 'run_series']

#: Topics ``run_series`` needs: the true state and the decision records.
RUN_TOPICS = (TRUE_STATE, CONTROLLER_STATE)

#: ``custom_data`` key under which the recorder stores the namespace it ran in.
NAMESPACE_KEY = 'antisway_ros.namespace'


@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag as listed in its metadata: name, type, message count."""

    name: str
    msgtype: str
    message_count: int


@dataclass(frozen=True)
class RecordedBag:
    """
    The requested topics of a bag, in receive-time order.

    Attributes
    ----------
    path : Path
        The bag folder.
    namespace : str
        Namespace the relative topic names were resolved in.
    topics : dict of str to BagTopic
        Every topic in the bag, by its full name.
    messages : dict of str to list of (int, object)
        For each requested topic, by its ``interfaces`` name (``TopicSpec.name``): the
        (log time in ns, message) pairs.  The message is a rosbags object, or the CDR
        bytes when read with ``raw=True``.
    custom_data : dict of str to str
        The bag's ``custom_data`` (scenario, namespace ...).

    """

    path: Path
    namespace: str
    topics: Dict[str, BagTopic]
    messages: Dict[str, List[Tuple[int, object]]]
    custom_data: Dict[str, str]

    def __getitem__(self, topic: Union[TopicSpec, str]) -> List[Tuple[int, object]]:
        """Return the (log time ns, message) list of a requested topic (spec or name)."""
        return self.messages[topic.name if isinstance(topic, TopicSpec) else topic]


def resolve_topic(name: str, namespace: str = '/') -> str:
    """Return the full name of an ``interfaces`` topic name in ``namespace``."""
    if name.startswith('/'):
        return name
    return namespace.rstrip('/') + '/' + name


def _one_line(text: object) -> str:
    return ' '.join(str(text).split())


def _load_metadata(path: Path) -> dict:
    metadata_path = path / 'metadata.yaml'
    if not metadata_path.is_file():
        raise BagError(f'{path}: no metadata.yaml (not a rosbag2 bag, or its recorder was '
                       'killed before closing it: antisway_ros.bag.repair_bag recovers it)')
    try:
        document = yaml.safe_load(metadata_path.read_text(encoding='utf-8'))
        info = document['rosbag2_bagfile_information']
        files = [path / Path(str(name)).name for name in info['relative_file_paths']]
        topics = {
            entry['topic_metadata']['name']: BagTopic(
                name=entry['topic_metadata']['name'], msgtype=entry['topic_metadata']['type'],
                message_count=int(entry['message_count']))
            for entry in info['topics_with_message_count']}
        custom_data = {str(k): str(v) for k, v in (info.get('custom_data') or {}).items()}
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise BagError(f'{metadata_path}: unreadable ({_one_line(err)})') from None
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise BagError(f'{metadata_path}: not rosbag2 metadata (missing or bad entry '
                       f'{_one_line(err)})') from None
    missing_files = [str(f) for f in files if not f.is_file()]
    if missing_files:
        raise BagError(f'{path}: storage file missing: {", ".join(missing_files)}')
    return {'files': files, 'topics': topics, 'custom_data': custom_data}


def _check_topics(path: Path, available: Mapping[str, BagTopic],
                  wanted: Mapping[str, TopicSpec]) -> None:
    missing = [name for name in wanted if name not in available]
    if missing:
        raise BagError(f'{path}: topic(s) missing: {", ".join(missing)} '
                       f'(bag has: {", ".join(sorted(available)) or "no topics"})')
    for name, spec in wanted.items():
        if available[name].msgtype != spec.type:
            raise BagError(f'{path}: topic {name} has type {available[name].msgtype}, '
                           f'expected {spec.type}')


def _deserialize(typestore, data: bytes, msgtype: str) -> object:
    """
    Deserialise CDR ``data`` of ``msgtype``, accepting trailing alignment padding.

    Fast CDR (the ROS 2 Jazzy serialiser) pads a message that ends in an empty
    float64 sequence (JointState without effort) to 8 bytes; rosbags' own check counts
    those bytes as a size mismatch, so the message is decoded here without it.
    """
    if len(data) < 4 or bytes(data[:2]) not in (b'\x00\x00', b'\x00\x01'):
        raise ValueError('invalid or unsupported CDR encapsulation')
    msgdef = typestore.get_msgdef(msgtype)
    decode = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    message, end = decode(memoryview(data)[4:], 0, msgdef.cls, typestore)
    if len(data) - 4 - end >= 8:
        raise ValueError(f'CDR message of {msgtype} has {len(data) - 4 - end} bytes too many')
    return message


def read_bag(path: Union[str, Path], topics: Sequence[TopicSpec] = RECORDED_TOPICS, *,
             namespace: Optional[str] = None, raw: bool = False,
             optional: Sequence[TopicSpec] = ()) -> RecordedBag:
    """
    Read the messages of ``topics`` from the bag folder ``path``.

    Parameters
    ----------
    path : path-like
        The bag folder (a path to the ``.mcap`` file inside it is accepted too).
    topics : sequence of TopicSpec
        Topics that must be in the bag with their ``interfaces`` type; others are skipped.
    namespace : str, optional
        Namespace of the recorded nodes; default: the one the recorder stored, else ``/``.
    raw : bool
        Return the CDR bytes instead of message objects (for republishing).
    optional : sequence of TopicSpec
        Topics read as well if the bag has them (with their ``interfaces`` type); one
        the bag lacks is not in ``messages``.

    Raises
    ------
    BagError
        The bag is missing, damaged, or lacks a topic or has it with another type.

    """
    path = Path(path)
    if path.suffix == '.mcap' and path.is_file() and (path.parent / 'metadata.yaml').is_file():
        path = path.parent
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    if not path.is_dir():
        raise BagError(f'{path}: not a bag folder (expected a folder with metadata.yaml '
                       'and an .mcap file)')
    metadata = _load_metadata(path)
    if namespace is None:
        namespace = metadata['custom_data'].get(NAMESPACE_KEY, '/')
    wanted = {resolve_topic(spec.name, namespace): spec for spec in topics}
    _check_topics(path, metadata['topics'], wanted)
    present = {resolve_topic(spec.name, namespace): spec for spec in optional
               if resolve_topic(spec.name, namespace) in metadata['topics']}
    _check_topics(path, metadata['topics'], present)
    wanted.update(present)
    storage = ', '.join(str(f) for f in metadata['files'])
    messages = {spec.name: [] for spec in wanted.values()}
    try:
        with AnyReader([path]) as reader:
            connections = [c for c in reader.connections if c.topic in wanted]
            for connection, log_time_ns, data in reader.messages(connections=connections):
                spec = wanted[connection.topic]
                if connection.msgtype != spec.type:
                    raise BagError(f'{storage}: topic {connection.topic} has type '
                                   f'{connection.msgtype}, expected {spec.type}')
                message = bytes(data) if raw else _deserialize(reader.typestore, data,
                                                               connection.msgtype)
                messages[spec.name].append((log_time_ns, message))
    except BagError:
        raise
    except Exception as err:  # whatever the storage parser trips over is damage to the file
        raise BagError(f'{storage}: truncated or corrupt '
                       f'({type(err).__name__}: {_one_line(err)})') from None
    return RecordedBag(path=path, namespace=namespace, topics=metadata['topics'],
                       messages=messages, custom_data=metadata['custom_data'])


def run_series(bag: RecordedBag, *, v_max_mps: float,
               g_mps2: float = G_STANDARD) -> RunSeries:
    """
    Turn a recorded run into the core's RunSeries, one row per true-state message.

    ``t`` and the plant arrays come from the true-state topic (header stamps, s; joints
    trolley, hoist, sway); the command, mode, target and the law's state from the
    decision records of ``antisway/state``, paired with the rows by the stamp of the
    sample each decided on (:func:`antisway_ros.decisions.run_series_from`): the
    recorder's receive times play no part.  ``v_max_mps`` and ``g_mps2`` are not in
    the bag: pass the controller's and the plant's.

    Raises BagError if the bag was read without one of RUN_TOPICS, has no true state,
    or a malformed record.
    """
    missing = [spec.name for spec in RUN_TOPICS if spec.name not in bag.messages]
    if missing:
        raise BagError(f'{bag.path}: read without topic(s) {", ".join(missing)}')
    states = [msg for _, msg in bag[TRUE_STATE]]
    if not states:
        raise BagError(f'{bag.path}: no {TRUE_STATE.name} messages: not a recorded run')
    decisions = Decisions.from_messages([msg for _, msg in bag[CONTROLLER_STATE]],
                                        where=str(bag.path))
    return run_series_from(states, decisions, v_max_mps=v_max_mps, g_mps2=g_mps2,
                           where=str(bag.path))
