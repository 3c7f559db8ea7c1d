# The ac law's gains chosen by `arc-force-control tune` (docs/tuning.md):
# the robust objective over the sensing profile (force delay 0-2 samples, command
# delay 0-1, 1 N noise and bias). A ROS parameter file of the controller node.
arc_controller:
  ros__parameters:
    mode: ac
    d1: 0.7737
    d2: 0.01749
    k_z: [1569.4, 3138.8]
    a_p: 0.0
    b_p: 1.0
    c_p: 109.202
    d_p: 20.9
