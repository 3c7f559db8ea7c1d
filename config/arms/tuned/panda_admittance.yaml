# admittance on the panda: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    admittance_kp: 36557.4
    admittance_kd: 382.4
    admittance_mass: 3.145
    admittance_damping: 14.73
