# A 2 s wind gust of 1.5 kN on a 2 t load during cruise.  The braking plan starts from
# the swaying state it finds, so the stop is still free of sway.
name: gust_during_cruise
description: 30 m move at 1 m/s with a 1.5 kN, 2 s gust on a 2 t load at t = 8 s
duration_s: 40.0
seed: 4
targets:
  - {time_s: 0.5, position_m: 30.0}
plant:
  cable_length_m: 12.0
  load_mass_kg: 2000.0
  gusts:
    - {start_s: 8.0, duration_s: 2.0, force_n: 1500.0}
controller:
  v_max_mps: 1.0
