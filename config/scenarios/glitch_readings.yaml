# The nominal move with five absurd single readings, one per kind of fault a sensor
# driver may send: an angle of 3 rad in the start, a velocity of 1e9 m/s and a position
# of 1e6 m in cruise, a NaN cable length, an angle of 1e308 rad while braking.  Each
# replaces one reading; the sample gate rejects them and the move is the nominal one
# (measured with the law of this commit: 22.55 s, 2.5 mm residual sway).
name: glitch_readings
description: the nominal 20 m move with five absurd single readings
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
  drive: {lag_s: 0.05, accel_limit_mps2: 3.0, velocity_limit_mps: 2.5}
  glitches:
    - {time_s: 1.2, measurement: sway_angle_rad, value: 3.0}
    - {time_s: 6.0, measurement: trolley_velocity_mps, value: 1.0e+9}
    - {time_s: 9.0, measurement: trolley_position_m, value: 1.0e+6}
    - {time_s: 12.0, measurement: cable_length_m, value: .nan}
    - {time_s: 21.0, measurement: sway_angle_rad, value: 1.0e+308}
controller:
  v_max_mps: 1.0
