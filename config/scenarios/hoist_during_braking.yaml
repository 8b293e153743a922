# The nominal move, hoisting the load from 10 m to 7 m at 1 m/s from t = 19.5 s to
# 22.5 s: the end of the cruise and the whole braking (about 20.6 s to 22.6 s in the
# nominal run) happen on a shortening cable, whose period falls from 6.3 s to 5.3 s.
# Measured with the law of this commit: settles at 27.2 s, 1 mm residual sway.
name: hoist_during_braking
description: the nominal 20 m move, hoisting 10 m -> 7 m at 1 m/s while the trolley brakes
duration_s: 30.0
seed: 2
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  hoist:
    - {start_s: 19.5, to_m: 7.0, speed_mps: 1.0}
controller:
  v_max_mps: 1.0
