# The nominal move with sensors as on a real crane, each on its own clock and none in
# step with the 100 Hz control: the angle at 50 Hz (15 ms late), the drive's velocity at
# 200 Hz (2 ms), the position encoder at 20 Hz (30 ms, unstamped), the cable length at
# 10 Hz (50 ms).  Each control period the law gets the latest reading of each.
# Measured with the law of this commit: settles at 28.9 s, 0.8 mm residual sway.
name: mixed_rate_sensors
description: the nominal 20 m move, sensors at 50/200/20/10 Hz with latencies, control 100 Hz
duration_s: 30.0
seed: 1
control_rate_hz: 100
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors:
    sway_angle_rad: {rate_hz: 50, phase_s: 0.003, latency_s: 0.015}
    trolley_velocity_mps: {rate_hz: 200, latency_s: 0.002}
    trolley_position_m: {rate_hz: 20, phase_s: 0.02, latency_s: 0.03, stamped: false}
    cable_length_m: {rate_hz: 10, phase_s: 0.05, latency_s: 0.05}
controller:
  v_max_mps: 1.0
