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
"""Time-optimal anti-sway control of a gantry crane's suspended load, for ROS 2 Jazzy."""

import os

__version__ = '0.1.0'

# The law's matrices have 2 to 10 rows: a BLAS thread pool cannot speed them up, and
# handing each small product to its threads costs a control step milliseconds whenever
# the machine is busy (the hook + load plan's exponentials took 4 ms a call, 25 ms a
# step, on this 2-core machine under load).  One thread, unless the user chose a number;
# it takes effect where this package is imported before numpy, as in every executable.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
