# The same 20 m move, hoisting the load from 10 m to 4 m during the travel.
name: hoisting_10_to_4m
description: 20 m move at 1 m/s, hoisting from 10 m to 4 m at 0.5 m/s during the travel
duration_s: 30.0
seed: 2
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors: {rate_hz: 100.0}
  hoist:
    - {start_s: 4.0, to_m: 4.0, speed_mps: 0.5}
controller:
  v_max_mps: 1.0
