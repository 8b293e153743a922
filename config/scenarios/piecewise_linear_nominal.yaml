# The nominal move with the paper's piecewise-linear switch lines (drive compensated).
name: piecewise_linear_nominal
description: the nominal 20 m move with piecewise-linear switch lines
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
controller:
  v_max_mps: 1.0
  switch_line: piecewise_linear
