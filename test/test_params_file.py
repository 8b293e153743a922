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
Parameter files: ``--ros-args --params-file`` reaches the nodes, and config/ is complete.

The expected values are read from the YAML files with PyYAML, independently of ROS.
"""

from pathlib import Path

from antisway_ros.core.errors import ParameterError
from antisway_ros.nodes import controller, sim_gantry
import pytest
import rclpy
from rclpy.context import Context
import yaml

CONFIG = Path(__file__).resolve().parent.parent / 'config'


def start(node_class, params_file):
    """Build a node in a fresh context initialised with ``--params-file``; (node, ctx)."""
    ctx = Context()
    rclpy.init(args=['test_params_file', '--ros-args', '--params-file', str(params_file)],
               context=ctx)
    try:
        return node_class(context=ctx), ctx
    except Exception:
        ctx.try_shutdown()
        raise


def write(tmp_path, node_name, values):
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({node_name: {'ros__parameters': values}}))
    return path


def file_values(path, node_name):
    """Return a params file's values for one node, nested sections as dotted names."""
    def flat(mapping, prefix=''):
        out = {}
        for key, value in mapping.items():
            if isinstance(value, dict):
                out.update(flat(value, f'{prefix}{key}.'))
            else:
                out[prefix + key] = value
        return out

    return flat(yaml.safe_load(Path(path).read_text())[node_name]['ros__parameters'])


def test_params_file_sets_controller_parameters(tmp_path):
    values = {'v_max_mps': 0.5, 'switch_line': 'piecewise_linear', 'drive_compensation': False,
              'rail_max_m': 40.0, 'measurement_timeout_s': 0.5}
    node, ctx = start(controller.ControllerNode, write(tmp_path, 'antisway_controller', values))
    try:
        for name, value in values.items():
            assert node.get_parameter(name).value == value
        assert node.config.v_max_mps == 0.5
        assert node.config.switch_line == 'piecewise_linear'
        assert node.config.drive_compensation is False
        assert node.config.rail_max_m == 40.0
        # A parameter the file leaves out keeps its default.
        assert node.config.g_mps2 == pytest.approx(9.80665)
    finally:
        node.destroy_node()
        ctx.try_shutdown()


@pytest.mark.parametrize('values, message', [
    ({'v_max_mps': 20.0}, 'v_max_mps'),
    ({'v_max_mps': 1}, 'decimal point'),
    ({'cable_min_m': 10.0, 'cable_max_m': 5.0}, 'cable_min_m'),
])
def test_invalid_params_file_is_an_error_naming_the_parameter(tmp_path, values, message):
    with pytest.raises(ParameterError, match=message):
        start(controller.ControllerNode, write(tmp_path, 'antisway_controller', values))


@pytest.mark.parametrize('node_class, file_name, table', [
    (controller.ControllerNode, 'controller.yaml', controller.PARAMETERS),
    (sim_gantry.SimGantryNode, 'sim_gantry.yaml', sim_gantry.PARAMETERS),
])
def test_shipped_params_file_is_complete_and_loads(node_class, file_name, table):
    path = CONFIG / file_name
    # Keyed /**: the file applies whatever the node's namespace and name.
    expected = file_values(path, '/**')
    assert set(expected) == {spec.name for spec in table}
    node, ctx = start(node_class, path)
    try:
        for name, value in expected.items():
            actual = node.get_parameter(name).value
            assert actual == value and type(actual) is type(value), name
    finally:
        node.destroy_node()
        ctx.try_shutdown()


def test_one_params_file_configures_two_namespaced_controllers(tmp_path):
    # The README's multi-crane recipe: one file, a namespace per crane.  The shipped
    # file's section key is reused, so a file keyed by node name would fail here.
    shipped = yaml.safe_load((CONFIG / 'controller.yaml').read_text())
    (key,) = shipped
    values = {'v_max_mps': 0.7, 'rail_max_m': 60.0, 'hardware_id': 'crane'}
    path = tmp_path / 'cranes.yaml'
    path.write_text(yaml.safe_dump({key: {'ros__parameters': values}}))
    ctx = Context()
    rclpy.init(args=['test_params_file', '--ros-args', '--params-file', str(path)], context=ctx)
    nodes = []
    try:
        for namespace in ('/crane1', '/crane2'):
            nodes.append(controller.ControllerNode(context=ctx, namespace=namespace))
        for node in nodes:
            assert node.config.v_max_mps == 0.7 and node.config.rail_max_m == 60.0
            assert node.get_parameter('hardware_id').value == 'crane'
        assert sorted(n.get_fully_qualified_name() for n in nodes) == [
            '/crane1/antisway_controller', '/crane2/antisway_controller']
    finally:
        for node in nodes:
            node.destroy_node()
        ctx.try_shutdown()
