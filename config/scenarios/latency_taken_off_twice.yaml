# A configuration error, shipped to show its cost: an angle sensor that stamps the
# instant it took each reading (30 ms before it arrives), and a controller told
# angle_latency_s = 0.03 as well, so that the latency is taken off twice and every
# reading is dated 30 ms too early.  Configured right (angle_latency_s 0, or the
# sensor stamped on arrival with 0.03 told) the same move takes 10.55 s.
name: latency_taken_off_twice
description: an 8 m move, a stamped angle sensor 30 ms late and the latency told as well
duration_s: 22.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 8.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors:
    sway_angle_rad: {latency_s: 0.03}
controller:
  v_max_mps: 1.0
  angle_latency_s: 0.03
