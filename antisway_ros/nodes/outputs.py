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
The controller's output adapters: the velocity set-point out to the drive.

Chosen by the controller's ``output`` parameter:

* :class:`Float64Output` (``output: float64``): ``std_msgs/Float64`` on
  :data:`antisway_ros.interfaces.VELOCITY_COMMAND` (the simulated gantry's input).
* :class:`JointGroupVelocityOutput` (``output: joint_group_velocity``):
  ``std_msgs/Float64MultiArray`` as ros2_control's JointGroupVelocityController takes
  it (``/<controller>/commands``): ``command_joint_count`` velocities, the trolley's at
  ``command_joint_index``, the other joints 0.

Both publish on a reliable volatile topic (every command must arrive; a late joiner
must not act on an old one) and count the other publishers on it, so the controller
can tell that a second controller drives the same joint.
"""

from rclpy.node import Node
from rclpy.publisher import Publisher
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from .ros_common import qos_profile
from .. import interfaces
from ..core.errors import ParameterError

__all__ = ['Float64Output', 'JointGroupVelocityOutput', 'OUTPUT_KINDS']

#: Values of the controller's ``output`` parameter.
OUTPUT_KINDS = ('float64', 'joint_group_velocity')


class _Output:
    """The part both adapters share: one publisher, counted against the others."""

    publisher: Publisher

    def __init__(self, node: Node):
        self._node = node

    @property
    def topic(self) -> str:
        """Return the resolved name of the command topic."""
        return self.publisher.topic_name

    def other_publishers(self) -> int:
        """Return the number of publishers on the command topic besides this one."""
        return self._node.count_publishers(self.publisher.topic_name) - 1

    def destroy(self) -> None:
        """Destroy the publisher."""
        self._node.destroy_publisher(self.publisher)


class Float64Output(_Output):
    """The velocity set-point, m/s, as ``std_msgs/Float64``."""

    def __init__(self, node: Node):
        super().__init__(node)
        self.publisher = node.create_publisher(
            Float64, interfaces.VELOCITY_COMMAND.name,
            qos_profile(interfaces.VELOCITY_COMMAND.qos))

    def publish(self, velocity_mps: float) -> None:
        """Send one set-point, m/s."""
        self.publisher.publish(Float64(data=float(velocity_mps)))


class JointGroupVelocityOutput(_Output):
    """The velocity set-point in a joint group's command array (module docstring)."""

    def __init__(self, node: Node, *, topic: str, joint_index: int, joint_count: int):
        super().__init__(node)
        if not 0 <= joint_index < joint_count:
            raise ParameterError(f'command_joint_index = {joint_index} must be below '
                                 f'command_joint_count = {joint_count}')
        self._index, self._count = joint_index, joint_count
        self.publisher = node.create_publisher(
            Float64MultiArray, topic, qos_profile(interfaces.VELOCITY_COMMAND.qos))

    def message(self, velocity_mps: float) -> Float64MultiArray:
        """Return the command array carrying ``velocity_mps`` (m/s) at the trolley's index."""
        data = [0.0] * self._count
        data[self._index] = float(velocity_mps)
        msg = Float64MultiArray(data=data)
        msg.layout.dim = [MultiArrayDimension(label='joints', size=self._count, stride=1)]
        return msg

    def publish(self, velocity_mps: float) -> None:
        """Send one set-point, m/s."""
        self.publisher.publish(self.message(velocity_mps))
