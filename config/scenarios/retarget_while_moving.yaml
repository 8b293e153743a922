# Toward -x, then a new target behind the stopping point: brake to rest, go back.
name: retarget_while_moving
description: from 40 m toward 10 m; at t = 6 s the target becomes 35 m
duration_s: 45.0
seed: 5
targets:
  - {time_s: 0.5, position_m: 10.0}
  - {time_s: 6.0, position_m: 35.0}
plant:
  trolley_position_m: 40.0
  cable_length_m: 8.0
controller:
  v_max_mps: 1.2
