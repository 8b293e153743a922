# The nominal move with the load hanging 1.5 m below a hook 5 times lighter (THEORY
# section 7): modes at 0.932 rad/s (period 6.74 s, a single pendulum of 11.28 m) and
# 6.65 rad/s (0.94 s).  The angle sensor reads the cable at the trolley (theta1), the
# cable sensor L1 = 10 m; the metrics measure the load.  Measured with the law of this
# commit (tuned to a 10 m pendulum): 2.8 cm residual sway of the load, not settled.
name: double_pendulum
description: the nominal 20 m move, hook + load (L1 10 m, L2 1.5 m, m2 = 5 m1), rigging configured
duration_s: 40.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  load_mass_kg: 5000.0
  rigging: {length_m: 1.5, mass_ratio: 5.0}
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
controller:
  v_max_mps: 1.0
  rigging_length_m: 1.5
  rigging_mass_ratio: 5.0
