# Issue 11's strategy on one move: 8 m at 1 m/s on a 5 m cable, the default drive and
# sensor noise.  strategy: minimum_time plans the fastest rest-to-rest motion on the
# drive model (no sway limit) when the target comes: T* = 8.89 s on this drive
# (BENCHMARKS section 4), against 9.96 s for the paper's three phases.
name: minimum_time_8m
description: 8 m move at 1 m/s, 5 m cable, strategy minimum_time, default drive and sensor noise
duration_s: 14.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 8.0}
plant:
  cable_length_m: 5.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors: {rate_hz: 100.0, angle_noise_rad: 0.0005, velocity_noise_mps: 0.002,
            position_noise_m: 0.0005, cable_length_noise_m: 0.005}
controller:
  v_max_mps: 1.0
  strategy: minimum_time
