# The drc law's gains chosen by `arc-force-control tune` (docs/tuning.md):
# the robust objective over the sensing profile (force delay 0-2 samples, command
# delay 0-1, 1 N noise and bias). A ROS parameter file of the controller node.
arc_controller:
  ros__parameters:
    mode: drc
    d1: 6.848
    d2: 0.01345
    k_z: [88.62, 177.24]
    k_rs: [1743.6, 1743.6]
    a_p: 0.0
    b_p: 1.0
    c_p: 231.953
    d_p: 30.46
    phi_z: 689.0
