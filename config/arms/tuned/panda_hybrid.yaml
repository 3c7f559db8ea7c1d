# hybrid on the panda: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    motion_kp: 15301.7
    motion_kd: 247.4
    hybrid_force_kp: 4.054
    hybrid_force_ki: 9.678
    hybrid_normal_damping: 105.1
