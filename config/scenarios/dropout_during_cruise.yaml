# The angle sensor goes silent for 0.5 s during cruise of a 15 m move.  The law uses the
# last angle reading, by its age, for measurement_timeout_s (0.2 s) and then stops the
# drive (mode fault); with auto_resume (a simulation setting: on a crane a fault holds
# until reset_fault) the move restarts from the measured state once the angle is back
# and ends at the target.
name: dropout_during_cruise
description: 15 m move at 1 m/s, 10 m cable, the angle sensor silent for 0.5 s at t = 7 s
duration_s: 30.0
seed: 6
targets:
  - {time_s: 0.5, position_m: 15.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors: {rate_hz: 100.0}
  dropouts:
    - {start_s: 7.0, duration_s: 0.5}
controller:
  v_max_mps: 1.0
  auto_resume: true
