# The paper's law as published (ideal relay, braking point computed in advance, dead
# zone) on the default drive: it does not settle, which is why the drive is predicted.
name: paper_law_nominal
description: the nominal 20 m move under the paper's ideal relay (no drive compensation)
duration_s: 30.0
seed: 1
targets:
  - {time_s: 0.5, position_m: 20.0}
plant:
  cable_length_m: 10.0
controller:
  v_max_mps: 1.0
  drive_compensation: false
