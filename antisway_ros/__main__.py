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
Run an antisway_ros executable: ``python -m antisway_ros <executable> [args...]``.

The executables are the console scripts that setup.py registers, read back from the
installed distribution's metadata. So this runs exactly the entry point that
``ros2 run antisway_ros <executable>`` runs, and setup.py stays the only list.
"""

import importlib.metadata
import sys

DISTRIBUTION = 'antisway_ros'
USAGE_ERROR = 2


def installed_executables():
    """
    Return the executables of the installed antisway_ros, by name.

    :returns: ``{name: importlib.metadata.EntryPoint}`` of the console scripts, or None
        when no antisway_ros distribution is installed for this interpreter.
    """
    try:
        distribution = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return None
    return {
        entry_point.name: entry_point
        for entry_point in distribution.entry_points
        if entry_point.group == 'console_scripts'
    }


def usage(executables):
    """Return the usage text listing the executable names."""
    lines = ['usage: python -m antisway_ros <executable> [args...]', '', 'executables:']
    lines += [f'  {name:<12} {executables[name].value}' for name in sorted(executables)]
    return '\n'.join(lines)


def main(argv=None):
    """
    Dispatch to the named executable's entry point.

    :param argv: ``[executable, *args]``; defaults to ``sys.argv[1:]``.
    :returns: the entry point's exit status; 2 for a missing or unknown name or when
        antisway_ros is not installed; 0 for ``-h``/``--help``.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    executables = installed_executables()
    if executables is None:
        print(
            f'{DISTRIBUTION} is not installed for {sys.executable}, so its executables '
            'are unknown: run `make venv` (or `pip install -e .` in the repository) '
            'and use .venv/bin/python.',
            file=sys.stderr,
        )
        return USAGE_ERROR
    if argv and argv[0] in ('-h', '--help'):
        print(usage(executables))
        return 0
    if not argv or argv[0] not in executables:
        if argv:
            print(f'unknown executable {argv[0]!r}', file=sys.stderr)
        print(usage(executables), file=sys.stderr)
        return USAGE_ERROR
    name, args = argv[0], argv[1:]
    # The entry point parses sys.argv as its console script would.
    sys.argv = [name, *args]
    return executables[name].load()()


if __name__ == '__main__':
    sys.exit(main())
