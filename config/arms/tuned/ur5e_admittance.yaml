# admittance on the ur5e: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    admittance_kp: 11004.0
    admittance_kd: 209.8
    admittance_mass: 0.3594
    admittance_damping: 146.0
