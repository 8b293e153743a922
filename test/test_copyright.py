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
The Apache-2.0 header on every source file.

ament_copyright is not available as a wheel, so this checks the project's own rule
directly: each Python file of the package, its tests and tools, and each script in
tools/ and .ci/, begins with docs/LICENSE_HEADER.txt verbatim (after a ``#!`` line,
if it has one).
"""

import os

import pytest

# Output and environment folders that hold no source of ours.
SKIPPED_DIRS = {'build', 'install', 'log', 'bags', 'results'}
SCRIPT_DIRS = ('tools', '.ci')


def source_files(root):
    """Yield the repository's Python files and tool scripts, relative to root."""
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(
            name for name in dirnames
            if name not in SKIPPED_DIRS and name[0] not in '._'
        )
        for name in sorted(filenames):
            if name.endswith('.py'):
                yield os.path.relpath(os.path.join(dirpath, name), root)
    for script_dir in SCRIPT_DIRS:
        folder = os.path.join(root, script_dir)
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            path = os.path.join(folder, name)
            if os.path.isfile(path) and not name.endswith('.py'):
                yield os.path.relpath(path, root)


def has_header(path, header):
    """Tell whether the file at path starts with header, after an optional #! line."""
    with open(path, encoding='utf-8') as stream:
        text = stream.read()
    if text.startswith('#!'):
        text = text.partition('\n')[2]
    return text.startswith(header)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright(repo_root):
    with open(repo_root / 'docs' / 'LICENSE_HEADER.txt', encoding='utf-8') as stream:
        # The file's trailing blank line separates the header from the code; files may
        # follow it with their docstring directly.
        header = stream.read().rstrip('\n') + '\n'
    assert header.startswith('# Copyright '), 'docs/LICENSE_HEADER.txt is not a header'
    files = list(source_files(repo_root))
    assert 'setup.py' in files and 'test/test_copyright.py' in files, files
    missing = [path for path in files if not has_header(repo_root / path, header)]
    assert not missing, (
        'These files do not start with docs/LICENSE_HEADER.txt:\n  ' + '\n  '.join(missing))
