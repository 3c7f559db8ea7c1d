# arc on the panda: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    d1: 14.62
    d2: 0.004333
    omega_z: 85.12
    omega_rs: 23.25
    c_p: 2287.71
    d_p: 95.66
    phi_z: 5241.0
