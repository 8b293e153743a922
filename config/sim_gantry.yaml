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
# Parameters of the simulated gantry node (defaults: real time, no scenario).
# Use: ros2 run antisway_ros sim_gantry --ros-args --params-file config/sim_gantry.yaml
# For a deterministic sim-time run set use_sim_clock: true (lockstep) and start the
# controller with use_sim_time:=true.
# Floats need a decimal point (1.0, not 1): ROS parameters are typed.
sim_gantry:
  ros__parameters:
    # Scenario file (YAML, antisway_ros.core.scenario): when set, the plant (initial
    # state, drive, sensors, hoisting profile, gusts) and the seed come from it and this
    # node's plant parameters are ignored; '' = use them (constant cable length: hoisting
    # and gusts need a scenario file).
    # allowed: any text; read-only at run time
    scenario: ''
    # Initial trolley position.
    # allowed: [-10000, 10000] m; read-only at run time
    trolley_position_m: 0.0
    # Initial trolley velocity.
    # allowed: [-10, 10] m/s; read-only at run time
    trolley_velocity_mps: 0.0
    # Initial cable length.
    # allowed: (0, 1000] m; read-only at run time
    cable_length_m: 10.0
    # Initial sway angle (+ = load toward +x).
    # allowed: [-1.5, 1.5] rad; read-only at run time
    sway_angle_rad: 0.0
    # Initial sway rate.
    # allowed: [-10, 10] rad/s; read-only at run time
    sway_rate_radps: 0.0
    # Gravity.
    # allowed: (0, 30] m/s^2; read-only at run time
    g_mps2: 9.80665
    # Load mass (for gust forces).
    # allowed: (0, 1e+06] kg; read-only at run time
    load_mass_kg: 1000.0
    # RK4 step of the plant.
    # allowed: (0, 0.05] s; read-only at run time
    integration_step_s: 0.002
    drive:
      # Speed-loop time constant.
      # allowed: [0, 2] s; read-only at run time
      lag_s: 0.05
      # Ramp-generator acceleration limit (.inf = ideal).
      # allowed: (0, 1e+06] m/s^2 or .inf; read-only at run time
      accel_limit_mps2: 3.0
      # Largest speed the drive accepts.
      # allowed: (0, 100] m/s; read-only at run time
      velocity_limit_mps: 5.0
    sensors:
      # Sampling (and control) rate.
      # allowed: [1, 10000] Hz; read-only at run time
      rate_hz: 100.0
      # Angle sensor noise (std).
      # allowed: [0, 1] rad; read-only at run time
      angle_noise_rad: 0.0005
      # Angle sensor bias.
      # allowed: [-1, 1] rad; read-only at run time
      angle_bias_rad: 0.0
      # Velocity sensor noise (std).
      # allowed: [0, 10] m/s; read-only at run time
      velocity_noise_mps: 0.002
      # Position sensor noise (std).
      # allowed: [0, 10] m; read-only at run time
      position_noise_m: 0.0005
      # Cable-length sensor noise (std).
      # allowed: [0, 10] m; read-only at run time
      cable_length_noise_m: 0.005
      # Relative error of the cable-length reading (0.2 = reads 20 % long).
      # allowed: [-0.9, 10]; read-only at run time
      cable_length_scale_error: 0.0
    # Seed of the sensor noise (same seed, same run).
    # allowed: [0, 2147483647]; read-only at run time
    seed: 0
    # Publish /clock with the simulated time (run the other nodes with
    # use_sim_time:=true); false = real time.
    # allowed: true or false; read-only at run time
    use_sim_clock: false
    # With use_sim_clock: advance one sample per velocity command, as fast as the
    # controller answers (deterministic); false = paced by real_time_factor. Ignored in
    # real time.
    # allowed: true or false; read-only at run time
    lockstep: true
    # Lockstep: wall time to wait for the command answering a sample before advancing with
    # the held command (no controller).
    # allowed: (0, 60] s; read-only at run time
    lockstep_timeout_s: 1.0
    # Simulated seconds per wall second when not in lockstep.
    # allowed: (0, 1000]; read-only at run time
    real_time_factor: 1.0
    # Publish the markers every n-th sample.
    # allowed: [1, 10000]; read-only at run time
    marker_every: 5
