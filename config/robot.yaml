# Known geometry: the SCARA links and the rotating surface of Eq. (68),
# phi(t) = phi_mean - phi_amplitude * cos(phi_rate * t).
# The same values for both nodes, one section each (a test checks that they agree): every
# package file keys a node by /**/<name> alone, so a file of yours read after them, keyed
# by the node's name or by /**, wins (docs/nodes.md, Parameter files).
/**/arc_controller:
  ros__parameters:
    l1: 0.36              # [m] link 1
    l2: 0.24              # [m] link 2
    d: 0.35               # [m] x of the surface rotation axis in the base frame
    phi_mean: 1.1780972450961724       # [rad] 3 pi / 8
    phi_amplitude: 0.39269908169872414 # [rad] pi / 8
    phi_rate: 1.5707963267948966       # [rad/s] pi / 2
/**/arc_sim:
  ros__parameters:
    l1: 0.36
    l2: 0.24
    d: 0.35
    phi_mean: 1.1780972450961724
    phi_amplitude: 0.39269908169872414
    phi_rate: 1.5707963267948966
