# hybrid on the ur5e: chosen by `make arm-tune` (analysis/tuning.py): incumbent, Latin hypercube,
# local search over a1 and a2 under the sensing profile; objective: fewest failed cases,
# then the least worst score.
/**/arc_controller:
  ros__parameters:
    motion_kp: 21933.6
    motion_kd: 296.2
    hybrid_force_kp: 4.697
    hybrid_force_ki: 72.29
    hybrid_normal_damping: 128.6
