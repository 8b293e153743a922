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
The package runs numpy's and scipy's BLAS on one thread unless the user chose otherwise.

The law's matrices have 2-10 rows; a BLAS thread pool only adds hand-off latency to a
control step (on this 2-core machine under load: 4 ms per matrix exponential of the
hook + load plan, against 25 µs on one thread).  The check asks the loaded OpenBLAS
libraries themselves, in a fresh interpreter that imports the package as an executable
does (the package first, then numpy and scipy).
"""

import json
import os
import subprocess
import sys

import pytest

# Asks every OpenBLAS loaded into the process for its thread count.
PROBE = """
import ctypes, json, sys
import antisway_ros.core.rest_to_rest  # noqa: F401 (numpy and scipy behind the package)
import scipy.linalg  # noqa: F401
found = {}
for path in sorted({line.split()[-1] for line in open('/proc/self/maps')
                    if 'openblas' in line.lower() and line.rstrip().endswith('.so')}):
    lib = ctypes.CDLL(path)
    for name in ('scipy_openblas_get_num_threads64_', 'scipy_openblas_get_num_threads',
                 'openblas_get_num_threads64_', 'openblas_get_num_threads'):
        getter = getattr(lib, name, None)
        if getter is not None:
            found[path.rsplit('/', 1)[-1]] = getter()
            break
json.dump(found, sys.stdout)
"""


def _threads(env_value):
    env = {k: v for k, v in os.environ.items()
           if k not in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS')}
    if env_value is not None:
        env['OPENBLAS_NUM_THREADS'] = env_value
    out = subprocess.run([sys.executable, '-c', PROBE], env=env, capture_output=True,
                         text=True, timeout=120, check=True)
    return json.loads(out.stdout)


def test_blas_runs_on_one_thread_by_default():
    if (os.cpu_count() or 1) < 2:
        pytest.skip('one CPU: OpenBLAS starts one thread whatever is asked')
    threads = _threads(None)
    assert threads, 'no OpenBLAS found behind numpy and scipy'
    assert set(threads.values()) == {1}, threads


def test_a_thread_count_the_user_chose_is_kept():
    if (os.cpu_count() or 1) < 2:
        pytest.skip('one CPU: OpenBLAS starts one thread whatever is asked')
    assert set(_threads('2').values()) == {2}
