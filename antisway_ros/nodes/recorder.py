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
Run recorder: every topic of ``interfaces.RECORDED_TOPICS`` into a rosbag2 (MCAP) bag.

``ros2 run antisway_ros record [--ros-args -p scenario:=NAME -p use_sim_time:=true]``

Messages are taken from the middleware as serialised CDR (``raw`` subscriptions) and
written as they are, stamped with the receive time on the node clock (sim time with
``use_sim_time``): nothing is deserialised in the receive path.  Ctrl-C and SIGTERM
close the bag (more of them while it closes change nothing); a SIGKILL loses at most
the last ``flush_period_s`` (see ``antisway_ros.bag.writer``).  A write that fails (a
full disk) stops the recording: the bag is closed with what was on disk, the error
logged, and ``record`` exits with status 1.  ``compression:=zstd`` compresses the
MCAP chunks.  ``bag_name`` names a folder inside ``output_dir``; one that leads out of
it (``../x``, an absolute path elsewhere) is refused.
"""

import dataclasses
from datetime import datetime
from pathlib import Path
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from .ros_common import declare_parameter_table, message_class, qos_profile, run_node
from .ros_common import usage_text
from ..bag.reader import NAMESPACE_KEY
from ..bag.writer import BagWriter, COMPRESSIONS
from ..core.errors import BagError
from ..core.params import ParamSpec
from ..interfaces import RECORDED_TOPICS

__all__ = ['RecorderNode', 'RECORDER_PARAMETERS', 'bag_path_for', 'main',
           'EXIT_RECORDING_FAILED']

#: Exit status of ``record`` when writing the bag failed (it keeps what was on disk).
EXIT_RECORDING_FAILED = 1

#: Subscriber queue depth: deep enough that a burst is not dropped while writing.
RECORD_QUEUE_DEPTH = 100

RECORDER_PARAMETERS = (
    ParamSpec('output_dir', 'bags', 'Folder the bag is created in', runtime=False),
    ParamSpec('bag_name', '', 'Bag folder name, inside output_dir; empty: '
              "<YYYYmmdd-HHMMSS>_<scenario or 'run'>", runtime=False),
    ParamSpec('scenario', '', 'Scenario name, part of the bag name and stored in its '
              'metadata', runtime=False),
    ParamSpec('compression', 'none', 'MCAP chunk compression: none, or zstd (a few times '
              'smaller; ros2 bag, Foxglove and antisway_ros read both)',
              choices=COMPRESSIONS, runtime=False),
    ParamSpec('flush_period_s', 1.0, 'Wall-clock period at which recorded messages are '
              'handed to the operating system (what a SIGKILL can lose at most)', 's',
              0.01, 60.0, runtime=False),
)


def bag_path_for(output_dir: str, bag_name: str, scenario: str, now: datetime) -> Path:
    """
    Return the folder of a new bag.

    ``bag_name`` if given, else ``<YYYYmmdd-HHMMSS>_<scenario or 'run'>`` from ``now``,
    with ``_2``, ``_3`` ... appended while such a folder exists (a given ``bag_name``
    that exists is refused by the writer instead).  Raises BagError when ``bag_name``
    leads out of ``output_dir`` (``..``, an absolute path elsewhere, a symbolic link
    out of it) or names ``output_dir`` itself.
    """
    if bag_name:
        path = Path(output_dir) / bag_name
        inside = Path(output_dir).resolve()
        if inside not in path.resolve().parents:
            raise BagError(f'bag_name {bag_name!r} leads out of output_dir {output_dir!r} '
                           f'(to {path.resolve()}): give a folder name inside output_dir')
        return path
    stem = f"{now:%Y%m%d-%H%M%S}_{scenario or 'run'}"
    path, n = Path(output_dir) / stem, 1
    while path.exists():
        n += 1
        path = Path(output_dir) / f'{stem}_{n}'
    return path


class RecorderNode(Node):
    """
    Subscribe to every recorded topic and write what arrives into a new bag.

    The subscriptions request what the publishers offer (``interfaces`` QoS): best
    effort for the sensors, transient local for the latched target and mode, so the
    recorder also gets a target published before it started.
    """

    def __init__(self, **kwargs):
        super().__init__('antisway_recorder', **kwargs)
        self._bag = None
        #: Done when the recording stopped by itself (a failed write).
        self.finished = Future()
        params = declare_parameter_table(self, RECORDER_PARAMETERS)
        self.bag_path = bag_path_for(params['output_dir'], params['bag_name'],
                                     params['scenario'], datetime.now())
        self._bag = BagWriter(self.bag_path, custom_data={
            NAMESPACE_KEY: self.get_namespace(), 'antisway_ros.scenario': params['scenario']},
            compression=params['compression'])
        self._subscriptions_by_topic = {}
        for spec in RECORDED_TOPICS:
            topic = self._bag.add_topic(self.resolve_topic_name(spec.name), spec.type, spec.qos)
            self._subscriptions_by_topic[spec.name] = self.create_subscription(
                message_class(spec), spec.name, self._make_callback(topic),
                qos_profile(dataclasses.replace(spec.qos, depth=RECORD_QUEUE_DEPTH)), raw=True)
        # The message definitions on disk first: a bag ended early by a failed write
        # (a full disk) then still names its types.
        self._bag.flush()
        self._flushed_count = 0
        # A steady clock: flushing must go on while sim time is paused.
        self._flush_timer = self.create_timer(params['flush_period_s'], self.flush,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'recording {len(RECORDED_TOPICS)} topics into {self.bag_path}')

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._bag.message_count

    @property
    def failure(self):
        """Why recording stopped early and what the bag kept (None: it did not)."""
        return self._bag.failure if self._bag is not None else None

    def _make_callback(self, topic):
        bag = self._bag
        clock = self.get_clock()

        def on_message(data: bytes) -> None:
            if bag.closed:
                return  # a message still queued after a failed write
            try:
                bag.write(topic, data, clock.now().nanoseconds)
            except BagError:
                self._stop_after_failure()
        return on_message

    def flush(self) -> None:
        """Hand the messages received so far to the operating system."""
        if self._bag.closed or self._bag.message_count == self._flushed_count:
            return
        try:
            self._bag.flush()
        except BagError:
            self._stop_after_failure()
            return
        self._flushed_count = self._bag.message_count
        self.get_logger().debug(f'{self._flushed_count} messages on disk')

    def _stop_after_failure(self) -> None:
        self._drop_subscriptions()
        self._flush_timer.cancel()
        self._report(f'recording stopped: {self._bag.failure}', error=True)
        if not self.finished.done():
            self.finished.set_result(self._bag.failure)

    def _drop_subscriptions(self) -> None:
        for subscription in self._subscriptions_by_topic.values():
            self.destroy_subscription(subscription)
        self._subscriptions_by_topic.clear()

    def _report(self, text: str, error: bool = False) -> None:
        if self.context.ok():
            (self.get_logger().error if error else self.get_logger().info)(text)
        else:
            # After a signal the context is shut down and /rosout cannot be reached.
            level = 'ERROR' if error else 'INFO'
            print(f'[{level}] [antisway_recorder] {text}', file=sys.stderr)

    def close(self) -> None:
        """Close the bag (index, footer, metadata.yaml); the node stops recording."""
        if self._bag is not None and not self._bag.closed:
            self._drop_subscriptions()
            try:
                self._bag.close()
            except BagError:
                self._report(f'closing failed: {self._bag.failure}', error=True)
                return
            self._report(f'closed {self.bag_path}: {self._bag.message_count} messages')

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        self.close()
        super().destroy_node()


USAGE = usage_text(
    'record',
    'Record every antisway_ros topic into a rosbag2 bag with MCAP storage,\n'
    "<output_dir>/<YYYYmmdd-HHMMSS>_<scenario or 'run'>, stamped with the receive time on\n"
    'the node clock (sim time with use_sim_time).  Ctrl-C or SIGTERM closes the bag; a\n'
    'failed write (full disk) closes it with what was on disk and exits with status 1.',
    RECORDER_PARAMETERS, RECORDED_TOPICS, ())


def main(args=None) -> int:
    """
    Run the recorder until Ctrl-C or SIGTERM (``--help`` lists topics and parameters).

    Returns EXIT_RECORDING_FAILED when a write failed (the bag keeps what was on disk).
    """
    made = []

    def make_node() -> RecorderNode:
        made.append(RecorderNode())
        return made[-1]

    status = run_node(make_node, USAGE, args, until=lambda node: node.finished)
    if status == 0 and made and made[0].failure is not None:
        return EXIT_RECORDING_FAILED
    return status


if __name__ == '__main__':
    sys.exit(main())
