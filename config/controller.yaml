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
#
# Parameters of the anti-sway controller node (defaults).
# Use: ros2 run antisway_ros controller --ros-args --params-file config/controller.yaml
# Floats need a decimal point (1.0, not 1): ROS parameters are typed.
antisway_controller:
  ros__parameters:
    # Velocity level Vmax of the trolley drive; the command is +-Vmax or 0 (a short move
    # uses a lower level).
    # allowed: (0, 10] m/s
    v_max_mps: 1.0
    # Gravity.
    # allowed: (0, 30] m/s^2
    g_mps2: 9.80665
    # Switch lines: exact semicircle chains or the paper's piecewise-linear approximation.
    # allowed: one of 'exact', 'piecewise_linear'
    switch_line: 'exact'
    # Predict the drive's ramp and lag (lines computed for the drive); false = the paper's
    # ideal relay.
    # allowed: true or false
    drive_compensation: true
    # Time constant of the drive speed loop (used by the compensation).
    # allowed: [0, 2] s
    drive_lag_s: 0.05
    # Acceleration limit of the drive's ramp generator (used by the compensation).
    # allowed: (0, 1e+06] m/s^2
    drive_accel_limit_mps2: 3.0
    # Time each switch inside its sample with one intermediate set-point (else switches
    # fall on the nearest sample).
    # allowed: true or false
    subsample_switching: true
    # Lowest reachable trolley position.
    # allowed: [-10000, 10000] m
    rail_min_m: 0.0
    # Highest reachable trolley position.
    # allowed: [-10000, 10000] m
    rail_max_m: 100.0
    # Shortest plausible cable length; shorter readings are rejected.
    # allowed: (0, 1000] m
    cable_min_m: 0.5
    # Longest plausible cable length; longer readings are rejected.
    # allowed: (0, 1000] m
    cable_max_m: 50.0
    # Phase-plane radius around (1, 0) at which the start latches into cruise (motion
    # without oscillation).
    # allowed: [0, 0.5]
    cruise_tolerance: 0.03
    # Dead zone at the end point: trolley position error that counts as arrived.
    # allowed: [0, 1] m
    dead_zone_position_m: 0.005
    # Dead zone at the end point: load sway amplitude that counts as arrived.
    # allowed: [0, 1] m
    dead_zone_sway_m: 0.01
    # Sway observer poles as a multiple of the pendulum's natural frequency sqrt(g/L).
    # allowed: [0.2, 20]
    observer_bandwidth: 2.0
    # How long the law bridges missing or non-finite measurements by prediction before it
    # stops the drive.
    # allowed: [0, 5] s
    max_missing_s: 0.1
    # A measurement topic with no accepted reading for this long stops the drive (command
    # 0, mode fault).
    # allowed: (0, 10] s; read-only at run time
    measurement_timeout_s: 0.2
    # Rate of the status report on /diagnostics.
    # allowed: (0, 100] Hz; read-only at run time
    diagnostics_rate_hz: 1.0
