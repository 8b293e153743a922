# The nominal move with an angle sensor that delivers its readings 80 ms late and
# unstamped (an unstamped topic: stamped on arrival), the other sensors in step.  The
# controller is not told the latency: the law identifies it in the first start and
# predicts each reading over its age (`simulate` on this file: 22.55 s, 1.2 mm of
# residual sway, as the nominal move's 22.55 s).
name: late_angle_sensor
description: the nominal 20 m move, angle readings 80 ms late and stamped on arrival
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  sensors:
    sway_angle_rad: {latency_s: 0.08, stamped: false}
controller:
  v_max_mps: 1.0
