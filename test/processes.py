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
Child processes of the tests: console entry points run with this checkout's package.

:class:`LoggedProcess` reads a child's combined output line by line (for tests that
wait on what it logs); :func:`start` runs an executable with its stderr in a file.
Waits are bounded by a safety net only, never a timing check.
"""

import os
from pathlib import Path
import re
import select
import subprocess
import sys
import time

REPO_ROOT = Path(__file__).resolve().parents[1]


class LoggedProcess:
    """A child process whose combined output is read line by line."""

    def __init__(self, args, give_up_s: float, preexec_fn=None):
        env = dict(os.environ, PYTHONPATH=str(REPO_ROOT), PYTHONUNBUFFERED='1')
        self.give_up_s = give_up_s
        self.proc = subprocess.Popen(args, cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True,
                                     preexec_fn=preexec_fn)
        self.log = []

    def wait_for(self, pattern, accept=lambda match: True):
        """Read log lines until one matches ``pattern`` and ``accept``; return the match."""
        deadline = time.monotonic() + self.give_up_s
        while time.monotonic() < deadline:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if not ready:
                continue
            line = self.proc.stdout.readline()
            assert line, 'process exited early:\n' + ''.join(self.log)
            self.log.append(line)
            match = re.search(pattern, line)
            if match and accept(match):
                return match
        raise AssertionError(f'no log line {pattern!r}:\n' + ''.join(self.log))

    def finish(self, signum=None):
        """Send ``signum`` (if any), wait for the exit; return (status, whole log)."""
        if signum is not None:
            self.proc.send_signal(signum)
        rest, _ = self.proc.communicate(timeout=self.give_up_s)
        self.log.append(rest)
        return self.proc.returncode, ''.join(self.log)

    def stop(self):
        """Kill the child if it still runs (a test's clean-up)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate()


def start(executable, ros_args, log_dir):
    """Start ``python -m antisway_ros <executable> --ros-args ...``; return (process, stderr)."""
    stderr = open(log_dir / f'{executable}.stderr', 'w+')
    process = subprocess.Popen(
        [sys.executable, '-m', 'antisway_ros', executable, '--ros-args', *ros_args],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr)
    return process, stderr


def log_text(stderr):
    """Return all a child wrote to its stderr file so far."""
    stderr.seek(0)
    return stderr.read()
