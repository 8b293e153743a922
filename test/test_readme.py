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
"""The README stays true: its set-up commands, and its tables generated from the code."""

import pathlib

from antisway_ros.docs_tables import all_tables, parameter_files

README = (pathlib.Path(__file__).resolve().parents[1] / 'README.md').read_text()


def test_readme_starts_with_the_two_setup_commands():
    lines = [line for line in README.splitlines() if line.strip()]
    assert lines[0].startswith('# antisway_ros')
    assert lines[1] == '```bash'
    assert lines[2].split('#')[0].strip() == 'make demo'
    assert lines[3].split('#')[0].strip() == 'make test'
    assert lines[4] == '```'


def test_ci_runs_the_readme_test_command():
    ci = (pathlib.Path(__file__).resolve().parents[1] / '.ci' / 'run').read_text()
    commands = [line.strip() for line in ci.splitlines()
                if line.strip() and not line.lstrip().startswith(('#', 'set ', 'cd '))]
    assert commands == ['make test']


def test_parameter_files_hold_every_parameter_with_its_default():
    root = pathlib.Path(__file__).resolve().parents[1]
    for path, text in parameter_files().items():
        assert (root / path).read_text() == text, f'{path} is stale: run ' \
            'python -m antisway_ros.docs_tables --write-params'


def test_readme_holds_every_generated_table():
    for heading, table in all_tables().items():
        assert table in README, f'README is missing the current {heading} table: run ' \
            'python -m antisway_ros.docs_tables and paste it'
