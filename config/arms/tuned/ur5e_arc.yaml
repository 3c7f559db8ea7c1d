# arc on the ur5e: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    d1: 12.07
    d2: 0.01358
    omega_z: 59.75
    omega_rs: 111.0
    c_p: 1047.17
    d_p: 64.72
    phi_z: 1803.0
