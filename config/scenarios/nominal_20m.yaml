# The reference move of the issue: 20 m at 1 m/s with a 10 m cable, the default drive
# (50 ms lag, 3 m/s^2 ramp) and sensor noise.  Three-phase time D/Vmax + 2.0215 tau0 = 22.04 s.
name: nominal_20m
description: 20 m move at 1 m/s, 10 m cable, default drive and sensor noise
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors: {rate_hz: 100.0, angle_noise_rad: 0.0005, velocity_noise_mps: 0.002,
            position_noise_m: 0.0005, cable_length_noise_m: 0.005}
controller:
  v_max_mps: 1.0
