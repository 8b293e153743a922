# The nominal 20 m move on an S-curve drive: the ramp generator also limits the jerk to
# 8 m/s^3, so a speed change of 1 m/s takes 0.71 s (a triangle of acceleration peaking
# at 2.8 m/s^2) instead of the linear ramp's 0.33 s, and it excites the sway otherwise.
# The controller is told the jerk limit (drive_jerk_limit_mps3 defaults to the plant's).
# Measured with the law of this commit (a linear-ramp drive model): it never leaves the
# start phase (the relay chatters) and the run does not settle.
name: scurve_drive
description: the nominal 20 m move on a jerk-limited (8 m/s^3) S-curve drive
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, jerk_limit_mps3: 8.0, velocity_limit_mps: 2.5}
controller:
  v_max_mps: 1.0
