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
Every module the package imports is declared in package.xml, so rosdep installs it.

The imports are read from the source with ``ast`` (nothing is imported), with the
message packages the nodes load by name from :mod:`antisway_ros.interfaces`.  A ROS
package is declared by its own name; a Python package by its rosdep key, from the
table below (keys of rosdistro's rosdep/python.yaml).
"""

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ElementTree

from antisway_ros import interfaces
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'antisway_ros'

#: Python import name -> rosdep key that installs it (None: the standard library).
PYTHON_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'matplotlib': 'python3-matplotlib',
    'yaml': 'python3-yaml',
    'pytest': 'python3-pytest',
    'rosbags': 'python3-rosbags-pip',
    # backports.zstd is a requirement of rosbags (the writer's zstd before Python 3.14).
    'backports': 'python3-rosbags-pip',
    # No key of its own: mcap-ros2-support, which has one, requires mcap.
    'mcap': 'mcap-ros2-support',
    # The standard library's zstd from Python 3.14 on (imported under a version check).
    'compression': None,
}


def top_level_imports(paths):
    """Return {top-level module: first file importing it} of absolute imports."""
    found = {}
    for path in paths:
        tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split('.')[0], path)
    return found


def dependencies(package_xml, *tags):
    """Return the set of dependency names of the given tags (and <depend>)."""
    root = ElementTree.parse(package_xml).getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    return {element.text.strip() for tag in tags + ('depend',)
            for element in root.findall(tag)}


def undeclared(imports, declared, local=()):
    """
    Return sorted 'module (file) -> key' for every import whose key is not declared.

    ``local`` names modules of the scanned folder itself (a test importing another).
    """
    missing = []
    for module, path in sorted(imports.items()):
        if module == PACKAGE or module in sys.stdlib_module_names or module in local:
            continue
        key = PYTHON_KEYS.get(module, module)
        if key is not None and key not in declared:
            missing.append(f'{module} ({path.relative_to(REPO_ROOT)}) -> {key}')
    return missing


def package_sources():
    return sorted((REPO_ROOT / PACKAGE).rglob('*.py')) + sorted(
        (REPO_ROOT / 'launch').glob('*.py'))


def test_every_import_of_the_package_is_an_exec_dependency():
    imports = top_level_imports(package_sources())
    # ros_common.message_class imports these by name, from the topic types.
    for topic in vars(interfaces).values():
        if isinstance(topic, interfaces.TopicSpec):
            imports.setdefault(topic.type.split('/')[0], REPO_ROOT / PACKAGE / 'interfaces.py')
    assert {'rclpy', 'numpy', 'rosbags', 'mcap', 'rcl_interfaces'} <= set(imports)
    declared = dependencies(REPO_ROOT / 'package.xml', 'exec_depend')
    assert undeclared(imports, declared) == []


def test_every_import_of_the_tests_is_a_dependency():
    tests = sorted((REPO_ROOT / 'test').glob('*.py'))
    imports = top_level_imports(tests)
    declared = dependencies(REPO_ROOT / 'package.xml', 'exec_depend', 'test_depend')
    assert undeclared(imports, declared, local={p.stem for p in tests}) == []


def test_an_undeclared_import_is_reported(tmp_path):
    source = tmp_path / 'module.py'
    source.write_text('import os\nimport numpy as np\nfrom pandas import DataFrame\n'
                      'from . import sibling\nfrom tf2_ros import Buffer\n')
    imports = top_level_imports([source])
    assert set(imports) == {'os', 'numpy', 'pandas', 'tf2_ros'}
    # Relative to a fake root, as the report names files relative to the repository.
    reports = undeclared({k: REPO_ROOT / 'x.py' for k in imports}, {'python3-numpy'})
    assert reports == ['pandas (x.py) -> pandas', 'tf2_ros (x.py) -> tf2_ros']
    assert undeclared({k: REPO_ROOT / 'x.py' for k in imports}, {'python3-numpy'},
                      local={'pandas'}) == ['tf2_ros (x.py) -> tf2_ros']


@pytest.mark.parametrize('key', ['python3-rosbags-pip', 'mcap-ros2-support', 'rcl_interfaces'])
def test_package_xml_declares_the_keys_the_issue_named(key):
    assert key in dependencies(REPO_ROOT / 'package.xml', 'exec_depend')
