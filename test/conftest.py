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
Test-run set-up shared by every test module.

pytest imports this file before any test module, so the environment below is in place
before rclpy is first imported (the RMW reads it when a context is initialised) and
before matplotlib picks a backend. Subprocesses that tests start inherit it.
"""

import os
from pathlib import Path
import random

import pytest

# A random domain per run keeps concurrent test runs on one machine from hearing each
# other; 1..101 keeps the DDS ports below Linux's ephemeral port range (ROS 2's advice).
os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 101))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# Discovery must not reach peers named by the caller's shell.
os.environ['ROS_STATIC_PEERS'] = ''
os.environ['MPLBACKEND'] = 'Agg'
# As the package sets for its executables (antisway_ros/__init__.py): test modules import
# numpy before the package, and the nodes they start inherit the environment.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

REPO_ROOT = Path(__file__).resolve().parent.parent
# colcon's output folders, should someone build inside the repository itself.
COLCON_OUTPUT_DIRS = tuple(REPO_ROOT / name for name in ('build', 'install', 'log'))


@pytest.fixture
def repo_root(monkeypatch):
    """Run the test from the repository root (the linters check the current folder)."""
    monkeypatch.chdir(REPO_ROOT)
    return REPO_ROOT


@pytest.fixture
def colcon_output_dirs():
    """Absolute paths of colcon's build/install/log folders in the repository."""
    return COLCON_OUTPUT_DIRS
