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

import pathlib

import ament_flake8
from ament_flake8.main import main_with_errors
import pytest


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(repo_root, colcon_output_dirs, tmp_path):
    excludes = [str(path) for path in colcon_output_dirs]
    # ament's own configuration, checked in one process: flake8's worker pool forks
    # this process, and a fork of a process with DDS and planner threads alive (the
    # node tests ran before) can crash the child.
    ament = pathlib.Path(ament_flake8.__file__).parent / 'configuration' / 'ament_flake8.ini'
    config = tmp_path / 'flake8.ini'
    config.write_text(ament.read_text().rstrip('\n') + '\njobs = 1\n')
    rc, errors = main_with_errors(argv=['--config', str(config), '--exclude', *excludes])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
