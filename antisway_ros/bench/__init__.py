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
Benchmarks: how close to the physical limit, against the alternatives, and how fast.

Benchmarks measure and report; they assert nothing and CI does not time anything.
The one entry point is :func:`antisway_ros.bench.runner.run_benchmarks` (the ``bench``
command), which writes ``BENCHMARKS.md``, PNG plots and the raw results as JSON:

* :mod:`.optimality` — the ideal relay of the exact and the piecewise-linear switch
  lines against the LP minimum time (:mod:`antisway_ros.core.minimum_time`);
* :mod:`.alternatives` — no anti-sway, ZV and ZVD shapers, the paper's law and this
  project's law on the reference move, on the nonlinear simulator;
* :mod:`.families` — this law against the ZV shaper on cranes unlike the law's model
  (S-curve and mismatched drives, late angle readings, hook + load, accelerations,
  speeds, long moves, hoisting while braking, absurd readings), and mixed-rate sensors;
* :mod:`.limits` — the true minimum rest-to-rest time T* (the LP of
  :mod:`antisway_ros.core.rest_to_rest`) against the ``minimum_time`` and
  ``three_phase`` strategies and the ZV shaper;
* :mod:`.robustness` — sweeps of cable length, speed, distance, hoisting, drive, sensors,
  control rate and disturbances, and where each method breaks;
* :mod:`.compute` — law step time, simulator speed, ROS node latency, bag throughput.
"""
