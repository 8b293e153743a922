# A move shorter than 2 * 0.8128 * Vmax * tau0 (1.64 m here): the law lowers the
# velocity level so that start and braking meet, and ends without overshoot.
name: short_move_1m
description: 1 m move with Vmax 1 m/s and a 10 m cable (a short move)
duration_s: 12.0
seed: 3
targets:
  - {time_s: 0.5, position_m: 1.0}
plant:
  cable_length_m: 10.0
controller:
  v_max_mps: 1.0
